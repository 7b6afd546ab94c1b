"""A sweep file's [[expect]] (refmodel.study.sweep.expect): closed forms every member is held
to, checked on the bundled sweeps and on planted failures."""

from __future__ import annotations

from pathlib import Path

import pytest

from refmodel.study.sweep.errors import SweepError
from refmodel.study.sweep.expect import SweepExpectation, merged_records, parse_expect
from refmodel.study.sweep.files import SWEEPS_DIR, load_sweep_file
from refmodel.study.sweep.run import run_sweep

#: the bundled sweeps whose expectations are closed forms (cases/sweeps/)
EXPECTING = ("chung_ooi_4_angles", "erosion_speed", "abrasion_friction")


@pytest.mark.parametrize("name", EXPECTING)
def test_bundled_sweeps_meet_their_closed_forms(name: str, tmp_path: Path) -> None:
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
