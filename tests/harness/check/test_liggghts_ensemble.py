"""LIGGGHTS ensembles (harness/check/ensemble.py): many members in one LIGGGHTS process,
each within the single-case tolerances of the reference's ensemble, and each equal
bit for bit to itself run alone by LIGGGHTS; and ``attrition check --sweep``."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import variant
from typer.testing import CliRunner

from attrition.cli import app
from harness.check.ensemble import check_ensemble, groups, place, reach, still_axes
from harness.engines.liggghts.engine import LIGGGHTS, LIGGGHTS_ATTRITION
from harness.engines.registry import liggghts_engine
from refmodel.case.model import Case


def _members(base: str, n: int, seed: int, stiffness: bool = True) -> list[Case]:
    """``n`` variants of a bundled case: the first particle's speed scaled and (if
    ``stiffness``) the materials' stiffness drawn at random, at most 600 steps."""
    rng = np.random.default_rng(seed)
    case = variant(base)
    dt = case.simulation.timestep
    out = []
    for _ in range(n):
        v = np.asarray(case.bodies[0].velocity) * rng.uniform(0.5, 2.0)
        changes: dict[str, Any] = {
            "particles[0].velocity": [float(c) for c in v],
            "simulation.duration": dt * min(case.simulation.steps, 600),
        }
        for t, m in case.materials.items() if stiffness else ():
            changes[f"materials.{t}.youngsModulus"] = m.youngs_modulus * rng.uniform(1.0, 1.6)
        out.append(variant(base, **changes))
    return out


def test_members_are_placed_beyond_reach_of_each_other() -> None:
    members = _members("oblique_pp_30", 12, 1)
    placed = place(members)
    gaps = []
    for a in range(len(members)):
        for b in range(a):
            gaps.append(float(np.linalg.norm(placed.offsets[a] - placed.offsets[b])))
    worst = max(reach(c) for c in members) * 2 + 2 * max(c.skin for c in members)
    biggest = max(p.diameter for c in members for p in c.bodies)
    assert min(gaps) > worst + 2 * biggest
    # two-sphere members of other materials share a process, each with types of its own
    assert len(groups(members)) == 1
    assert placed.case.n_types == len(members)


def test_sphere_wall_members_share_their_wall_per_material() -> None:
    same = _members("oblique_pw_45", 4, 2, stiffness=False)
    other = _members("oblique_pw_45", 3, 3)
    parts = groups([*same, *other])
    assert sorted(len(p) for p in parts) == [1, 1, 1, 4]
    placed = place(same)
    axis = same[0].walls[0].axis
    assert np.all(placed.offsets[:, axis] == 0.0)  # moved in the wall's plane only


@pytest.mark.parametrize(
    ("base", "engine"),
    [
        ("oblique_pp_30", LIGGGHTS_ATTRITION),
        ("species_mass_size", LIGGGHTS_ATTRITION),
        ("chung_ooi_4_alumina_oblique", LIGGGHTS_ATTRITION),
        ("headon_pp_damped", LIGGGHTS),
    ],
)
def test_every_member_is_within_the_single_case_tolerances(
    base: str, engine: str, liggghts: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    binary = liggghts_attrition if engine == LIGGGHTS_ATTRITION else liggghts
    members = _members(base, 8, 4)
    if base == "chung_ooi_4_alumina_oblique":  # one material: one process
        members = _members(base, 8, 4, stiffness=False)
    check = check_ensemble(members, liggghts_engine(engine), binary, tmp_path)
    assert check.error is None
    assert len(check.members) == len(members)
    assert check.passed, [m.errors for m in check.members if not m.passed]
    quantities = set(check.members[0].errors)
    assert {"x", "v", "omega"} <= quantities
    if engine == LIGGGHTS_ATTRITION:
        assert "attrition" in quantities
    else:
        assert check.mechanics_only is not None


def test_two_ranks_run_an_ensemble(liggghts_attrition: str, tmp_path: Path) -> None:
    if shutil.which("mpirun") is None:
        pytest.fail("mpirun is missing; make setup installs openmpi-bin")
    members = _members("oblique_pp_30", 8, 5)
    check = check_ensemble(
        members, liggghts_engine(LIGGGHTS_ATTRITION), liggghts_attrition, tmp_path, np_ranks=2
    )
    assert check.passed, check.error or [m.errors for m in check.members if not m.passed]


@pytest.mark.parametrize("base", ["oblique_pp_30", "oblique_pw_45"])
def test_a_member_equals_itself_run_alone(
    base: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    """No member feels another, and the shift keeps the bits: the members go in a row
    along an axis none of them moves along, so LIGGGHTS gives a member in the ensemble
    the same bits as the member run alone where it is (all but the shifted coordinate,
    which is the member's own plus the shift)."""
    # sphere-wall members share their wall with its material: one material set
    members = _members(base, 6, 6, stiffness=base == "oblique_pp_30")
    (axis,) = still_axes(members)[:1]
    engine = liggghts_engine(LIGGGHTS_ATTRITION)
    placed = place(members)
    assert np.count_nonzero(placed.offsets[:, [a for a in range(3) if a != axis]]) == 0
    together = engine.run(liggghts_attrition, placed.case, tmp_path / "all").frames()[-1]
    shifted = "xyz"[axis]
    for k in (1, 4):
        alone = engine.run(liggghts_attrition, members[k], tmp_path / f"alone{k}").frames()[-1]
        rows = slice(int(placed.first[k]), int(placed.first[k] + placed.count[k]))
        for column, values in alone.columns.items():
            if column in ("id", "type"):
                continue
            got = together.columns[column][rows]
            if column == shifted:
                np.testing.assert_allclose(got - placed.offsets[k, axis], values, atol=1e-15)
            else:
                assert got.tobytes() == values.tobytes(), column


def test_a_sweep_checks_in_liggghts_with_its_expectations(
    liggghts_attrition: str, tmp_path: Path
) -> None:
    """attrition check --sweep end to end: every member against the reference, the
    bundled sweep's closed forms in both engines, the report's files."""
    result = CliRunner().invoke(
        app, ["check", "--sweep", "chung_ooi_4_angles", "--report", str(tmp_path), "--quiet"]
    )
    assert result.exit_code == 0, result.output
    assert "21 of 21 members pass" in result.output
    data = json.loads((tmp_path / "sweep_check.json").read_text())
    assert data["passed"] and data["members"] == 21 and data["processes"] == 1
    engine_checks = data["expect"][LIGGGHTS_ATTRITION]
    assert {r["quantity"] for r in engine_checks if r["applied"]} == {"vx", "vz", "omegay"}
    assert all(r["passed"] for r in [*engine_checks, *data["expect"]["reference"]])
    rows = (tmp_path / "sweep_check.csv").read_text().splitlines()
    assert len(rows) == 22 and rows[0].startswith("member,impact.angle,")
    assert (tmp_path / "error_map.png").read_bytes().startswith(b"\x89PNG")


def test_a_sweep_member_outside_the_engine_is_named(liggghts: str, tmp_path: Path) -> None:
    result = CliRunner().invoke(
        app,
        [
            "check",
            "--sweep",
            "normal_pw",
            "--vary",
            "materials.1.youngsModulus=1e6,5e6",
            "--engine",
            LIGGGHTS,
            "--quiet",
        ],
    )
    assert result.exit_code == 1
    assert "youngsModulus" in result.output and "minimum" in result.output
