"""A scene run to its :class:`~refmodel.integrate.results.Result`: the loop around the
:class:`~refmodel.integrate.stepper.Stepper` (set-up, steps, progress), sampling the
outputs every ``output_every`` steps and checking that they are finite, and the
trajectory kept for ``trace``. The step itself is refmodel.integrate.stepper's."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from refmodel.case.model import Case
from refmodel.case.pipeline import Pipeline, compile_pipeline
from refmodel.case.scene import Scene, build_scene
from refmodel.integrate.contract import FixedStepMode
from refmodel.integrate.neighbors import Neighbors
from refmodel.integrate.results import Result, Samples, Trajectory
from refmodel.integrate.stepper import Stepper

Array = NDArray[np.float64]


class TrajectoryRecorder:
    """Collects the state after every step: a few small copies a step, for few bodies."""

    def __init__(self) -> None:
        self.rows: list[tuple[int, Array, Array, Array, Array]] = []

    def add(self, stepper: Stepper) -> None:
        p = stepper.scene.particles
        self.rows.append((stepper.step, p.x.copy(), p.v.copy(), p.omega.copy(), p.radius.copy()))

    def trajectory(self) -> Trajectory:
        step, x, v, omega, radius = zip(*self.rows, strict=True)
        return Trajectory(
            np.array(step, dtype=np.int64),
            np.stack(x),
            np.stack(v),
            np.stack(omega),
            np.stack(radius),
        )


def record(samples: Samples, stepper: Stepper) -> None:
    p, n = stepper.scene.particles, stepper.scene.particles.n
    w, h = stepper.wear, stepper.heating

    def kept(values: Array | None) -> Array:
        return np.zeros(n) if values is None else values.copy()

    samples.step.append(stepper.step)
    samples.x.append(p.x.copy())
    samples.v.append(p.v.copy())
    samples.omega.append(p.omega.copy())
    samples.radius.append(p.radius.copy())
    samples.mass.append(p.mass.copy())
    samples.attrition.append(kept(None if w is None else w.attrition))
    samples.flux.append(kept(None if w is None else w.flux))
    samples.erosive.append(kept(None if w is None else w.erosive))
    samples.abrasive.append(kept(None if w is None else w.abrasive))
    samples.heating_power.append(kept(None if h is None else h.power))
    if stepper.contact_series:
        samples.normal_force.append(stepper.contact_normal_force.copy())
        samples.overlap.append(stepper.contact_overlap.copy())


def run(
    scene: Scene,
    pipeline: Pipeline | None = None,
    progress: Callable[[int, int], None] | None = None,
    neighbors: Neighbors = "auto",
    diagnostics: bool = False,
    mode: FixedStepMode | None = None,
    trace: bool = False,
    contact_series: bool = False,
    allow_unresolved: bool = False,
) -> Result:
    """Run ``scene`` for its number of steps. ``progress(step, steps)`` is called some
    200 times, and at least every 100 steps. The scene's particle arrays are advanced in
    place (the stepper holds ``v`` and ``omega`` as one array: from its start the scene's
    ``v`` and ``omega`` are views of it). ``mode``: see :class:`Stepper`; ``trace`` keeps
    every step's state (``Result.trajectory``); ``contact_series`` samples each
    particle's normal contact force (N) and overlap (m) with the time series
    (``Samples.normal_force``, ``Samples.overlap``).

    A run that cannot be physics is refused (refmodel.integrate.run_warnings.UnresolvedRun,
    a CaseError): a particle moving more than its radius in a step (from
    its initial velocity on; with ``allow_unresolved`` it is the ``tunnelling`` warning
    instead), a value that is not finite (velocities every step, the rest at each
    output and at the end). ``Result.warnings`` holds what the run found."""
    pipe = pipeline or compile_pipeline(scene.case)
    stepper = Stepper(
        scene,
        pipe,
        neighbors=neighbors,
        diagnostics=diagnostics,
        mode=mode,
        contact_series=contact_series,
        allow_unresolved=allow_unresolved,
    )
    samples = Samples()
    recorder = TrajectoryRecorder() if trace else None
    start = time.perf_counter()
    stepper.setup()
    stepper.check_finite()
    record(samples, stepper)
    if recorder is not None:
        recorder.add(stepper)
    # some 200 calls a run, and at least one every 100 steps: a caller that stops the
    # run from it (the service's wall-clock limit) is heard within 100 steps
    every = max(1, min(scene.steps // 200, 100))
    for step in range(1, scene.steps + 1):
        stepper.advance()
        if recorder is not None:
            recorder.add(stepper)
        if step % scene.output_every == 0 or step == scene.steps:
            stepper.check_finite()
            record(samples, stepper)
        if progress is not None and step % every == 0:
            progress(step, scene.steps)
    elapsed = time.perf_counter() - start
    return Result(
        scene=scene,
        pipeline=pipe,
        wear_state=stepper.wear,
        heating_state=stepper.heating,
        samples=samples,
        impacts=stepper.impacts.impacts(),
        diagnostics=stepper.diagnostics(),
        neighbor_builds=stepper.neighbor_list.builds,
        elapsed_s=elapsed,
        trajectory=None if recorder is None else recorder.trajectory(),
        warnings=stepper.warnings(),
    )


def run_case(
    case: Case,
    progress: Callable[[int, int], None] | None = None,
    neighbors: Neighbors = "auto",
    diagnostics: bool = False,
    mode: FixedStepMode | None = None,
    trace: bool = False,
    contact_series: bool = False,
    allow_unresolved: bool = False,
) -> Result:
    """Build the scene of a validated case and run it (:func:`run` has the options)."""
    return run(
        build_scene(case),
        progress=progress,
        neighbors=neighbors,
        diagnostics=diagnostics,
        mode=mode,
        trace=trace,
        contact_series=contact_series,
        allow_unresolved=allow_unresolved,
    )
