"""The batch wear kernel against a NumPy triad (a = b + s c) in the same run: the
triad's element rate is what this machine's memory and NumPy allow."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from refmodel.wear.laws import wear_batch

N = 1_000_000


def timed(
    fn: Callable[[], object], runs: int, reduce: Callable[[list[float]], float] = min
) -> float:
    """``reduce`` (shortest by default; e.g. statistics.median) of the wall times (s) of
    ``runs`` calls, after one warm-up call."""
    fn()
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return reduce(times)


def contacts(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Arrays for n contacts, with every limit switched on and some limits biting."""
    rng = np.random.default_rng(seed)
    return {
        "normal_force": rng.uniform(0.0, 1.0, n),
        "sliding_distance": rng.uniform(0.0, 1e-6, n),
        "impact_speed": rng.uniform(0.0, 3.0, n),
        "density": rng.uniform(1000.0, 4000.0, n),
        "diameter": rng.uniform(0.001, 0.01, n),
        "abrasive_severity": np.full(n, 1e-3),
        "erosive_severity": np.full(n, 1e-7),
        "attrition_so_far": rng.uniform(0.0, 1e-3, n),
        "velocity_limit": np.full(n, 0.5),
        "force_limit": np.full(n, 0.1),
        "attrition_limit": np.full(n, 2e-3),
    }


def run(repeats: int = 7) -> list[dict[str, float]]:
    kw = contacts(N)
    a, b, c = np.empty(N), np.random.default_rng(1).random(N), np.random.default_rng(2).random(N)
    tmp = np.empty(N)

    def triad() -> None:
        np.multiply(c, 3.0, out=tmp)
        np.add(b, tmp, out=a)

    rows = []
    for _ in range(3):  # interleaved, so that both see the same machine
        t_triad = timed(triad, repeats)
        t_wear = timed(lambda: wear_batch(**kw), repeats)
        rows.append(
            {"triad_per_s": N / t_triad, "wear_per_s": N / t_wear, "ratio": t_triad / t_wear}
        )
    return rows


def report(rows: list[dict[str, float]]) -> str:
    best = max(rows, key=lambda r: r["wear_per_s"])
    lines = [
        "### Batch wear kernel (1,000,000 contacts, all limits on, one core)",
        "",
        "| round | triad elements/s | wear contacts/s | wear / triad |",
        "| --- | --- | --- | --- |",
    ]
    for k, r in enumerate(rows, 1):
        lines.append(f"| {k} | {r['triad_per_s']:.3g} | {r['wear_per_s']:.3g} | {r['ratio']:.3f} |")
    lines += [
        "",
        f"Best: {best['wear_per_s'] / 1e6:.1f} million contacts/s, "
        f"{best['ratio']:.2f} of the triad's element rate "
        "(targets: 50 million/s and 1/3).",
    ]
    return "\n".join(lines)
