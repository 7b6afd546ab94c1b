"""Step cost per particle-step of dense beds, refmodel against stock LIGGGHTS
(tangential history, same bed, same time step, one core), side by side."""

from __future__ import annotations

import re
import tempfile
import time
from pathlib import Path

from bench.scenes import dense_bed
from harness.engines.liggghts.engine import find_liggghts, run_case_liggghts
from harness.engines.liggghts.script import ScriptOptions
from refmodel.case.model import Case
from refmodel.case.pipeline import compile_pipeline
from refmodel.case.scene import build_scene
from refmodel.integrate.stepper import Stepper

LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms")
#: steps timed per bed size: enough for a second or so on this machine
STEPS = {2: 2000, 200: 400, 2000: 100, 20000: 30}


def stepping_ns(case: Case, steps: int) -> float:
    """ns per particle-step of the reference on ``case``, stepping only (set-up and
    three warm-up steps excluded)."""
    scene = build_scene(case)
    stepper = Stepper(scene, compile_pipeline(case))
    stepper.setup()
    for _ in range(3):
        stepper.advance()
    start = time.perf_counter()
    for _ in range(steps):
        stepper.advance()
    return (time.perf_counter() - start) / steps / scene.particles.n * 1e9


def liggghts_ns(n: int, steps: int, binary: str) -> float:
    """ns per particle-step of stock LIGGGHTS (its 'Loop time')."""
    case = dense_bed(n, steps * 10)
    options = ScriptOptions(dump_file="dump.atoms")
    with tempfile.TemporaryDirectory() as tmp:
        out = run_case_liggghts(binary, case, Path(tmp), options)
    match = LOOP.search(out.log)
    if match is None:
        raise RuntimeError("no 'Loop time' in the LIGGGHTS log")
    loop, done, atoms = float(match[1]), int(match[2]), int(match[3])
    return loop / done / atoms * 1e9


def run() -> list[dict[str, float]]:
    binary = find_liggghts()
    rows = []
    for n, steps in STEPS.items():
        ours = stepping_ns(dense_bed(n, steps), steps)
        theirs = liggghts_ns(n, steps, binary) if binary else float("nan")
        rows.append(
            {"particles": n, "refmodel_ns": ours, "liggghts_ns": theirs, "ratio": ours / theirs}
        )
    return rows


def report(rows: list[dict[str, float]]) -> str:
    lines = [
        "### Step cost, dense bed (Hertz + history, one core)",
        "",
        "| particles | refmodel ns/particle-step | LIGGGHTS ns/particle-step | ratio |",
        "| --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r['particles']:,} | {r['refmodel_ns']:.0f} | {r['liggghts_ns']:.0f} "
            f"| {r['ratio']:.1f} |"
        )
    return "\n".join(lines)


def plot(rows: list[dict[str, float]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = [r["particles"] for r in rows]
    fig, ax = plt.subplots(figsize=(6, 4), dpi=110)
    ax.loglog(n, [r["refmodel_ns"] for r in rows], "o-", label="refmodel (NumPy)")
    ax.loglog(n, [r["liggghts_ns"] for r in rows], "s-", label="stock LIGGGHTS 3.8")
    ax.set_xlabel("particles in the bed")
    ax.set_ylabel("ns per particle-step")
    ax.set_title("Step cost of a dense bed, one core")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
