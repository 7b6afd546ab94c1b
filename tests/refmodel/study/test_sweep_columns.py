"""sweep.csv's contact columns hold what their names say, each against a closed form that
tells it from its neighbours: a frictionless oblique impact keeps its tangential velocity
(tangential restitution 1, exactly: no tangential force acts) and rebounds with the
restitution asked for (e). Swapping the two columns, or writing one for the other, fails."""

from __future__ import annotations

import csv
from pathlib import Path

from conftest import variant

from refmodel.study.sweep.files import parse_vary
from refmodel.study.sweep.run import run_sweep
from refmodel.study.sweep.spec import make_sweep

#: the fixed step's restitution against e: 2.1e-4 measured at this step (4e-6 s) for
#: e = 0.5, 0.7, 0.9 (6e-5 at the case's own 5e-7 s)
RESTITUTION_TOL = 5e-4


def test_restitution_columns_are_e_and_one_without_friction(tmp_path: Path) -> None:
    case = variant(
        "oblique_pw_45",
        **{"simulation.timestep": 4e-6, "interactions.1-2.coefficientFriction": 0.0},
    )
    axis = "interactions.1-2.coefficientRestitution"
    run_sweep(make_sweep(case, [parse_vary(f"{axis}=0.5,0.7,0.9")]), tmp_path)
    with open(tmp_path / "sweep.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r[axis]) for r in rows] == [0.5, 0.7, 0.9]
    for r in rows:
        assert r["no_contact"] == ""
        assert abs(float(r["restitution"]) - float(r[axis])) < RESTITUTION_TOL
        assert float(r["tangential_restitution"]) == 1.0
