"""Peak memory of the 20,000-particle bed, in a fresh process: the process's
maximum resident set, and the peak of what the run itself allocates (tracemalloc,
which NumPy reports its arrays to)."""

from __future__ import annotations

import subprocess
import sys

SCRIPT = """
import resource, tracemalloc
from bench.scenes import dense_bed
from refmodel.integrate import run
from refmodel.case.scene import build_scene
case = dense_bed(20000, 20)
scene = build_scene(case)
built = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
tracemalloc.start()
run(scene)
_, peak = tracemalloc.get_traced_memory()
print(built, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, peak)
"""


def run() -> dict[str, float]:
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True)
    built, total, peak = (int(v) for v in out.stdout.split()[-3:])
    return {"built_mib": built / 1024, "total_mib": total / 1024, "run_peak_mib": peak / 2**20}


def report(r: dict[str, float]) -> str:
    return "\n".join(
        [
            "### Peak memory, 20,000-particle bed (fresh process)",
            "",
            "| what | MiB |",
            "| --- | --- |",
            "| maximum resident set after validating and building the scene | "
            f"{r['built_mib']:.0f} |",
            f"| maximum resident set after running 20 steps | {r['total_mib']:.0f} |",
            f"| peak allocated by the run itself (tracemalloc) | {r['run_peak_mib']:.0f} |",
        ]
    )
