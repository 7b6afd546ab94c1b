"""The LIGGGHTS engines of ``attrition accuracy``: one point of the sweep run by
``liggghts-attrition`` (the add-on) or ``liggghts`` (stock, for a case without wear),
dumped every step and measured as the reference is
(:func:`refmodel.integrate.outcome.measure_states`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from harness.check.compare import mechanics_case
from harness.engines.dumps import dumped_column, quantity_columns
from harness.engines.liggghts.engine import LiggghtsEngine
from harness.engines.liggghts.script import addon_unsupported
from harness.engines.process import run_folder
from harness.engines.protocol import ProductionEngine
from refmodel.case.files import with_changes
from refmodel.case.model import Case
from refmodel.case.pipeline import compile_pipeline
from refmodel.integrate.outcome import ContactOutcome, Walls, measure_states
from refmodel.study.accuracy import Runner


def sweep_not_runnable(engine: LiggghtsEngine, case: Case) -> str | None:
    """Why ``engine`` cannot run ``case``'s sweep as written (its limits, or wear it
    lacks), else None."""
    reason = engine.not_runnable(case)
    if reason is not None:
        return reason
    if engine.wear:
        return addon_unsupported(case)
    # stock LIGGGHTS runs the mechanics: the case's whole run only where nothing wears
    if not compile_pipeline(case).wear:
        return None
    return f"{engine.mechanics_only_reason(case)}, and the case wears"


def addon_case(case: Case) -> Case:
    """``case`` dumped every step, with the erosive and abrasive parts written out
    under history/attrition (an output setting only: the run is the same)."""
    changes: dict[str, dict[str, Any]] = {"simulation": {"output_every": 1}}
    if case.contact.tangential_model.wears:
        changes["contact"] = {"settings": {"outputAttritionSeparate": "on"}}
    return with_changes(case, **changes)


def run_point(
    case: Case, binary: str, workdir: Path, engine: ProductionEngine
) -> tuple[ContactOutcome, float]:
    """Run ``case`` with ``binary`` as ``engine`` in ``workdir``; its outcome and the wall
    time (s) of the engine's process. Where the engine runs only the case's mechanics
    (``engine.mechanics_only_reason``: stock LIGGGHTS, LAMMPS), it runs those (for
    a case that wears nothing, all of it: see :func:`sweep_not_runnable`). Raises
    the engine's EngineError if the run fails."""
    run = addon_case(case)
    if engine.mechanics_only_reason(run) is not None:
        run = mechanics_case(run)
    out = engine.run(binary, run, workdir)
    frames = out.frames()

    def column(name: str) -> np.ndarray:
        return np.stack([dumped_column(f.columns, name) for f in frames])

    last = frames[-1].columns
    zeros = np.zeros(len(run.bodies))

    def wear(name: str) -> np.ndarray:
        """A wear output at the end; zeros without history/attrition (no wear)."""
        column = quantity_columns(name)[0]
        return last[column].copy() if column in last else zeros

    walls = Walls(
        np.array([w.axis for w in run.walls], dtype=np.intp),
        np.array([w.offset for w in run.walls], dtype=float),
        np.array([w.velocity for w in run.walls], dtype=float).reshape(-1, 3),
    )
    outcome = measure_states(
        np.array([f.step for f in frames], dtype=float) * run.simulation.timestep,
        column("x"),
        column("v"),
        column("omega"),
        column("radius"),
        walls,
        np.array(run.simulation.gravity, dtype=float),
        wear("attrition_erosive"),
        wear("attrition_abrasive"),
        wear("attrition"),
    )
    return outcome, out.wall_s


def liggghts_runner(engine: LiggghtsEngine, binary: str, workroot: Path | None = None) -> Runner:
    """A sweep runner (refmodel.accuracy.Runner) for a LIGGGHTS engine; run folders under
    ``workroot`` (kept) or in a throw-away folder."""

    def runner(case: Case, mode: str) -> tuple[ContactOutcome, float]:
        name = f"{case.name}-{case.simulation.steps}"
        with run_folder(workroot, name, "accuracy") as workdir:
            return run_point(case, binary, workdir, engine)

    return runner
