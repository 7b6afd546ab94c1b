"""The time-step sweep behind ``attrition accuracy``: how far fixed-step runs of a
two-body case are from its converged solution, and at what cost.

For each engine, integration mode and time step the case is run to its own end
time (the step is ``T / round(T / dt)``, so every point ends at the same T) and
measured (:mod:`refmodel.integrate.outcome`); the errors are relative to
:func:`refmodel.integrate.converged.solve.converged`. The observed order of convergence of a
quantity is the least-squares slope of log(error) against log(dt) over the points
whose error lies above ORDER_FLOOR. Units: SI; wall times in s.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from refmodel import analytic
from refmodel.case.files import with_changes
from refmodel.case.model import Case
from refmodel.identity import REFERENCE
from refmodel.integrate import modes as _modes
from refmodel.integrate.outcome import ContactOutcome
from refmodel.study.closed_forms import touches
from refmodel.write import md_table

#: the measured quantities: (column, what it is)
QUANTITIES = (
    ("velocity", "rebound velocity, |v - v_ref| / |v_ref| over the particles"),
    ("omega", "rebound spin, |w - w_ref| / |w_ref|"),
    ("restitution", "normal restitution of the first contact"),
    ("tangential_restitution", "tangential restitution of the first contact"),
    ("contact_duration", "duration of the first contact"),
    ("max_overlap", "largest overlap of the first contact"),
    ("xi_erosive", "erosive volume fraction at the end"),
    ("xi_abrasive", "abrasive volume fraction at the end"),
    ("attrition", "attrition at the end"),
)
NAMES = tuple(q for q, _ in QUANTITIES)
#: errors at or below this are taken as round-off (the converged solution is good
#: to about 1e-12 relative) and left out of the order fit
ORDER_FLOOR = 1e-10
#: default sweep: from a tenth to a three-thousandth of the Hertz contact time
DEFAULT_POINTS = 8
DEFAULT_COARSEST = 10.0
DEFAULT_FINEST = 3000.0
#: a reference value at or below this counts as zero (its relative error is n/a)
ZERO = 1e-300
#: a reference wear fraction at or below this times the reference's total attrition
#: is round-off (a normal impact's abrasion from a last-bit tangential velocity): n/a
WEAR_ROUNDOFF = 1e-12
WEAR = ("xi_erosive", "xi_abrasive", "attrition")


def two_body(case: Case) -> bool:
    """One or two particles (with any walls): what the sweep accepts."""
    return len(case.bodies) in (1, 2)


def _require_two_body(case: Case) -> None:
    if not two_body(case):
        raise ValueError(f"the sweep needs a case of one or two particles, not {len(case.bodies)}")


def first_contact_time(case: Case) -> float:
    """Elastic Hertz duration (s) of the case's first contact, its approach speed
    taken where free flight (with gravity) first brings the two bodies together: the
    pair of two particles, a particle and a wall of one (closed_forms.touches; an
    impact after the start, approaching)."""
    _require_two_body(case)
    pair = len(case.bodies) == 2
    found = [
        t for t in touches(case, 0) if (t.j is not None) == pair and t.time > 0.0 and t.speed > 0.0
    ]
    if not found:
        raise ValueError(
            "the case's bodies do not come together in free flight (no impact), so there "
            "is no Hertz contact time to choose the steps from: give the time steps (dts)"
        )
    c = min(found, key=lambda t: (t.time, t.m_eff, t.r_eff, t.y_eff, t.speed))
    return analytic.hertz_contact_time(c.m_eff, c.r_eff, c.y_eff, float(c.speed))


def default_timesteps(case: Case, points: int = DEFAULT_POINTS) -> list[float]:
    """Log-spaced from t_c / 10 to t_c / 3000 (t_c: :func:`first_contact_time`)."""
    return timesteps_from(first_contact_time(case), points)


def timesteps_from(tc: float, points: int = DEFAULT_POINTS) -> list[float]:
    """Log-spaced from ``tc`` / 10 to ``tc`` / 3000 (s)."""
    return [float(v) for v in np.geomspace(tc / DEFAULT_COARSEST, tc / DEFAULT_FINEST, points)]


def with_timestep(case: Case, dt: float, **changes: dict[str, object]) -> Case:
    """``case`` with time step close to ``dt`` s, a whole number of steps to the same
    end time; other tables updated from ``changes`` (``simulation={...}``)."""
    steps = max(1, round(case.simulation.duration / dt))
    sim = {"timestep": case.simulation.duration / steps, "output_every": steps}
    return with_changes(case, **{**changes, "simulation": {**sim, **changes.get("simulation", {})}})


@dataclass
class Point:
    """One run of the sweep: its errors (NaN where the reference is zero: n/a)."""

    engine: str
    mode: str
    dt: float
    steps: int
    wall_s: float
    errors: dict[str, float] = field(default_factory=dict)
    #: what was measured (kept to compare engines point by point)
    outcome: ContactOutcome | None = None


def _relative(value: object, reference: object, zero: float = ZERO) -> float:
    a, b = np.asarray(value, dtype=float), np.asarray(reference, dtype=float)
    scale = float(np.linalg.norm(b))
    if not math.isfinite(scale) or scale <= zero:
        return math.nan
    return float(np.linalg.norm(a - b)) / scale


def errors(outcome: ContactOutcome, reference: ContactOutcome) -> dict[str, float]:
    """Relative error of every quantity of QUANTITIES (NaN where the reference is 0,
    or for wear, round-off next to the reference's attrition: WEAR_ROUNDOFF)."""
    wear_zero = max(ZERO, WEAR_ROUNDOFF * float(np.max(np.abs(reference.attrition), initial=0.0)))
    return {
        q: _relative(getattr(outcome, q), getattr(reference, q), wear_zero if q in WEAR else ZERO)
        for q in NAMES
    }


def observed_order(dts: Sequence[float], errs: Sequence[float]) -> float:
    """Least-squares slope of log(err) over log(dt), over the errors above ORDER_FLOOR;
    NaN with fewer than three such points."""
    pairs = [(d, e) for d, e in zip(dts, errs, strict=True) if math.isfinite(e) and e > ORDER_FLOOR]
    if len(pairs) < 3:
        return math.nan
    x, y = np.log([d for d, _ in pairs]), np.log([e for _, e in pairs])
    return float(np.polyfit(x, y, 1)[0])


#: runs one point of an engine: (case at the point's step, mode) -> (outcome, wall s)
Runner = Callable[[Case, str], tuple[ContactOutcome, float]]


def run_reference(case: Case, mode: str) -> tuple[ContactOutcome, float]:
    """The reference (refmodel) at the case's step in fixed-step ``mode``; wall time of
    the run itself."""
    return _modes.fixed_step_mode(mode).timed_outcome(case)


@dataclass
class Sweep:
    """All points of a sweep, and the orders per (engine, mode) and quantity."""

    case: str
    end_time: float
    contact_time: float
    reference: ContactOutcome
    points: list[Point]

    def lines(self) -> list[tuple[str, str]]:
        return list(dict.fromkeys((p.engine, p.mode) for p in self.points))

    def line(self, engine: str, mode: str) -> list[Point]:
        """The points of one engine and mode, in sweep order."""
        return [p for p in self.points if (p.engine, p.mode) == (engine, mode)]

    def orders(self) -> dict[tuple[str, str], dict[str, float]]:
        out = {}
        for engine, mode in self.lines():
            pts = self.line(engine, mode)
            out[engine, mode] = {
                q: observed_order([p.dt for p in pts], [p.errors[q] for p in pts]) for q in NAMES
            }
        return out


def sweep(
    case: Case,
    dts: Sequence[float] | None = None,
    modes: Sequence[str] | None = None,
    engines: Sequence[str] = (REFERENCE,),
    runners: dict[str, Runner] | None = None,
    reference: ContactOutcome | None = None,
    done: Callable[[Point], None] | None = None,
    contact_time: float | None = None,
) -> Sweep:
    """Run the sweep. ``runners`` maps an engine's name to its runner (REFERENCE is
    :func:`run_reference`); ``modes``: the reference's fixed-step modes (default all); an
    engine other than the reference runs its own step only, the standard one it is
    compared with. ``contact_time``: the case's :func:`first_contact_time` where the
    caller has it (NaN: none), not to compute it again."""
    mode_names = modes if modes is not None else _modes.fixed_step_names()
    for m in mode_names:
        try:
            _modes.fixed_step_mode(m)
        except ValueError as err:
            raise ValueError(f"modes: {err}") from None
    runners = {REFERENCE: run_reference, **(runners or {})}
    for e in engines:
        if e not in runners:
            raise ValueError(f"engine: {e!r} is not one of {', '.join(runners)}")
    _require_two_body(case)
    if contact_time is not None and (dts is not None or math.isfinite(contact_time)):
        tc = contact_time
    else:
        try:
            tc = first_contact_time(case)
        except ValueError:
            if dts is None:
                raise
            tc = math.nan  # e.g. bodies that start in contact: the steps are given
    steps_list = timesteps_from(tc) if dts is None else [float(d) for d in dts]
    if any(not (d > 0.0 and math.isfinite(d)) for d in steps_list):
        raise ValueError("dts: every time step must be a positive number of seconds")
    ref = _modes.mode("converged").outcome(case) if reference is None else reference
    points = []
    for engine in engines:
        for mode in mode_names if engine == REFERENCE else (_modes.DEFAULT,):
            for dt in steps_list:
                at = with_timestep(case, dt)
                outcome, wall = runners[engine](at, mode)
                point = Point(
                    engine,
                    mode,
                    at.simulation.timestep,
                    at.simulation.steps,
                    wall,
                    errors(outcome, ref),
                    outcome,
                )
                points.append(point)
                if done is not None:
                    done(point)
    return Sweep(case.name, case.simulation.duration, tc, ref, points)


# -- outputs ------------------------------------------------------------------------------

COLUMNS = ("engine", "mode", "dt", "steps", "wall_s", *NAMES)


def _fmt(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.3e}"


def write_csv(result: Sweep, path: Path) -> None:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for p in result.points:
            w.writerow(
                [
                    p.engine,
                    p.mode,
                    repr(p.dt),
                    p.steps,
                    f"{p.wall_s:.6g}",
                    *(repr(p.errors[q]) if math.isfinite(p.errors[q]) else "n/a" for q in NAMES),
                ]
            )


def markdown(result: Sweep) -> str:
    """accuracy.md: the points, then the observed orders."""
    lines = [
        f"# Accuracy of case {result.case}",
        "",
        f"End time {result.end_time:.6g} s; elastic Hertz time of the first contact "
        f"t_c = {result.contact_time:.6g} s (nan: no free-flight impact). Errors are "
        "relative to the converged "
        "solution (`refmodel.converged`); n/a where the converged value is zero.",
        "",
    ]
    lines += md_table(
        COLUMNS,
        (
            [
                p.engine,
                p.mode,
                f"{p.dt:.4g}",
                str(p.steps),
                f"{p.wall_s:.3g}",
                *(_fmt(p.errors[q]) for q in NAMES),
            ]
            for p in result.points
        ),
    )
    lines += [
        "",
        f"## Observed order (slope of log error over log dt, errors above {ORDER_FLOOR:g})",
        "",
    ]
    lines += md_table(
        ["engine", "mode", *NAMES],
        (
            [
                engine,
                mode,
                *("n/a" if not math.isfinite(o) else f"{o:.2f}" for o in orders.values()),
            ]
            for (engine, mode), orders in result.orders().items()
        ),
    )
    lines += ["", "Quantities:", ""] + [f"- `{q}`: {what}" for q, what in QUANTITIES]
    return "\n".join(lines) + "\n"


PLOTTED = ("velocity", "omega", "contact_duration", "attrition")


def plot(result: Sweep, path: Path) -> None:
    """accuracy.png: error against wall time, log-log, one line per engine and mode."""
    # lazily, for start-up time: no plotting library at import
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    for ax, q in zip(axes.flat, PLOTTED, strict=True):
        for engine, mode in result.lines():
            pts = result.line(engine, mode)
            # log axes: zero and n/a errors have no place
            keep = [(p.wall_s, p.errors[q]) for p in pts if p.errors[q] > 0.0 and p.wall_s > 0.0]
            if keep:
                ax.loglog(*zip(*keep, strict=True), marker="o", label=f"{engine} / {mode}")
        ax.set_title(dict(QUANTITIES)[q].split(",")[0])
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("relative error")
        ax.grid(True, which="both", alpha=0.3)
        if ax.has_data():
            ax.legend(fontsize=8)
    fig.suptitle(f"{result.case}: accuracy against cost")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_outputs(result: Sweep, out: Path) -> dict[str, Path]:
    """accuracy.md, accuracy.csv and accuracy.png into ``out`` (created)."""
    out.mkdir(parents=True, exist_ok=True)
    files = {"md": out / "accuracy.md", "csv": out / "accuracy.csv", "png": out / "accuracy.png"}
    files["md"].write_text(markdown(result), encoding="utf-8")
    write_csv(result, files["csv"])
    plot(result, files["png"])
    return files
