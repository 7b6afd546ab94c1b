"""Peak memory (maximum resident set) of the 20,000-particle bed, in a fresh
process, against the same process that builds the scene but does not run it."""

from __future__ import annotations

import subprocess
import sys

SCRIPT = """
import resource
from bench.scenes import dense_bed
from refmodel.integrate import run
from refmodel.scene import build_scene
case = dense_bed(20000, max({steps}, 1))
scene = build_scene(case)
if {steps}:
    run(scene)
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def _peak_kib(steps: int) -> int:
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(steps=steps)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    return int(out.stdout.split()[-1])


def run() -> dict[str, float]:
    built, ran = _peak_kib(0), _peak_kib(20)
    return {"built_mib": built / 1024, "ran_mib": ran / 1024}


def report(r: dict[str, float]) -> str:
    return "\n".join([
        "### Peak memory, 20,000-particle bed (maximum resident set of the process)",
        "",
        "| process | MiB |",
        "| --- | --- |",
        f"| scene built, not run | {r['built_mib']:.0f} |",
        f"| scene built and run 20 steps | {r['ran_mib']:.0f} |",
        f"| the run itself | {r['ran_mib'] - r['built_mib']:.0f} |",
    ])  # fmt: skip
