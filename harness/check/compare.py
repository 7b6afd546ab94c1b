"""The cross-check: one case run by a production engine and by the reference, compared
sample by sample.

``check_case`` runs the case in an engine (harness.engines: LIGGGHTS writes its input
script and runs it), runs refmodel on the same case (in the engine's dialect) and
compares every dumped sample quantity by quantity against a tolerance relative to the
quantity's scale over the run (see docs/harness.md). A failed run becomes a failed
:class:`CaseReport` carrying the relevant log lines; a case outside the engine's limits
(harness/engines/liggghts/limits.py) a report that is neither passed nor failed, with the reason.
"""

from __future__ import annotations

import subprocess
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from harness.engines.dumps import compared_quantities, dumped_column
from harness.engines.liggghts.engine import LiggghtsError, run_liggghts
from harness.engines.liggghts.limits import ADDON_TANGENTIAL
from harness.engines.process import EngineError, EngineNotRunnable, mpi_launcher
from harness.engines.protocol import ProductionEngine
from refmodel.case.files import with_changes
from refmodel.case.model import CHECK_QUANTITIES, Case
from refmodel.case.scene import Particles
from refmodel.case.tables import ContactSettings
from refmodel.integrate.results import Result, Samples
from refmodel.integrate.run_warnings import UnresolvedRun
from refmodel.study.runs import run_advised
from refmodel.wear.accounting import coating_left, species_left

#: assemblies (more than 2 bodies) are compared over their first steps only: granular
#: chaos amplifies the round-off of a differently ordered contact sum (docs/harness.md)
ASSEMBLY_HORIZON = 4000
FEW_BODIES = 2

#: quantity -> (relative tolerance for <= 2 bodies, for assemblies); docs/harness.md
DEFAULT_TOLERANCES: dict[str, tuple[float, float]] = {
    "x": (1e-9, 1e-6),
    "v": (1e-9, 1e-6),
    "omega": (1e-9, 1e-6),
    "radius": (1e-9, 1e-6),
    "mass": (1e-9, 1e-6),
    "attrition": (1e-9, 1e-6),
    "attritionFlux": (1e-9, 1e-6),
    "attrition_erosive": (1e-9, 1e-6),
    "attrition_abrasive": (1e-9, 1e-6),
    "coating": (1e-9, 1e-6),
    "surfaceLiquidContent": (1e-9, 1e-6),
    "frictionalHeatingPower": (1e-9, 1e-6),
    "frictionalHeat": (1e-9, 1e-6),
    "species_mass": (1e-9, 1e-6),
}
assert tuple(DEFAULT_TOLERANCES) == CHECK_QUANTITIES
#: absolute floor of a quantity's scale (its unit), so that a quantity that stays zero
#: does not divide by zero; positions in m, speeds in m/s and rad/s. Wear (a fraction
#: of the volume) and heat (J) below 1e-15 are round-off of a contact's motion: a head-on
#: contact abrades some 1e-25 through the last bits of its tangential velocity, and a
#: run shifted in space (an ensemble member) rounds those bits differently.
SCALE_FLOORS: dict[str, float] = {
    "x": 1e-3,
    "v": 1e-6,
    "omega": 1e-6,
    "attrition": 1e-15,
    "attrition_erosive": 1e-15,
    "attrition_abrasive": 1e-15,
    "frictionalHeat": 1e-15,
}
TINY_SCALE = 1e-300
MAX_LOG_LINES = 20


@dataclass
class QuantityReport:
    """One quantity over all compared samples; errors in the quantity's unit."""

    name: str
    max_abs: float
    max_rel: float
    scale: float
    tolerance: float
    worst_step: int
    passed: bool


@dataclass
class Series:
    """What the plot shows: one particle's ``label`` against time, both engines."""

    label: str
    time: list[float] = field(default_factory=list)
    reference: list[float] = field(default_factory=list)
    engine: list[float] = field(default_factory=list)


@dataclass
class CaseReport:
    """The outcome of one case's cross-check."""

    case: str
    engine: str
    binary: str
    np: int
    bodies: int
    steps: int
    passed: bool
    #: why the engine cannot run the case (its limits, or its own answer when asked to
    #: run it), else None: then nothing was compared, and the case is neither passed
    #: nor failed
    not_runnable: str | None = None
    #: the steps the case was shortened to (assemblies), else None
    shortened_to: int | None = None
    #: why only the mechanics were compared, else None
    mechanics_only: str | None = None
    #: how the engine's wear was had, where the engine computes none (LAMMPS: from its
    #: contacts, harness.engines.postprocess), else None
    post_processed: str | None = None
    #: wall time of that post-processing (reading the contacts included), s
    postprocess_s: float = 0.0
    samples: int = 0
    quantities: list[QuantityReport] = field(default_factory=list)
    error: str | None = None
    log_lines: list[str] = field(default_factory=list)
    #: wall time of the whole check (inputs, engine, reference, comparison), s
    elapsed_s: float = 0.0
    #: wall time of the engine's run (its inputs written, the process start to exit), s
    engine_s: float = 0.0
    #: wall time of the reference run alone (``run_case``), s; 0 if it did not run
    reference_s: float = 0.0
    series: Series | None = None
    #: what the runs found about their numbers: records (code, particle, step, message,
    #: refmodel.integrate.run_warnings) with the ``source`` that found them, "reference"
    #: (its advisor and its run); the engines report none in a form read here
    warnings: list[dict[str, Any]] = field(default_factory=list)

    @property
    def warning_codes(self) -> list[str]:
        """The codes of :attr:`warnings`, each once, in order."""
        return list(dict.fromkeys(w["code"] for w in self.warnings))

    @property
    def failed(self) -> bool:
        """Ran and did not pass (a case not runnable in the engine has not failed)."""
        return not self.passed and self.not_runnable is None

    @property
    def status(self) -> str:
        """``pass``, ``FAIL`` or ``not runnable``."""
        if self.not_runnable is not None:
            return "not runnable"
        return "pass" if self.passed else "FAIL"

    @property
    def time_ratio(self) -> float | None:
        """Engine wall time / reference wall time, None if the reference did not run."""
        return self.engine_s / self.reference_s if self.reference_s > 0 else None

    def run_notes(self) -> list[str]:
        """What was run other than the case as written: an assembly shortened, the
        mechanics alone (and why), the wear post-processed (and its wall time)."""
        notes = []
        if self.shortened_to is not None:
            notes.append(f"shortened to its first {self.shortened_to} steps (an assembly)")
        if self.mechanics_only is not None:
            notes.append(f"mechanics only: {self.mechanics_only}")
        if self.post_processed is not None:
            notes.append(f"{self.post_processed}: {self.postprocess_s:.2f} s")
        return notes

    def worst(self) -> QuantityReport | None:
        """The quantity furthest from (or beyond) its tolerance."""
        if not self.quantities:
            return None
        return max(self.quantities, key=lambda q: q.max_rel / q.tolerance)

    def status_line(self) -> str:
        """:attr:`status`, with the warnings' codes: ``pass (warnings: tunnelling)``."""
        codes = self.warning_codes
        return f"{self.status} (warnings: {', '.join(codes)})" if codes else self.status

    def failure_message(self) -> str:
        if self.not_runnable is not None:
            return f"not runnable in {self.engine}: {self.not_runnable}"
        if self.error is not None:
            return self.error
        worst = self.worst()
        if worst is None:
            return "nothing compared"
        verdict = "exceeds" if not worst.passed else "within"
        return (
            f"{worst.name}: relative error {worst.max_rel:.3g} at step {worst.worst_step} "
            f"{verdict} tolerance {worst.tolerance:.3g}"
        )

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "time_ratio": self.time_ratio}


def shortened(case: Case) -> tuple[Case, int | None]:
    """An assembly cut to its first ASSEMBLY_HORIZON steps (and that number), else the case."""
    if len(case.bodies) > FEW_BODIES and case.simulation.steps > ASSEMBLY_HORIZON:
        duration = ASSEMBLY_HORIZON * case.simulation.timestep
        return with_changes(case, simulation={"duration": duration}), ASSEMBLY_HORIZON
    return case, None


def mechanics_case(case: Case) -> Case:
    """The case without its wear: tangential ``history`` (``no_history`` stays) and no
    settings, which stock LIGGGHTS can run."""
    return with_changes(
        case, contact={"tangential": case.contact.tangential_model.mechanics, "settings": {}}
    )


def tolerance(case: Case, quantity: str) -> float:
    """The case's ``[check]`` tolerance of ``quantity``, else the default for its size."""
    if quantity in case.check:
        return case.check[quantity]
    few, assembly = DEFAULT_TOLERANCES[quantity]
    return few if len(case.bodies) <= FEW_BODIES else assembly


def _scale(name: str, series: list[np.ndarray]) -> float:
    peak = float(np.max(np.abs(np.asarray(series)))) if series else 0.0
    return max(peak, SCALE_FLOORS.get(name, TINY_SCALE))


#: the reference's series of each compared quantity: per-sample arrays of its samples
SERIES: dict[str, Callable[[Samples, Particles], list[np.ndarray]]] = {
    "x": lambda s, p: s.x,
    "v": lambda s, p: s.v,
    "omega": lambda s, p: s.omega,
    "attrition": lambda s, p: s.attrition,
    "attritionFlux": lambda s, p: s.flux,
    "attrition_erosive": lambda s, p: s.erosive,
    "attrition_abrasive": lambda s, p: s.abrasive,
    "coating": lambda s, p: [coating_left(p.coating0, a) for a in s.attrition],
    "surfaceLiquidContent": lambda s, p: [p.surface_liquid for _ in s.step],
    "frictionalHeatingPower": lambda s, p: s.heating_power,
    "species_mass": lambda s, p: [species_left(p.species0, a, p.mass0) for a in s.attrition],
    "mass": lambda s, p: s.mass,
    "radius": lambda s, p: s.radius,
}


def expected_series(
    result: Result, settings: ContactSettings | None
) -> dict[str, list[np.ndarray]]:
    """Reference value of every compared quantity at every sample (quantity name ->
    per-sample arrays), for harness.engines.dumps.compared_quantities(settings): with
    wear, ``settings`` are those the engine is told (script.addon_settings); None: the
    mechanics alone."""
    s, p = result.samples, result.scene.particles
    return {name: SERIES[name](s, p) for name in compared_quantities(settings)}


def _series(
    case: Case, result: Result, frames: dict[int, dict[str, np.ndarray]], wear: bool
) -> Series:
    """Attrition of the most worn particle, or (no wear) the velocity component of the
    particle that changes most."""
    s, ids = result.samples, result.scene.particles.ids
    if wear:
        final = np.asarray(s.attrition[-1])
        k, d = int(np.argmax(final)), -1
        label = f"attrition of particle {ids[k]}"
    else:
        v = np.asarray(s.v)
        spread = v.max(axis=0) - v.min(axis=0)
        k, d = (int(i) for i in np.unravel_index(int(np.argmax(spread)), spread.shape))
        label = f"v{'xyz'[d]} of particle {ids[k]} (m/s)"
    out = Series(label)
    for n, step in enumerate(s.step):
        if step not in frames:
            continue
        ref = s.attrition[n][k] if wear else s.v[n][k, d]
        frame = frames[step]
        lig = dumped_column(frame, "attrition")[k] if wear else dumped_column(frame, "v")[k, d]
        out.time.append(step * case.simulation.timestep)
        out.reference.append(float(ref))
        out.engine.append(float(lig))
    return out


def compare(
    case: Case, result: Result, frames: dict[int, dict[str, np.ndarray]], wear: bool
) -> tuple[list[QuantityReport], int]:
    """Per-quantity errors of the dumped ``frames`` against ``result``; and the number of
    samples compared."""
    s = result.samples
    # what the add-on is told, from the pipeline the reference ran
    told = result.pipeline.staged_settings(case).settings if wear else None
    expected = expected_series(result, told)
    reports = []
    common = [n for n, step in enumerate(s.step) if step in frames]
    for name, series in expected.items():
        scale = _scale(name, series)
        worst_abs, worst_step = 0.0, s.step[0]
        for n in common:
            err = float(np.max(np.abs(series[n] - dumped_column(frames[s.step[n]], name))))
            if not err <= worst_abs:  # NaN counts as worst
                worst_abs, worst_step = err, s.step[n]
        tol = tolerance(case, name)
        rel = worst_abs / scale
        reports.append(QuantityReport(name, worst_abs, rel, scale, tol, worst_step, rel <= tol))
    if told is not None and told.on("heating_tangential_history"):
        # the reference keeps only the final cumulative heat: compared at the last step
        last = s.step[-1]
        if last in frames:
            scale = _scale("frictionalHeat", [result.heat])
            err = float(np.max(np.abs(result.heat - frames[last]["f_frictionalHeat"])))
            tol = tolerance(case, "frictionalHeat")
            reports.append(
                QuantityReport(
                    "frictionalHeat", err, err / scale, scale, tol, last, err / scale <= tol
                )
            )
    return reports, len(common)


def check_case(
    case: Case,
    engine: ProductionEngine,
    binary: str,
    workdir: Path,
    np: int = 1,
    timeout_s: float = 600.0,
    allow_unresolved: bool = False,
) -> CaseReport:
    """Run ``case`` with ``binary`` as the production ``engine`` and with the reference
    (in the engine's dialect: ``reference_case``); compare them.

    A reference run that cannot be physics (a particle moving more than min(its
    radius, the skin) in a step, a value not finite: refmodel.integrate.run_warnings
    .UnresolvedRun) fails the case with the reason; with ``allow_unresolved`` both
    codes run a tunnelling scene (parity is meaningful even when both tunnel) and the
    report carries the ``tunnelling`` warning.

    Where the engine runs only the mechanics of a case (``mechanics_only_reason``:
    stock LIGGGHTS, a setting the add-on lacks), both run the case without its wear
    (:func:`mechanics_case`). A case outside the engine's limits is not run, and one the
    engine refuses when run (EngineNotRunnable) is not compared: its report says why
    (``not_runnable``)."""
    start = time.perf_counter()
    run, shortened_to = shortened(case)
    mechanics_only = engine.mechanics_only_reason(run)
    if mechanics_only is not None:
        run = mechanics_case(run)
    report = CaseReport(
        case=case.name,
        engine=engine.name,
        binary=binary,
        np=np,
        bodies=len(case.bodies),
        steps=run.simulation.steps,
        passed=False,
        not_runnable=engine.not_runnable(run),
        shortened_to=shortened_to,
        mechanics_only=mechanics_only,
    )
    if report.not_runnable is not None:
        report.elapsed_s = time.perf_counter() - start
        return report
    # the reference first: a run it refuses as not physics costs no engine time, and
    # with allow_unresolved its warnings are reported even if the engine then fails
    started = time.perf_counter()
    reference = engine.reference_case(run)
    try:
        result = run_advised(reference, allow_unresolved=allow_unresolved)
    except UnresolvedRun as err:
        report.reference_s = time.perf_counter() - started
        report.error = (
            f"the reference refuses the run: {err} (attrition check --allow-unresolved "
            "compares it all the same)"
        )
        report.elapsed_s = time.perf_counter() - start
        return report
    report.reference_s = time.perf_counter() - started
    report.warnings = [{**w.record(), "source": "reference"} for w in result.warnings]
    launcher = mpi_launcher(np)
    started = time.perf_counter()
    try:
        out = engine.run(binary, run, workdir, timeout_s, launcher)
        report.engine_s = out.wall_s
        report.post_processed = getattr(out, "post_processed", None)
        report.postprocess_s = getattr(out, "postprocess_s", 0.0)
        # paired with the reference's particles by atom id, whatever order the engine
        # gives (ValueError if its atoms are not the case's)
        frames = {f.step: f.in_body_order(run.body_ids).columns for f in out.frames()}
    except EngineNotRunnable as err:  # the engine's own answer, when asked to run it
        report.engine_s = time.perf_counter() - started
        report.not_runnable = str(err)
        report.elapsed_s = time.perf_counter() - start
        return report
    except EngineError as err:
        report.engine_s = time.perf_counter() - started
        report.error = str(err).splitlines()[0]
        report.log_lines = str(err).splitlines()[1:][-MAX_LOG_LINES:]
        report.elapsed_s = time.perf_counter() - start
        return report
    except (OSError, ValueError, IndexError) as err:
        report.error = f"cannot read the output of {engine.name}: {err}"
        report.elapsed_s = time.perf_counter() - start
        return report
    run = reference
    wear = mechanics_only is None
    report.quantities, report.samples = compare(run, result, frames, wear)
    missing = [step for step in result.samples.step if step not in frames]
    if missing:
        report.error = (
            f"{engine.name} dumped {report.samples} of the reference's "
            f"{len(result.samples.step)} samples (missing: step "
            f"{', '.join(str(m) for m in missing[:5])}"
            f"{' ...' if len(missing) > 5 else ''})"
        )
    report.passed = report.error is None and all(q.passed for q in report.quantities)
    report.series = _series(run, result, frames, wear)
    report.elapsed_s = time.perf_counter() - start
    return report


PROBE_SCRIPT = """atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region box block 0 1 0 1 0 1
create_box 1 box
pair_style gran model hertz tangential history/attrition
"""


def has_attrition(binary: str) -> bool:
    """Whether ``binary`` knows tangential ``history/attrition``: listed by ``binary -h``
    among the tangential models, or (the add-on registers it at run time, after the
    help text is printed) accepted by a four-line probe script."""
    with tempfile.TemporaryDirectory(prefix="probe-") as tmp:
        try:  # in tmp: LIGGGHTS writes log.liggghts into its folder even for -h
            proc = subprocess.run(
                [binary, "-h"],
                capture_output=True,
                text=True,
                errors="replace",
                timeout=30,
                check=False,
                stdin=subprocess.DEVNULL,
                cwd=tmp,
            )
        except (OSError, subprocess.SubprocessError):
            return False
        text = proc.stdout + proc.stderr
        section = text.split("Tangential models for pair gran:", 1)
        listed = section[1].split("* ", 1)[0].split() if len(section) == 2 else []
        if all(model in listed for model in ADDON_TANGENTIAL):
            return True
        try:
            run_liggghts(binary, PROBE_SCRIPT, Path(tmp), timeout_s=30)
        except (LiggghtsError, OSError):
            return False
    return True
