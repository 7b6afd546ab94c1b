"""1, 2 and 4 MPI ranks of the add-on on assemblies whose particles lose mass and size
(changeParticleMass, changeParticleSize) while they cross the sub-domain boundaries.

A pair across two sub-domains is computed on each rank from the ghost copy of the other
particle, so the ghost must carry the radius and mass fix attrition/step has just
shrunk. The tolerance between ranks is none: MPI moves doubles unchanged, so with
current ghosts every rank computes each contact from the numbers the serial run uses,
and only the order of a particle's contact sum could differ; on these scenes it does
not (measured: every dumped column of every sample has the same bits). Each rank count
is also checked against the reference at the assembly tolerances (harness/check/compare.py,
docs/harness.md). Without the ghosts' update (fix attrition/step before it set
rad_mass_vary_flag) 2 and 4 ranks parted from 1 rank by 1e-2 of the attrition's scale
in the cloud, and 4 ranks by 7e-4 in the bed, within 2,000 steps."""

from __future__ import annotations

import re
import shutil
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pytest
from conftest import required_engine, variant

from harness.check.compare import compare
from harness.engines.dumps import Frame
from harness.engines.liggghts.engine import LIGGGHTS_ATTRITION, CaseRun
from harness.engines.liggghts.script import box
from harness.engines.process import mpi_launcher
from harness.engines.registry import LIGGGHTS_ENGINES
from refmodel.case.model import Case
from refmodel.integrate.runner import run_case

pytestmark = pytest.mark.liggghts

ENGINE = LIGGGHTS_ENGINES[LIGGGHTS_ATTRITION]
RANKS = (1, 2, 4)
#: every particle wears, and none wears away whole (the validator asks a bound < 1)
SHRINKING = {
    "contact.settings.changeParticleMass": "on",
    "contact.settings.changeParticleSize": "on",
    "contact.settings.useAttritionLimit": "on",
}


class Scene(NamedTuple):
    """A bundled assembly with mass and size change, run for ``steps``."""

    steps: int
    #: the rank counts whose sub-domain boundaries (LIGGGHTS' own grid) shrunk
    #: particles touch across, so that each rank reads the other's as a ghost
    ghosted: tuple[int, ...]
    #: whether worn particles move from one sub-domain into another
    crosses: bool
    #: severities raised so that radii shrink by 5e-5 and more within the run
    changes: dict[str, Any]


#: free space, and a bed on a shearing floor in a box of walls
SCENES = {
    "colliding_cloud": Scene(
        2000,
        (2, 4),
        True,
        {
            "materials.1.attritionLimit": 0.05,
            "interactions.1-1.erosiveWearSeverity": 1e-4,
            "interactions.1-1.abrasiveWearSeverity": 1.0,
        },
    ),
    # 2 ranks cut the bed where no particles touch; its particles stay where they are
    "sheared_bed": Scene(
        2000,
        (4,),
        False,
        {
            "materials.1.attritionLimit": 0.05,
            "interactions.1-1.erosiveWearSeverity": 1e-4,
            "interactions.1-1.abrasiveWearSeverity": 40.0,
        },
    ),
}


def scene(name: str) -> Case:
    s = SCENES[name]
    dt = variant(name).simulation.timestep
    return variant(name, **SHRINKING, **s.changes, **{"simulation.duration": s.steps * dt})


@pytest.fixture(scope="module")
def mpirun() -> str:
    return required_engine(shutil.which("mpirun"), "mpirun is missing", "installs openmpi-bin")


def launcher(mpirun: str, ranks: int) -> list[str] | None:
    # 4 ranks on a 2-core machine: oversubscribed (harness.engines.process.mpi_launcher)
    return mpi_launcher(ranks, mpirun)


def grid(run: CaseRun) -> tuple[int, int, int]:
    """LIGGGHTS' processor grid, from its log ("1 by 2 by 2 MPI processor grid")."""
    found = re.search(r"(\d+) by (\d+) by (\d+) MPI processor grid", run.log)
    assert found, "no processor grid in the log"
    px, py, pz = (int(g) for g in found.groups())
    return px, py, pz


def owners(case: Case, cells: tuple[int, int, int], x: np.ndarray) -> np.ndarray:
    """The rank cell (flat index) owning each position: LIGGGHTS' uniform split of the
    data file's box (harness.engines.liggghts.script.box; boundary f f f keeps it)."""
    lo, hi = (np.asarray(b) for b in box(case))
    p = np.asarray(cells)
    cell = np.clip(np.floor((x - lo) / (hi - lo) * p).astype(int), 0, p - 1)
    return np.ravel_multi_index(cell.T, cells)


def ghost_contacts(case: Case, run: CaseRun, frames: list[Frame]) -> tuple[int, int]:
    """Over the samples: contacts of two shrunk particles in different sub-domains (each
    rank sees the other particle as a ghost), and moves of a worn particle into
    another sub-domain."""
    cells = grid(run)
    r0 = np.array([p.radius for p in case.bodies])
    across, moves = 0, 0
    before = None
    for frame in frames:
        c = frame.columns
        x = np.column_stack([c["x"], c["y"], c["z"]])
        r = c["radius"]
        rank = owners(case, cells, x)
        d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
        i, j = np.nonzero(np.triu(d < r[:, None] + r[None, :], k=1))
        shrunk = (r[i] < r0[i]) & (r[j] < r0[j])
        across += int(np.count_nonzero(shrunk & (rank[i] != rank[j])))
        if before is not None:
            moves += int(np.count_nonzero((rank != before) & (c["f_attrition"] > 0.0)))
        before = rank
    return across, moves


@pytest.mark.parametrize("name", sorted(SCENES))
def test_ranks_agree_bit_for_bit_and_with_the_reference(
    name: str, liggghts_attrition: str, mpirun: str, tmp_path: Path
) -> None:
    case = scene(name)
    assert ENGINE.mechanics_only_reason(case) is None
    assert ENGINE.not_runnable(case) is None
    reference = ENGINE.reference_case(case)
    result = run_case(reference)
    runs = {
        n: ENGINE.run(liggghts_attrition, case, tmp_path / f"np{n}", launcher=launcher(mpirun, n))
        for n in RANKS
    }
    frames = {n: run.frames() for n, run in runs.items()}
    # the scene is one where ghosts matter: radii shrink, and shrunk particles touch
    # across the sub-domain boundaries and move from one sub-domain into another
    final = frames[1][-1].columns
    loss = 1.0 - final["radius"] / np.array([p.radius for p in case.bodies])
    assert loss.max() >= 5e-5, loss.max()
    for n in RANKS[1:]:
        assert np.prod(grid(runs[n])) == n
        across, moves = ghost_contacts(case, runs[n], frames[n])
        assert across > 0 or n not in SCENES[name].ghosted, n
        assert moves > 0 or not SCENES[name].crosses, n
    for n in RANKS:
        by_step = {f.step: f.columns for f in frames[n]}
        reports, samples = compare(reference, result, by_step, wear=True)
        assert samples == len(result.samples.step)
        assert {"x", "v", "omega", "radius", "mass", "attrition"} <= {q.name for q in reports}
        failed = [q for q in reports if not q.passed]
        assert not failed, (n, failed)
        if n == 1:
            continue
        assert [f.step for f in frames[n]] == [f.step for f in frames[1]]
        for one, many in zip(frames[1], frames[n], strict=True):
            assert one.columns.keys() == many.columns.keys()
            for column, values in one.columns.items():
                assert many.columns[column].tobytes() == values.tobytes(), (n, one.step, column)
