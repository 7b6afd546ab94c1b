"""Peak memory of ``attrition sweep`` against the number of members: 1,000, 10,000 and
100,000 head-on sphere-wall impacts (normal_pw, 20 steps each, so that the run is
short), each in a fresh process, side by side. Bounded memory means the peak does not
grow with the members: they are generated one at a time and run in chunks, and
sweep.csv is streamed."""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time

SIZES = (1_000, 10_000, 100_000)

SCRIPT = """
import resource, sys, warnings
from pathlib import Path
warnings.simplefilter("ignore")
from refmodel.case.files import CASES_DIR, load_case
from refmodel.study.sweep.run import run_sweep
from refmodel.study.sweep.spec import AxisSpec, make_sweep
from refmodel.study.sweep.values import Values
n, out = int(sys.argv[1]), Path(sys.argv[2])
case = load_case(CASES_DIR / "normal_pw.toml")
axes = [
    AxisSpec("impact.speed", Values("linspace", (1.0, 4.0, n)), "bench"),
    AxisSpec("simulation.duration", Values("values", (2.0e-5,)), "bench"),
]
sweep = make_sweep(case, axes, "product", None, "bench_memory", "normal_pw")
sweep.validate()
run_sweep(sweep, out)
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def run() -> list[dict[str, float]]:
    rows = []
    for n in SIZES:
        with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
            started = time.perf_counter()
            out = subprocess.run(
                [sys.executable, "-c", SCRIPT, str(n), tmp],
                capture_output=True,
                text=True,
                check=True,
            )
            elapsed = time.perf_counter() - started
        rss = int(out.stdout.split()[-1])
        rows.append({"members": n, "peak_mib": rss / 1024, "seconds": elapsed})
    return rows


def report(rows: list[dict[str, float]]) -> str:
    first = rows[0]["peak_mib"]
    lines = [
        "### Sweep memory: attrition sweep of N members (normal_pw, 20 steps each, fresh process)",
        "",
        "| members | peak resident set (MiB) | over 1,000 members' | wall time (s) | members/s |",
        "| --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {int(r['members']):,} | {r['peak_mib']:.0f} | {r['peak_mib'] / first:.2f} "
            f"| {r['seconds']:.1f} | {r['members'] / r['seconds']:.0f} |"
        )
    return "\n".join(lines)
