"""``attrition check --sweep``: a whole sweep in a production engine against the reference,
member by member, and the sweep's [[expect]] (closed forms, the converged mode) in both
engines.

The members run as ensembles in the engine (harness/check/ensemble.py) and as reference ensembles
(refmodel.integrate.ensemble), in blocks of at most ensemble.CHUNK members; each member's last
step is compared at the single-case tolerances. The report (``--report DIR``):
``sweep_check.csv`` (one row a member: its axis values, pass, its worst error as a
fraction of its tolerance and that quantity, the codes of the reference's warnings of
it, every quantity's error),
``sweep_check.json`` (the run, the totals, the expectations in each engine, the
warning records of each member that has any) and
``error_map.png`` (the worst error over the sweep's axes).
"""

from __future__ import annotations

import csv
import io
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from harness.check import ensemble
from harness.check.ensemble import MemberCheck, check_ensemble
from harness.engines.dumps import VECTOR_COLUMNS, quantity_columns
from harness.engines.protocol import ProductionEngine
from refmodel.integrate.run_warnings import codes
from refmodel.study.sweep.expect import (
    ExpectCheck,
    check_expectations,
    expected_values,
    reference_values,
)
from refmodel.study.sweep.spec import Member, Sweep
from refmodel.write import atomic_write

#: what an engine's dump gives of the [[expect]] vocabulary: state and wear columns
_ENGINE_COLUMNS = {
    **{c: c for vector in VECTOR_COLUMNS.values() for c in vector},
    **{q: quantity_columns(q)[0] for q in ensemble.FINAL_QUANTITIES if q not in VECTOR_COLUMNS},
}


@dataclass
class SweepCheck:
    """A sweep checked in an engine: every member's comparison, the expectations in
    the engine and in the reference, and the time each side took (s)."""

    sweep: Sweep
    engine: str
    binary: str
    np: int
    members: list[tuple[Member, MemberCheck]] = field(default_factory=list)
    engine_expect: list[ExpectCheck] = field(default_factory=list)
    reference_expect: list[ExpectCheck] = field(default_factory=list)
    processes: int = 0
    engine_s: float = 0.0
    reference_s: float = 0.0
    elapsed_s: float = 0.0
    mechanics_only: str | None = None
    error: str | None = None

    @property
    def failed_members(self) -> list[int]:
        return [m.index for m, c in self.members if not c.passed]

    @property
    def warning_counts(self) -> dict[str, int]:
        """How many members have a warning of each code (the reference's), in order of
        first appearance."""
        counts: dict[str, int] = {}
        for _, check in self.members:
            for code in dict.fromkeys(w.code for w in check.warnings):
                counts[code] = counts.get(code, 0) + 1
        return counts

    @property
    def passed(self) -> bool:
        expectations = [*self.engine_expect, *self.reference_expect]
        return (
            self.error is None and not self.failed_members and all(e.passed for e in expectations)
        )


def _engine_values(
    checks: list[MemberCheck],
) -> Callable[[int, str, int | None], float | None]:
    """What the engine gave of a block's members (None for the first contact's
    outcome: its dump holds the last step only)."""

    def value(n: int, quantity: str, k: int | None) -> float | None:
        column = _ENGINE_COLUMNS.get(quantity)
        values = checks[n].values
        if k is None or column is None or column not in values:
            return None
        return float(values[column][k])

    return value


def check_sweep(
    sweep: Sweep,
    engine: ProductionEngine,
    binary: str,
    workroot: Path,
    np_ranks: int = 1,
    progress: Callable[[int], None] | None = None,
) -> SweepCheck:
    """Run every member of ``sweep`` in the production ``engine`` and in the reference;
    compare them and check the sweep's [[expect]] in both. ``progress(done)`` counts the
    members."""
    result = SweepCheck(sweep, engine.name, binary, np_ranks)
    result.engine_expect = [ExpectCheck(e) for e in sweep.expect]
    result.reference_expect = [ExpectCheck(e) for e in sweep.expect]
    began = time.perf_counter()
    done = 0
    members = list(sweep.members())
    for start in range(0, len(members), ensemble.CHUNK):
        block = members[start : start + ensemble.CHUNK]
        cases = [sweep.build(m) for m in block]
        checked = check_ensemble(
            cases, engine, binary, workroot / f"block_{start // ensemble.CHUNK}", np_ranks
        )
        result.processes += checked.processes
        result.engine_s += checked.engine_s
        result.reference_s += checked.reference_s
        result.mechanics_only = checked.mechanics_only
        if checked.error is not None:
            result.error = checked.error
            break
        result.members += list(zip(block, checked.members, strict=True))
        indexed = [(m.index, c) for m, c in zip(block, cases, strict=True)]
        wanted = expected_values(sweep.expect, indexed)  # one converged solve for both
        check_expectations(result.engine_expect, indexed, _engine_values(checked.members), wanted)
        check_expectations(
            result.reference_expect, indexed, reference_values(checked.reference), wanted
        )
        done += len(block)
        if progress is not None:
            progress(done)
    result.elapsed_s = time.perf_counter() - began
    return result


# -- the report ---------------------------------------------------------------------------


def sweep_check_csv(result: SweepCheck) -> str:
    """One row a member: its axis values, pass, the worst error over its tolerance
    and its quantity, its warnings' codes joined by ``;`` (empty for none, as in
    sweep.csv) and every quantity's relative error."""
    quantities = sorted({q for _, c in result.members for q in c.errors})
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(
        ["member", *(a.path for a in result.sweep.axes), "passed", "worst", "worst_quantity"]
        + ["warnings"]
        + [f"error_{q}" for q in quantities]
    )
    for member, check in result.members:
        worst, name = check.worst_quantity
        writer.writerow(
            [member.index, *(repr(v) for v in member.values), check.passed, repr(worst), name]
            + [codes(check.warnings)]
            + [repr(check.errors[q][0]) if q in check.errors else "" for q in quantities]
        )
    return buf.getvalue()


def sweep_check_json(result: SweepCheck) -> dict[str, Any]:
    """The run, its totals and the expectations, as sweep_check.json holds them."""
    worst = max((c.worst for _, c in result.members), default=0.0)
    return {
        "sweep": result.sweep.name,
        "spec": result.sweep.spec(),
        "engine": result.engine,
        "binary": result.binary,
        "np": result.np,
        "passed": result.passed,
        "error": result.error,
        "mechanics_only": result.mechanics_only,
        "members": len(result.members),
        "failed_members": result.failed_members,
        "worst": worst,
        "processes": result.processes,
        "engine_s": result.engine_s,
        "reference_s": result.reference_s,
        "elapsed_s": result.elapsed_s,
        "expect": {
            result.engine: [c.record() for c in result.engine_expect],
            "reference": [c.record() for c in result.reference_expect],
        },
        # the records of each member that has any, found by the reference's run
        "member_warnings": [
            {
                "member": member.index,
                "warnings": [{**w.record(), "source": "reference"} for w in check.warnings],
            }
            for member, check in result.members
            if check.warnings
        ],
    }


def error_map(result: SweepCheck) -> bytes:
    """PNG: each member's worst error as a fraction of its tolerance (log scale)
    against the sweep's axes of more than one value: a line for one, a heat map for
    two on a product grid, else a scatter of the first two."""
    # lazily, for start-up time: no plotting library at import
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    axes = [k for k, a in enumerate(result.sweep.axes) if len(a) > 1] or [0]
    worst = np.array([max(c.worst, 1e-16) for _, c in result.members])
    values = np.array([m.values for m, _ in result.members], dtype=float).reshape(len(worst), -1)
    fig, ax = plt.subplots(figsize=(7, 5), dpi=110, layout="constrained")
    title = f"{result.sweep.name}: {result.engine} against the reference"
    labels = [result.sweep.axes[k].label for k in axes]
    if len(axes) == 1:
        x = values[:, axes[0]]
        order = np.argsort(x, kind="stable")
        ax.semilogy(x[order], worst[order], marker="o")
        ax.axhline(1.0, color="red", linestyle="--", label="tolerance")
        ax.set_xlabel(labels[0])
        ax.set_ylabel("worst error / tolerance")
        ax.legend()
    else:
        x, y = values[:, axes[0]], values[:, axes[1]]
        mesh: Any
        grid = result.sweep.combine == "product" and len(axes) == 2
        if grid and not any(result.sweep.axes[k].given.random for k in axes):
            xs, ys = np.unique(x), np.unique(y)
            table = np.full((len(ys), len(xs)), np.nan)
            table[np.searchsorted(ys, y), np.searchsorted(xs, x)] = worst
            mesh = ax.pcolormesh(xs, ys, table, shading="nearest", norm=LogNorm())
        else:
            mesh = ax.scatter(x, y, c=worst, norm=LogNorm())
        fig.colorbar(mesh, ax=ax, label="worst error / tolerance")
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
    ax.set_title(title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def write_sweep_check(result: SweepCheck, out: Path) -> list[Path]:
    """sweep_check.csv, sweep_check.json and error_map.png (when members ran) in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "sweep_check.csv", out / "sweep_check.json"]
    atomic_write(written[0], sweep_check_csv(result).encode())
    data = json.dumps(sweep_check_json(result), indent=2, allow_nan=True) + "\n"
    atomic_write(written[1], data.encode())
    if result.members:
        written.append(out / "error_map.png")
        atomic_write(written[-1], error_map(result))
    return written
