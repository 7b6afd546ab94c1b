"""Ensembles against runs one by one, side by side in one run: a 1,000-member
two-sphere sweep (oblique_pp_30 over impact angle and speed) in the reference
(vectorised against one member alone) and checked in LIGGGHTS (one process against
one process a member), with the check's wall time and worst member."""

from __future__ import annotations

import tempfile
import time
import warnings
from pathlib import Path

from harness.check.sweeps import check_sweep
from harness.engines.liggghts.engine import LIGGGHTS_ATTRITION, find_addon
from harness.engines.registry import liggghts_engine
from refmodel.case.files import CASES_DIR, load_case
from refmodel.integrate.ensemble import run_alone, run_members
from refmodel.study.sweep.spec import AxisSpec, Sweep, make_sweep
from refmodel.study.sweep.values import Values

#: the sweep: 40 angles x 25 speeds
ANGLES, SPEEDS = 40, 25
#: members run alone in LIGGGHTS, to time a process a member
ALONE = 5


def _sweep(n_angles: int = ANGLES, n_speeds: int = SPEEDS) -> Sweep:
    case = load_case(CASES_DIR / "oblique_pp_30.toml")
    axes = [
        AxisSpec("impact.angle", Values("linspace", (0.0, 60.0, n_angles)), "bench"),
        AxisSpec("impact.speed", Values("linspace", (0.5, 2.5, n_speeds)), "bench"),
    ]
    return make_sweep(case, axes, "product", None, "bench_pp_sweep", "oblique_pp_30")


def run() -> dict[str, float]:
    warnings.simplefilter("ignore")
    sweep = _sweep()
    cases = [sweep.build(m) for m in sweep.members()]
    out: dict[str, float] = {"members": float(len(cases))}
    started = time.perf_counter()
    run_alone(cases[0])
    out["reference_one_s"] = time.perf_counter() - started
    started = time.perf_counter()
    run_members(cases)
    out["reference_all_s"] = time.perf_counter() - started
    binary = find_addon()
    if binary is None:
        return out
    with tempfile.TemporaryDirectory(prefix="bench-ensemble-") as tmp:
        engine = liggghts_engine(LIGGGHTS_ATTRITION)
        started = time.perf_counter()
        for k in range(ALONE):
            engine.run(binary, cases[k * 97], Path(tmp) / f"alone{k}")
        out["liggghts_one_s"] = (time.perf_counter() - started) / ALONE
        started = time.perf_counter()
        checked = check_sweep(sweep, engine, binary, Path(tmp) / "sweep")
        out["check_s"] = time.perf_counter() - started
        out["liggghts_all_s"] = checked.engine_s
        out["processes"] = float(checked.processes)
        out["passed"] = float(checked.passed)
        out["worst_error"] = max(
            (e for _, c in checked.members for e, _ in c.errors.values()), default=0.0
        )
    return out


def report(r: dict[str, float]) -> str:
    n = int(r["members"])
    saved = n * r["reference_one_s"] / r["reference_all_s"]
    lines = [
        f"### Ensembles: a {n:,}-member two-sphere sweep (oblique_pp_30, angle x speed)",
        "",
        "| engine | one member alone (s) | all members as ensembles (s) | all / one |"
        " one by one, estimated (s) | saved |",
        "| --- | --- | --- | --- | --- | --- |",
        f"| reference | {r['reference_one_s']:.2f} | {r['reference_all_s']:.2f} "
        f"| {r['reference_all_s'] / r['reference_one_s']:.1f} "
        f"| {n * r['reference_one_s']:.0f} | {saved:.0f}x |",
    ]
    if "liggghts_one_s" in r:
        lines.append(
            f"| LIGGGHTS add-on | {r['liggghts_one_s']:.2f} | {r['liggghts_all_s']:.2f} "
            f"({int(r['processes'])} process) | {r['liggghts_all_s'] / r['liggghts_one_s']:.1f} "
            f"| {n * r['liggghts_one_s']:.0f} "
            f"| {n * r['liggghts_one_s'] / r['liggghts_all_s']:.0f}x |"
        )
        lines += [
            "",
            f"`attrition check --sweep` of it: {r['check_s']:.1f} s in all, every member "
            f"{'within' if r['passed'] else 'NOT within'} its tolerances (largest relative "
            f"error {r['worst_error']:.1e}; the tolerance is 1e-9).",
        ]
    return "\n".join(lines)
