"""The accuracy report over many two-body cases (``attrition accuracy --all``): one
sweep (:mod:`refmodel.accuracy`) a case, then per case and engine/mode the observed
orders, the largest time step that keeps the attrition error under 1 %, the wall time
to reach 1e-6, and the converged mode's own cost to reach 1e-9. Units: SI; wall
times in s."""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from refmodel.case.model import Case
from refmodel.identity import REFERENCE
from refmodel.integrate.converged import UnsupportedCase, converged
from refmodel.study import accuracy
from refmodel.study.accuracy import Point, Sweep, two_body
from refmodel.study.advisor import Advice, advise
from refmodel.write import md_table

#: the quantities whose orders the summary reports
SUMMARY_ORDERS = ("velocity", "restitution", "contact_duration", "max_overlap", "attrition")
#: the fixed-step target and the converged mode's target (relative errors)
FIXED_TARGET = 1e-6
CONVERGED_TARGET = 1e-9
#: the attrition error the "largest time step" column keeps below
ATTRITION_BUDGET = 0.01
#: the converged mode measured against itself: tolerances tried, and the reference one
CONVERGED_RTOLS = (1e-8, 1e-9, 1e-10, 1e-11)
CONVERGED_REFERENCE_RTOL = 1e-13
#: a case whose bodies start in contact has no impact to take t_c from; its sweep
#: spans the advisor's contact time / 10 .. / RESTING_FINEST (long runs: each point
#: steps the whole resting phase, so the finest step is kept coarser than for impacts)
RESTING_FINEST = 1000.0


def case_timesteps(
    case: Case, points: int = accuracy.DEFAULT_POINTS, advice: Advice | None = None
) -> tuple[list[float], float, str]:
    """The sweep's time steps (s) for ``case``, the contact time t_c (s) they come from,
    and where t_c comes from: the first impact's Hertz time, or, for bodies that start
    in contact, the shortest contact time of the advisor (refmodel.advisor; ``advice``:
    its advice on ``case`` where the caller has it)."""
    try:
        tc = accuracy.first_contact_time(case)
    except ValueError:
        pass
    else:
        return accuracy.timesteps_from(tc, points), tc, "impact"
    advice = advise(case) if advice is None else advice
    times = [c.contact_time for c in advice.contacts if c.contact_time is not None]
    if not times:
        raise ValueError(
            "no contact time: neither an impact nor the advisor gives one; give the "
            "time steps (dts)"
        )
    tc = min(times)
    dts = np.geomspace(tc / accuracy.DEFAULT_COARSEST, tc / RESTING_FINEST, points)
    return [float(v) for v in dts], tc, "advisor"


def rayleigh_time(case: Case, advice: Advice | None = None) -> float:
    """The shortest Rayleigh time (s) of the case's particle types (the advisor's;
    ``advice``: its advice on ``case`` where the caller has it)."""
    return min(t.rayleigh_time for t in (advise(case) if advice is None else advice).types)


@dataclass
class ConvergedCost:
    """The converged mode against itself (rtol CONVERGED_REFERENCE_RTOL): per tried
    rtol its wall time (s, best of a few) and errors in rebound velocity and attrition;
    ``chosen``: the fastest rtol with both <= CONVERGED_TARGET (None: none)."""

    rtols: list[float]
    wall_s: list[float]
    velocity: list[float]
    attrition: list[float]
    chosen: int | None

    @property
    def wall_to_target(self) -> float:
        return math.nan if self.chosen is None else self.wall_s[self.chosen]


def _ok(err: float, target: float) -> bool:
    return not math.isfinite(err) or err <= target  # n/a: nothing to miss


def converged_cost(
    case: Case, rtols: Sequence[float] = CONVERGED_RTOLS, repeats: int = 3
) -> ConvergedCost:
    """Measure the converged mode's error and cost at each of ``rtols``."""
    ref = converged(case, rtol=CONVERGED_REFERENCE_RTOL)
    walls, vel, att = [], [], []
    for rtol in rtols:
        best = math.inf
        for _ in range(repeats):  # these runs take milliseconds: keep the least noisy
            start = time.perf_counter()
            outcome = converged(case, rtol=rtol)
            best = min(best, time.perf_counter() - start)
        errs = accuracy.errors(outcome, ref)
        walls.append(best)
        vel.append(errs["velocity"])
        att.append(errs["attrition"])
    good = [
        k
        for k in range(len(rtols))
        if _ok(vel[k], CONVERGED_TARGET) and _ok(att[k], CONVERGED_TARGET)
    ]
    chosen = min(good, key=lambda k: walls[k]) if good else None
    return ConvergedCost(list(rtols), walls, vel, att, chosen)


def wall_to_reach(points: Sequence[Point], quantity: str, target: float) -> tuple[float, float]:
    """(wall time s at which the error in ``quantity`` first reaches ``target``, best
    error) along one line, from the coarsest step to the finest. Between two points
    the frontier is interpolated in log-log; NaN wall when not reached (or n/a)."""
    pts = sorted(points, key=lambda p: -p.dt)
    errs = [p.errors[quantity] for p in pts]
    finite = [e for e in errs if math.isfinite(e)]
    if not finite:
        return math.nan, math.nan
    best = min(finite)
    prev: Point | None = None
    for p, e in zip(pts, errs, strict=True):
        if not math.isfinite(e):
            continue
        if e <= target:
            if prev is None or e <= 0.0:
                return p.wall_s, best  # reached at the coarsest point: an upper bound
            e0 = prev.errors[quantity]
            x0, x1 = math.log(prev.wall_s), math.log(p.wall_s)
            y0, y1 = math.log(e0), math.log(e)
            return math.exp(x0 + (math.log(target) - y0) * (x1 - x0) / (y1 - y0)), best
        prev = p
    return math.nan, best


def largest_dt_within(points: Sequence[Point], quantity: str, budget: float) -> Point | None:
    """The coarsest point of one line from which on every finer point keeps the error in
    ``quantity`` under ``budget`` (None: not even the finest does, or n/a)."""
    pts = sorted(points, key=lambda p: p.dt)
    if not pts or not all(math.isfinite(p.errors[quantity]) for p in pts):
        return None
    found = None
    for p in pts:
        if p.errors[quantity] >= budget:
            break
        found = p
    return found


@dataclass
class LineSummary:
    """One engine/mode of one case."""

    engine: str
    mode: str
    orders: dict[str, float]
    dt_1pct: Point | None
    wall_to_1e6: dict[str, tuple[float, float]]  # quantity -> (wall s, best error)
    #: the line's points, in sweep order
    points: list[Point] = field(default_factory=list, repr=False)


@dataclass
class CaseSummary:
    """One case: refused (``refused`` the reason) or swept."""

    case: str
    refused: str | None = None
    contact_time: float = math.nan
    contact_time_from: str = ""
    rayleigh_time: float = math.nan
    sweep: Sweep | None = None
    lines: list[LineSummary] = field(default_factory=list)
    converged: ConvergedCost | None = None
    #: engines asked for that cannot run the case (their limits): engine -> reason
    not_runnable: dict[str, str] = field(default_factory=dict)

    def engines_agree(self) -> float:
        """Largest relative difference, over the common steps and the quantities, of the
        other engines (LIGGGHTS) from the reference in the mode each runs (NaN: not
        both swept)."""
        if self.sweep is None:
            return math.nan
        ref = {(p.mode, p.steps): p.outcome for p in self.sweep.points if p.engine == REFERENCE}
        diffs = [
            d
            for p in self.sweep.points
            if p.engine != REFERENCE
            if p.outcome is not None and (r := ref.get((p.mode, p.steps))) is not None
            for d in accuracy.errors(p.outcome, r).values()
            if math.isfinite(d)
        ]
        return max(diffs) if diffs else math.nan

    def fixed_wall(self, quantity: str) -> float:
        """Fastest wall time (s) of any fixed-step line to reach FIXED_TARGET (NaN: none)."""
        walls = [w for ln in self.lines if math.isfinite(w := ln.wall_to_1e6[quantity][0])]
        return min(walls) if walls else math.nan

    def measured(self, quantity: str) -> bool:
        """Whether any line has an error in ``quantity`` (not n/a all along)."""
        return any(math.isfinite(ln.wall_to_1e6[quantity][1]) for ln in self.lines)

    def verdicts(self) -> dict[str, str]:
        """Per quantity (rebound velocity, attrition), is the converged mode to
        CONVERGED_TARGET faster than every fixed-step line to FIXED_TARGET? "yes";
        "yes (not reached)": no line reaches it, and each spent more than the converged
        mode on its finest step; "no (at the coarsest step)": a line is there at its
        coarsest step (e.g. erosion only, at an approach speed every step gets exactly);
        "no"; "open": not reached, but not for lack of cost; "n/a"."""
        out = {}
        for q in ("velocity", "attrition"):
            if not self.measured(q):
                out[q] = "n/a"  # e.g. no wear in this case
                continue
            if self.converged is None or self.converged.chosen is None:
                out[q] = "no"  # the converged mode itself misses its target
                continue
            conv = self.converged.wall_to_target
            coarsest = [max(ln.points, key=lambda p: p.dt).errors[q] for ln in self.lines]
            if not math.isfinite(fixed := self.fixed_wall(q)):
                spent = min(max(p.wall_s for p in ln.points) for ln in self.lines)
                out[q] = "yes (not reached)" if conv < spent else "open"
            elif conv < fixed:
                out[q] = "yes"
            elif any(math.isfinite(e) and e <= FIXED_TARGET for e in coarsest):
                out[q] = "no (at the coarsest step)"
            else:
                out[q] = "no"
        return out

    def target(self) -> str:
        """The verdicts in one cell: "yes" only if no quantity says "no"."""
        v = self.verdicts()
        if all(x == "n/a" for x in v.values()):
            return "n/a"
        values = list(v.values())
        whole = (
            "no"
            if any(x.startswith("no") for x in values)
            else "open"
            if "open" in values
            else "yes"
        )
        return f"{whole} (velocity {v['velocity']}, attrition {v['attrition']})"


def summarise(
    result: Sweep,
    case: Case,
    tc: float,
    tc_from: str,
    cost: ConvergedCost | None,
    advice: Advice | None = None,
) -> CaseSummary:
    """The summary of one case's sweep (``advice``: the advisor's on ``case``, where the
    caller has it)."""
    orders = result.orders()
    lines = []
    for engine, mode in result.lines():
        pts = result.line(engine, mode)
        lines.append(
            LineSummary(
                engine,
                mode,
                {q: orders[engine, mode][q] for q in SUMMARY_ORDERS},
                largest_dt_within(pts, "attrition", ATTRITION_BUDGET),
                {q: wall_to_reach(pts, q, FIXED_TARGET) for q in ("velocity", "attrition")},
                pts,
            )
        )
    return CaseSummary(
        result.case, None, tc, tc_from, rayleigh_time(case, advice), result, lines, cost
    )


def report_case(
    case: Case,
    engines: Sequence[str],
    modes: Sequence[str],
    runners: dict[str, accuracy.Runner] | None = None,
    dts: Sequence[float] | None = None,
    done: Callable[[Point], None] | None = None,
) -> CaseSummary:
    """Sweep one case and summarise it; a case the converged mode refuses comes back
    refused, with its reason."""
    if not two_body(case):
        return CaseSummary(case.name, f"{len(case.bodies)} particles: not a two-body scene")
    try:
        ref = converged(case)
    except UnsupportedCase as err:
        return CaseSummary(case.name, str(err).removeprefix(f"{case.name}: "))
    advice = advise(case)
    try:
        steps, tc, tc_from = case_timesteps(case, advice=advice)
    except ValueError:
        if dts is None:
            raise
        tc, tc_from = math.nan, ""
    if dts is not None:
        steps = list(dts)
    # the sweep's own t_c is the impact's only (NaN for bodies that start in contact)
    result = accuracy.sweep(
        case,
        steps,
        modes,
        engines,
        runners,
        reference=ref,
        done=done,
        contact_time=tc if tc_from == "impact" else math.nan,
    )
    return summarise(result, case, tc, tc_from, converged_cost(case), advice)


# -- outputs ------------------------------------------------------------------------------

SUMMARY_COLUMNS = (
    "case",
    "engine",
    "mode",
    "t_c_s",
    "t_c_from",
    "rayleigh_s",
    *(f"order_{q}" for q in SUMMARY_ORDERS),
    "dt_1pct_s",
    "dt_1pct_per_tc",
    "dt_1pct_per_rayleigh",
    "wall_1pct_s",
    "wall_1e-6_velocity_s",
    "best_velocity",
    "wall_1e-6_attrition_s",
    "best_attrition",
    "converged_rtol",
    "converged_wall_1e-9_s",
    "target",
    "liggghts_vs_ref",
    "refused",
)


def _g(value: float, digits: int = 3) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.{digits}g}"


def _reach(wall: float, best: float) -> str:
    if math.isfinite(wall):
        return f"{wall:.3g} s" + (" (error 0)" if best == 0.0 else "")
    return "n/a" if not math.isfinite(best) else f"not reached (best {best:.1e})"


def _line_row(s: CaseSummary, ln: LineSummary, digits: int = 4) -> dict[str, str]:
    """The cells of one line of a case (the summary's columns but the case-wide
    converged, target and comparison ones); ``digits``: of times and wall times (the
    csv 4, the markdown 3)."""
    p = ln.dt_1pct
    return {
        "case": s.case,
        "engine": ln.engine,
        "mode": ln.mode,
        "t_c_s": _g(s.contact_time, digits),
        "t_c_from": s.contact_time_from,
        "rayleigh_s": _g(s.rayleigh_time, digits),
        **{f"order_{q}": _g(ln.orders[q], 3) for q in SUMMARY_ORDERS},
        "dt_1pct_s": "none" if p is None else f"{p.dt:.3g}",
        "dt_1pct_per_tc": "" if p is None else _g(s.contact_time / p.dt, 3),
        "dt_1pct_per_rayleigh": "" if p is None else _g(p.dt / s.rayleigh_time, 3),
        "wall_1pct_s": "" if p is None else f"{p.wall_s:.3g}",
        "wall_1e-6_velocity_s": _g(ln.wall_to_1e6["velocity"][0], digits),
        "best_velocity": _g(ln.wall_to_1e6["velocity"][1], 3),
        "wall_1e-6_attrition_s": _g(ln.wall_to_1e6["attrition"][0], digits),
        "best_attrition": _g(ln.wall_to_1e6["attrition"][1], 3),
    }


def _rows(summaries: Sequence[CaseSummary]) -> list[dict[str, str]]:
    rows = []
    for s in summaries:
        if s.refused is not None:
            rows.append({c: "" for c in SUMMARY_COLUMNS} | {"case": s.case, "refused": s.refused})
            continue
        cost = s.converged
        conv_rtol = "n/a" if cost is None or cost.chosen is None else f"{cost.rtols[cost.chosen]:g}"
        conv_wall = "n/a" if cost is None else _g(cost.wall_to_target, 4)
        for ln in s.lines:
            rows.append(
                _line_row(s, ln)
                | {
                    "converged_rtol": conv_rtol,
                    "converged_wall_1e-9_s": conv_wall,
                    "target": s.target(),
                    "liggghts_vs_ref": _g(s.engines_agree(), 3),
                    "refused": "",
                }
            )
    return rows


def write_summary_csv(summaries: Sequence[CaseSummary], path: Path) -> None:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, SUMMARY_COLUMNS)
        w.writeheader()
        w.writerows(_rows(summaries))


def summary_markdown(summaries: Sequence[CaseSummary]) -> str:
    """summary.md: orders, the 1 % time step, the cost of 1e-6, and the target."""
    swept = [s for s in summaries if s.refused is None]
    out = [
        "# Accuracy summary of the bundled two-body cases",
        "",
        "Errors relative to the converged solution (`refmodel.converged`, rtol 1e-12). "
        "t_c: elastic Hertz time of the first impact, or for bodies that start in contact "
        "the advisor's shortest contact time (`t_c from` = advisor). Wall times: the "
        "reference's stepping loop; the whole LIGGGHTS process (start-up included).",
        "",
        "## Observed orders (slope of log error over log dt)",
        "",
    ]
    out += md_table(
        ["case", "engine / mode", *SUMMARY_ORDERS],
        (
            [s.case, f"{ln.engine} / {ln.mode}", *(_g(ln.orders[q]) for q in SUMMARY_ORDERS)]
            for s in swept
            for ln in s.lines
        ),
    )
    out += [
        "",
        f"## Attrition error under {ATTRITION_BUDGET:.0%}, and the cost of {FIXED_TARGET:g}",
        "",
        f"dt 1 %: the largest swept step from which on every finer step keeps the attrition "
        f"error under {ATTRITION_BUDGET:.0%} (t_c/dt: steps a contact time; dt/T_R: fraction "
        f"of the Rayleigh time). Wall to {FIXED_TARGET:g}: interpolated on the frontier in "
        "log-log.",
        "",
    ]
    header = [
        "case",
        "engine / mode",
        "t_c (s)",
        "t_c from",
        "dt 1 % (s)",
        "t_c/dt",
        "dt/T_R",
        "wall at dt 1 % (s)",
        f"wall to {FIXED_TARGET:g}, velocity",
        f"wall to {FIXED_TARGET:g}, attrition",
    ]
    rows = []
    for s in swept:
        for ln in s.lines:
            r = _line_row(s, ln, digits=3)
            rows.append(
                [
                    r["case"],
                    f"{ln.engine} / {ln.mode}",
                    r["t_c_s"],
                    r["t_c_from"],
                    r["dt_1pct_s"],
                    r["dt_1pct_per_tc"],
                    r["dt_1pct_per_rayleigh"],
                    r["wall_1pct_s"],
                    *(_reach(*ln.wall_to_1e6[q]) for q in ("velocity", "attrition")),
                ],
            )
    out += md_table(header, rows)
    out += [
        "",
        f"## Converged to {CONVERGED_TARGET:g} against fixed step to {FIXED_TARGET:g}",
        "",
        f"The converged mode against itself at rtol {CONVERGED_REFERENCE_RTOL:g}: the fastest "
        f"rtol of {', '.join(f'{r:g}' for r in CONVERGED_RTOLS)} whose errors in rebound "
        f"velocity and attrition are <= {CONVERGED_TARGET:g}, its wall time (best of 3), and "
        f"the fastest fixed-step line (any engine/mode) to {FIXED_TARGET:g}.",
        "",
    ]
    rows = []
    for s in swept:
        c = s.converged
        rtol = "none" if c is None or c.chosen is None else f"{c.rtols[c.chosen]:g}"
        wall = "n/a" if c is None else _g(c.wall_to_target, 3)
        fixed = []
        for q in ("velocity", "attrition"):
            if not s.measured(q):
                fixed.append("n/a")
            else:
                wall_q = s.fixed_wall(q)
                fixed.append(_g(wall_q) if math.isfinite(wall_q) else "not reached")
        rows.append([s.case, rtol, wall, *fixed, s.target()])
    out += md_table(
        [
            "case",
            "converged rtol",
            "converged wall (s)",
            f"fixed to {FIXED_TARGET:g}, velocity (s)",
            f"fixed to {FIXED_TARGET:g}, attrition (s)",
            "target holds",
        ],
        rows,
    )
    both = [(s, d) for s in swept if math.isfinite(d := s.engines_agree())]
    if both:
        out += [
            "",
            "## LIGGGHTS against the reference's standard mode",
            "",
            "Largest relative difference of the add-on's outcome from the reference's (mode "
            "standard) at the same step, over the swept steps and the quantities above.",
            "",
        ]
        out += md_table(
            ["case", "largest relative difference"], ([s.case, f"{d:.2e}"] for s, d in both)
        )
    skipped = [(s.case, e, why) for s in summaries for e, why in s.not_runnable.items()]
    if skipped:
        out += ["", "## Not runnable in an engine", ""]
        out += [f"- `{case}` in `{e}`: {why}" for case, e, why in skipped]
    refused = [s for s in summaries if s.refused is not None]
    if refused:
        out += ["", "## Refused", ""] + [f"- `{s.case}`: {s.refused}" for s in refused]
    return "\n".join(out) + "\n"


def frontier_plot(summaries: Sequence[CaseSummary], path: Path) -> None:
    """frontier.png: per swept case the rebound-velocity error against wall time, one
    line per engine/mode, the converged mode's rtols as stars (filled: the chosen)."""
    # lazily, for start-up time: no plotting library at import
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    swept = [s for s in summaries if s.sweep is not None]
    if not swept:
        return
    cols = min(4, len(swept))
    rows = math.ceil(len(swept) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.0 * rows), squeeze=False)
    for ax in axes.flat[len(swept) :]:
        ax.set_visible(False)
    for ax, s in zip(axes.flat, swept, strict=False):
        assert s.sweep is not None
        for engine, mode in s.sweep.lines():
            line = s.sweep.line(engine, mode)
            keep = [(p.wall_s, p.errors["velocity"]) for p in line if p.errors["velocity"] > 0.0]
            if keep:
                ax.loglog(*zip(*keep, strict=True), marker=".", label=f"{engine}/{mode}")
        c = s.converged
        if c is not None:
            pts = [(w, e) for w, e in zip(c.wall_s, c.velocity, strict=True) if e > 0.0]
            if pts:
                ax.loglog(
                    *zip(*pts, strict=True), "k*", ms=6, ls="none", mfc="none", label="converged"
                )
            if c.chosen is not None and c.velocity[c.chosen] > 0.0:
                ax.loglog([c.wall_s[c.chosen]], [c.velocity[c.chosen]], "k*", ms=9)
        for level in (FIXED_TARGET, CONVERGED_TARGET):
            ax.axhline(level, color="grey", lw=0.6, ls="--")
        ax.set_title(s.case, fontsize=9)
        ax.tick_params(labelsize=7)
        ax.xaxis.set_minor_formatter(NullFormatter())  # minor labels crowd the small axes
        ax.grid(True, which="major", alpha=0.3)
    axes.flat[0].legend(fontsize=6)
    fig.supxlabel("wall time (s)")
    fig.supylabel("relative error, rebound velocity")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def write_report(summaries: Sequence[CaseSummary], out: Path) -> dict[str, Path]:
    """Each swept case's accuracy.md/csv/png into ``out/<case>/``; summary.md,
    summary.csv and frontier.png into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    for s in summaries:
        if s.sweep is not None:
            accuracy.write_outputs(s.sweep, out / s.case)
    files = {"md": out / "summary.md", "csv": out / "summary.csv", "png": out / "frontier.png"}
    files["md"].write_text(summary_markdown(summaries), encoding="utf-8")
    write_summary_csv(summaries, files["csv"])
    frontier_plot(summaries, files["png"])
    return files
