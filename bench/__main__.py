"""``python -m bench [NAME ...]`` (kernel, step, small_step, gating, memory, service,
service_soak, ensemble, sweep_memory): run the benchmarks (all by default), print Markdown tables,
write plots and figures to out/bench/."""

from __future__ import annotations

import platform
import sys
from pathlib import Path

import numpy as np

from bench import (
    ensemble,
    gating,
    kernel,
    memory,
    service,
    service_soak,
    small_step,
    step,
    sweep_memory,
)

ALL = [
    "kernel",
    "step",
    "small_step",
    "gating",
    "memory",
    "service",
    "service_soak",
    "ensemble",
    "sweep_memory",
]


def main(argv: list[str]) -> None:
    chosen = argv or ALL
    out = Path("out/bench")
    out.mkdir(parents=True, exist_ok=True)
    print(
        f"Machine: {platform.machine()}, {platform.processor() or 'cpu'}, "
        f"Python {platform.python_version()}, NumPy {np.__version__}\n"
    )
    for name in chosen:
        print(f"running {name} ...", file=sys.stderr, flush=True)
        if name == "kernel":
            print(kernel.report(kernel.run()))
        elif name == "step":
            rows = step.run()
            print(step.report(rows))
            step.plot(rows, out / "step_cost.png")
            print(f"\nPlot: {out / 'step_cost.png'}")
        elif name == "small_step":
            print(small_step.report(small_step.run()))
        elif name == "gating":
            print(gating.report(gating.run()))
        elif name == "sweep_memory":
            print(sweep_memory.report(sweep_memory.run()))
        elif name == "ensemble":
            print(ensemble.report(ensemble.run()))
        elif name == "memory":
            print(memory.report(memory.run()))
        elif name == "service":
            figures = service.run()
            service.write_json(figures, out / "service.json")
            print(service.report(figures))
            print(f"\nFigures: {out / 'service.json'}")
        elif name == "service_soak":
            figures = service_soak.run()
            service_soak.write_json(figures, out / "service_soak.json")
            print(service_soak.report(figures))
            print(f"\nFigures: {out / 'service_soak.json'}")
        else:
            raise SystemExit(f"unknown benchmark {name!r}: {', '.join(ALL)}")
        print()


if __name__ == "__main__":
    main(sys.argv[1:])
