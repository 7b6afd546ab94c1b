"""A sweep file's [[expect]] (refmodel.study.sweep.expect): closed forms or the converged mode
every member is held to, checked on the bundled sweeps and on planted failures."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from refmodel.study.sweep.errors import SweepError
from refmodel.study.sweep.expect import SweepExpectation, merged_records, parse_expect
from refmodel.study.sweep.files import SWEEPS_DIR, load_sweep_file
from refmodel.study.sweep.run import run_sweep

#: the bundled sweeps with expectations (cases/sweeps/): closed forms, and in
#: chung_ooi_4_chi the converged mode at every member across chi 0 to 10
EXPECTING = ("chung_ooi_4_angles", "erosion_speed", "abrasion_friction", "chung_ooi_4_chi")


@pytest.mark.parametrize("name", EXPECTING)
def test_bundled_sweeps_meet_their_expectations(name: str, tmp_path: Path) -> None:
    sweep = load_sweep_file(SWEEPS_DIR / f"{name}.toml")
    assert sweep.expect
    meta = run_sweep(sweep, tmp_path)
    for record in meta["expect"]:
        assert record["passed"], record
        assert record["applied"] >= record["at_least"]


def test_the_angle_sweep_spans_both_regimes() -> None:
    """At least 20 angles; the gross-sliding form applies above the edge only."""
    sweep = load_sweep_file(SWEEPS_DIR / "chung_ooi_4_angles.toml")
    assert sweep.total >= 20
    sliding = [e for e in sweep.expect if e.closed_form == "oblique_gross_sliding"]
    assert sliding and all(e.at_least < sweep.total for e in sliding)


def test_the_chi_sweep_holds_every_member_to_the_converged_mode() -> None:
    """chi = tan(angle) / (mu (1 + e)) from 0 to 10, the band 3 to 3.5 among them, and
    every quantity the converged mode gives held to it at every member."""
    sweep = load_sweep_file(SWEEPS_DIR / "chung_ooi_4_chi.toml")
    chi = [math.tan(math.radians(m.values[0])) / (0.092 * 1.98) for m in sweep.members()]
    assert min(chi) == 0.0 and max(chi) == pytest.approx(10.0, rel=1e-5)
    assert sum(3.0 <= c < 3.5 for c in chi) >= 6
    held = {e.quantity for e in sweep.expect if e.closed_form is None}
    assert held >= {"vx", "vz", "omegay", "restitution", "tangential_restitution"}
    assert all(e.at_least >= sweep.total - 1 for e in sweep.expect if e.closed_form is None)


def test_a_converged_entry_the_fixed_step_cannot_meet_fails(tmp_path: Path) -> None:
    """The fixed step's vz differs from the converged mode's by 2e-6 to 2e-5 over
    chung_ooi_4_chi (dt = t_c / 315): 1e-9 must fail at every member but the ones
    whose error rounds below it. An entry that compared a member with itself would pass."""
    text = (SWEEPS_DIR / "chung_ooi_4_chi.toml").read_text()
    text = text.replace('case = "chung_ooi_4_alumina_oblique"', f'case = "{_chung_ooi_4()}"')
    text += '\n[[expect]]\nquantity = "vz"\nparticle = 1\nconverged = true\ntolerance = 1e-9\n'
    path = tmp_path / "planted.toml"
    path.write_text(text)
    meta = run_sweep(load_sweep_file(path), tmp_path / "out")
    planted = meta["expect"][-1]
    assert planted["converged"] is True and "closed_form" not in planted
    assert not planted["passed"] and planted["failed"] >= 18
    assert planted["worst"] > 1e3


def _chung_ooi_4() -> Path:
    return SWEEPS_DIR.parent / "chung_ooi_4_alumina_oblique.toml"


def _planted(tmp_path: Path, tolerance: float) -> Path:
    text = (SWEEPS_DIR / "erosion_speed.toml").read_text()
    text = text.replace('case = "velocity_limit_above"', f'case = "{_case_path()}"')
    text += (
        '\n[[expect]]\nquantity = "restitution"\nclosed_form = "coefficient_restitution"\n'
        f"tolerance = {tolerance}\n"
    )
    path = tmp_path / "planted.toml"
    path.write_text(text)
    return path


def _case_path() -> Path:
    return SWEEPS_DIR.parent / "velocity_limit_above.toml"


def test_a_tolerance_the_run_cannot_meet_fails(tmp_path: Path) -> None:
    """The fixed step's restitution differs from e by about 1e-5: 1e-9 must fail."""
    meta = run_sweep(load_sweep_file(_planted(tmp_path, 1e-9)), tmp_path / "out")
    planted = meta["expect"][-1]
    assert not planted["passed"] and planted["failed"] > 0
    assert planted["first_failure"].startswith("member ")


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"quantity": "vx", "closed_form": "central_rebound", "tolerance": 1}, "particle"),
        ({"quantity": "impacts", "closed_form": "x", "tolerance": 1}, "quantity"),
        (
            {"quantity": "vx", "particle": 1, "closed_form": "hertz_contact_time", "tolerance": 1},
            "gives contact_duration, not vx",
        ),
        ({"quantity": "restitution", "closed_form": "coefficient_restitution"}, "tolerance"),
        (
            {
                "quantity": "restitution",
                "closed_form": "coefficient_restitution",
                "tolerance": 1,
                "at_least": 0.5,
            },
            "at_least",
        ),
        (
            {
                "quantity": "restitution",
                "closed_form": "coefficient_restitution",
                "tolerance": 1,
                "colour": 1,
            },
            "unknown key",
        ),
    ],
)
def test_a_bad_entry_names_its_key(table: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message) as err:
        parse_expect("s.toml", 3, table)
    assert "s.toml: expect[3]" in str(err.value)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        (
            {
                "quantity": "restitution",
                "converged": True,
                "closed_form": "coefficient_restitution",
                "tolerance": 1,
            },
            "not both",
        ),
        ({"quantity": "restitution", "converged": "yes", "tolerance": 1}, "converged: must be"),
        ({"quantity": "x", "particle": 1, "converged": True, "tolerance": 1}, "gives no x"),
        ({"quantity": "restitution", "converged": False, "tolerance": 1}, "closed_form"),
    ],
)
def test_a_bad_converged_entry_names_its_key(table: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message) as err:
        parse_expect("s.toml", 2, table)
    assert "s.toml: expect[2]" in str(err.value)


def test_a_converged_entry_reads_back_as_its_table() -> None:
    e = parse_expect(
        "s.toml", 0, {"quantity": "vx", "particle": 1, "converged": True, "tolerance": 1e-4}
    )
    assert e.closed_form is None and e.label == "vx of particle 1 = converged mode"
    assert e.table()["converged"] is True and "closed_form" not in e.table()


def test_a_bad_entry_in_a_sweep_file_is_a_sweep_error(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(
        f'case = "{_case_path()}"\n[[vary]]\npath = "impact.speed"\nvalues = [1.0]\n'
        '[[expect]]\nquantity = "restitution"\nclosed_form = "nope"\ntolerance = 1\n'
    )
    with pytest.raises(SweepError, match=r"expect\[0\].closed_form"):
        load_sweep_file(path)


def test_shards_records_join() -> None:
    e = SweepExpectation("restitution", None, "coefficient_restitution", 1e-3, at_least=3)
    base = {**e.table(), "unavailable": 0}
    a = {
        **base,
        "passed": False,
        "applied": 2,
        "failed": 0,
        "worst": 0.5,
        "worst_member": 1,
        "first_failure": None,
    }
    b = {
        **base,
        "passed": False,
        "applied": 2,
        "failed": 1,
        "worst": 2.0,
        "worst_member": 3,
        "first_failure": "member 3: ...",
    }
    (joined,) = merged_records([[a], [b]])
    assert joined["applied"] == 4 and joined["failed"] == 1
    assert joined["worst"] == 2.0 and joined["worst_member"] == 3 and not joined["passed"]
    (ok,) = merged_records([[a], [{**b, "failed": 0, "first_failure": None}]])
    assert ok["passed"]
