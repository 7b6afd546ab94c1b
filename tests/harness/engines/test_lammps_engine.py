"""``attrition check --engine lammps``: Debian's LAMMPS against the reference in its
lammps dialect, on the bundled cases, across MPI ranks, with a planted error, a case
LAMMPS cannot express and a failing LAMMPS."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest
from conftest import CASES, FEW_BODIES, approx, planted_engine, variant
from typer.testing import CliRunner, Result

from attrition.cli import app
from harness.check.compare import check_case, mechanics_case, tolerance
from harness.engines.lammps.contacts import contact_records, read_binary_dump
from harness.engines.lammps.engine import find_lammps, post_processed_reason, run_case_lammps
from harness.engines.lammps.script import LammpsOptions, wall_fixes
from harness.engines.registry import production_engine
from refmodel import analytic
from refmodel.case.fields import sphere_mass
from refmodel.case.files import load_case

pytestmark = pytest.mark.lammps

runner = CliRunner()


def _text(output: str) -> str:
    """The output with rich's line wrapping undone."""
    return " ".join(output.split())


def _check_lammps(case: Path, binary: str, *more: str) -> Result:
    """``attrition check CASE --engine lammps --binary BINARY MORE...``."""
    return runner.invoke(app, ["check", str(case), "--engine", "lammps", "--binary", binary, *more])


@pytest.mark.parametrize("name", FEW_BODIES)
def test_every_one_and_two_body_case_passes(lammps: str, tmp_path: Path, name: str) -> None:
    """Positions, velocities and spins at every sample within 1e-9 of their scale, in
    the lammps dialect (normal and oblique impacts, walls, gravity, sliding, rolling)."""
    case = load_case(CASES / f"{name}.toml")
    r = check_case(case, production_engine("lammps"), lammps, tmp_path)
    assert r.passed, r.failure_message()
    assert r.error is None  # every sample of the reference was dumped and compared
    # the wear post-processed where it does not feed back
    # (tests/harness/engines/test_postprocess.py)
    assert r.mechanics_only == post_processed_reason(case)
    wear = {"attrition", "attritionFlux"} if r.mechanics_only is None else set()
    assert {q.name for q in r.quantities} >= {"x", "v", "omega"} | wear
    assert all(q.tolerance == tolerance(case, q.name) == 1e-9 for q in r.quantities)


#: the writer's other branches, each a bundled case changed
VARIANTS = {
    "no_history_wall": ("oblique_pw_45", {"contact.tangential": "no_history"}),
    "no_history_pair": ("oblique_pp_30", {"contact.tangential": "no_history"}),
    "hooke_no_history": ("hooke_pw", {"contact.tangential": "no_history"}),
    "hooke_oblique": ("hooke_pw", {"particles[0].velocity": [1.0, 0.5, -2.0]}),
    "shearing_wall": ("slide_to_roll", {"walls[0].velocity": [0.0, -0.25, 0.0]}),
    "elastic_wall": ("oblique_pw_45", {"interactions.1-2.coefficientRestitution": 1.0}),
    "negative_tsuji_argument": ("oblique_pw_45", {"interactions.1-2.coefficientRestitution": 0.06}),
    "last_step_off_the_grid": ("oblique_pp_30", {"simulation.output_every": 7}),
}


@pytest.mark.parametrize("label", VARIANTS)
def test_variants_pass(lammps: str, tmp_path: Path, label: str) -> None:
    """No history (pair and wall), hooke's linear_history and linear_nohistory with
    ``damping velocity``, a wall shearing in its plane (``shear``), e = 1 (``damping
    velocity`` 0), a negative tsuji argument (e = 0.06), a last step that is no multiple
    of output_every (a second dump): each within 1e-9 in the lammps dialect."""
    name, changes = VARIANTS[label]
    if "contact.tangential" in changes:
        changes = {**changes, "contact.settings": {}}
    r = check_case(variant(name, **changes), production_engine("lammps"), lammps, tmp_path)
    assert r.passed, r.failure_message()
    assert r.error is None


def test_the_contacts_dumps_carry_every_contact_at_every_step(lammps: str, tmp_path: Path) -> None:
    """``LammpsOptions(contacts=True)``: every atom at every step, and each wall fix's
    contacts, as records (harness.engines.lammps.contacts). Two spheres stacked on a plane under
    gravity, at rest: the pair carries the upper sphere's weight m g, the wall both, 2 m g,
    and only the lower sphere touches the wall (later the spin rocks them)."""
    case = mechanics_case(variant("pressed_sliding_pair"))
    run_case_lammps(lammps, case, tmp_path, LammpsOptions(contacts=True))
    steps = case.simulation.steps
    dump = read_binary_dump(tmp_path / "dump.contacts.bin")
    assert dump.step.tolist() == list(range(steps + 1))
    records = contact_records(case, tmp_path / "dump.contacts.bin", list(wall_fixes(case)))
    top = case.bodies[1]
    weight = sphere_mass(top.diameter, top.density) * 9.81
    for k in (1, 10, 100):  # placed at the static overlaps, it starts at rest
        at = records.step == k
        pair, wall = at & (records.wall < 0), at & (records.wall >= 0)
        assert records.i[pair].tolist() == [0] and records.j[pair].tolist() == [1]
        assert records.fn[pair][0] == approx(weight, rel=1e-3)
        assert records.i[wall].tolist() == [0]  # only the lower sphere
        assert records.fn[wall][0] == approx(2 * weight, rel=1e-3)


def test_an_assembly_passes_within_its_looser_bound(lammps: str, tmp_path: Path) -> None:
    report = tmp_path / "report"
    result = _check_lammps(CASES / "newtons_cradle.toml", lammps, "--report", str(report))
    assert result.exit_code == 0, result.output
    (r,) = json.loads((report / "report.json").read_text())["reports"]
    assert r["passed"] and r["engine"] == "lammps" and r["bodies"] == 6
    assert r["shortened_to"] == 4000
    assert all(q["tolerance"] == 1e-6 for q in r["quantities"])


def test_two_ranks_give_the_same_two_body_result(lammps: str, tmp_path: Path) -> None:
    report = tmp_path / "report"
    result = _check_lammps(
        CASES / "oblique_pp_30.toml", lammps, "--np", "2", "--report", str(report)
    )
    assert result.exit_code == 0, result.output
    (r,) = json.loads((report / "report.json").read_text())["reports"]
    assert r["passed"] and r["np"] == 2
    log = (report / "runs" / "oblique_pp_30" / "log.lammps").read_text()
    assert "2 by 1 by 1 MPI processor grid" in log


def _planted_lammps(tmp_path: Path, real: str, command: str, word: int) -> Path:
    """A wrapper of ``real`` that first multiplies by 1.01 the ``word``-th word of every
    line of the input script (``-in FILE``) that starts with ``command`` (e.g. the KN of
    a wall fix), then runs ``real`` with the same arguments."""
    return planted_engine(
        tmp_path / "planted-lmp",
        real,
        f"line.startswith({command!r})",
        f'" ".join(words[:{word}] + [repr(1.01 * float(words[{word}]))] + words[{word + 1}:])',
    )


def _wall_kn(name: str) -> float:
    """LAMMPS' KN = 4/3 Y* (Pa; docs/model.md, "Dialects") of the case's sphere (type 1)
    on its wall (type 2), Y* by the closed form from the case's materials."""
    case = variant(name)
    sphere, wall = case.material(1), case.material(2)
    y_eff = analytic.youngs_eff(
        sphere.youngs_modulus, sphere.poissons_ratio, wall.youngs_modulus, wall.poissons_ratio
    )
    return 4.0 / 3.0 * y_eff


@pytest.mark.parametrize(
    ("case", "command", "word", "planted"),
    [
        # the wall's KN (fix wall1_t1 type1 wall/gran granular hertz KN ...): stiffer, 1.01
        # times 4/3 Y* of normal_pw's materials 1 and 2 (7578315.513036954 Pa)
        ("normal_pw", "fix wall1_t1 ", 6, 1.01 * _wall_kn("normal_pw")),
        # the friction coefficient of the pair (pair_coeff 1 1 hertz KN C damping tsuji
        # tangential mindlin KT XGT MU): 1.01 times the case's 0.3
        ("oblique_pp_30", "pair_coeff 1 1 ", 12, 1.01 * 0.3),
    ],
    ids=["wall-stiffness", "friction"],
)
def test_a_planted_disagreement_fails_and_names_the_quantity(
    lammps: str,
    tmp_path: Path,
    case: str,
    command: str,
    word: int,
    planted: float,
) -> None:
    unplanted = check_case(
        load_case(CASES / f"{case}.toml"), production_engine("lammps"), lammps, tmp_path / "as is"
    )
    assert unplanted.passed, unplanted.failure_message()
    wrapper = _planted_lammps(tmp_path, lammps, command, word)
    report = tmp_path / "report"
    result = _check_lammps(CASES / f"{case}.toml", str(wrapper), "--report", str(report))
    assert result.exit_code == 1, result.output
    # the wrapper really edited the script the harness wrote
    script = (report / "runs" / case / "in.lammps").read_text()
    (line,) = [ln for ln in script.splitlines() if ln.startswith(command)]
    # the script's number times 1.01 as the wrapper wrote it: measured equal to the bit to
    # the value derived from the case (1e-15 allows an ulp of the script's text)
    assert float(line.split()[word]) == approx(planted, rel=1e-15)
    (r,) = json.loads((report / "report.json").read_text())["reports"]
    assert r["error"] is None and not r["passed"]
    failed = {q["name"] for q in r["quantities"] if not q["passed"]}
    assert "v" in failed
    assert f"FAIL {case}: " in _text(result.output)


def test_a_case_lammps_cannot_express_is_reported_not_runnable(lammps: str, tmp_path: Path) -> None:
    """Hooke with two sizes of one type: LAMMPS' Hooke stiffness is one number a type
    pair, LIGGGHTS' (and the reference's) depends on the contact's m* and R*."""
    text = (CASES / "hooke_pw.toml").read_text().replace('"hooke_pw"', '"hooke_two_sizes"')
    # a second sphere of type 1, twice as large, away from the first
    text += (
        "\n[[particles]]\ntype = 1\ndiameter = 0.02\ndensity = 2500.0\n"
        "position = [0.05, 0.0, 0.02]\n"
    )
    path = tmp_path / "hooke_two_sizes.toml"
    path.write_text(text)
    report = tmp_path / "report"
    result = _check_lammps(path, lammps, "--report", str(report))
    assert result.exit_code == 0, result.output
    (r,) = json.loads((report / "report.json").read_text())["reports"]
    assert r["not_runnable"].startswith("contact.normal: hooke's stiffness")
    assert "not runnable in lammps: contact.normal: hooke's" in _text(result.output)
    assert not (report / "runs" / "hooke_two_sizes" / "in.lammps").exists()


def test_a_lammps_error_is_a_failed_case_with_its_log_lines(lammps: str, tmp_path: Path) -> None:
    """A LAMMPS that stops on an ERROR (here a command it does not know, appended to the
    script by a wrapper): a failed case whose report carries LAMMPS' ERROR line."""
    wrapper = tmp_path / "lmp-bad-script"
    wrapper.write_text(
        f"""#!/bin/bash
set -eu
echo "no_such_command 1" >> in.lammps
exec "{lammps}" "$@"
"""
    )
    wrapper.chmod(0o755)
    report = tmp_path / "report"
    result = _check_lammps(CASES / "normal_pw.toml", str(wrapper), "--report", str(report))
    assert result.exit_code == 1, result.output
    assert "Traceback" not in _text(result.output)
    (r,) = json.loads((report / "report.json").read_text())["reports"]
    assert r["error"] == "LAMMPS failed (exit 1):"
    assert any(
        line.startswith("ERROR: Unknown command: no_such_command") for line in r["log_lines"]
    )
    assert "ERROR: Unknown command" in (report / "report.md").read_text()


def test_a_missing_lammps_binary_is_a_bad_argument(tmp_path: Path) -> None:
    result = _check_lammps(CASES / "normal_pw.toml", str(tmp_path / "no-lmp"))
    assert result.exit_code == 2, result.output
    assert "not an executable file" in _text(result.output)


def test_the_lammps_binary_is_dollar_lammps_first(
    lammps: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """$LAMMPS names the binary the harness and the suite's LAMMPS tests run (the
    ``lammps`` fixture is find_lammps'), else ``lmp`` on PATH; a binary asked for is
    never replaced by another. The run through $LAMMPS is a check that passes."""
    marker = tmp_path / "ran"
    wrapper = tmp_path / "my-lmp"
    wrapper.write_text(f'#!/bin/sh\ntouch "{marker}"\nexec "{lammps}" "$@"\n')
    wrapper.chmod(0o755)
    monkeypatch.setenv("LAMMPS", str(wrapper))
    engine = production_engine("lammps")
    assert find_lammps() == engine.find() == str(wrapper)
    case = load_case(CASES / "normal_pw.toml")
    report = check_case(case, engine, engine.find() or "", tmp_path / "run")
    assert report.passed and marker.is_file(), report.failure_message()
    monkeypatch.delenv("LAMMPS")
    assert find_lammps() == shutil.which("lmp")
    assert find_lammps(str(tmp_path / "no-lmp")) is None


def test_a_sweep_runs_as_lammps_ensembles(lammps: str) -> None:
    """A sweep's members run as one LAMMPS ensemble (harness/check/ensemble.py), each within
    the single-case tolerances of the reference's lammps dialect, and the sweep's
    closed forms hold in LAMMPS too."""
    result = runner.invoke(
        app,
        [
            "check",
            "--sweep",
            "normal_pw_speed",
            "--engine",
            "lammps",
            "--binary",
            lammps,
            "--quiet",
        ],
    )
    assert result.exit_code == 0, result.output
    assert re.search(r"(\d+) of \1 members pass in lammps", _text(result.output)), result.output
