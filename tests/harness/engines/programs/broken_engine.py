#!/usr/bin/env python3
"""The example engine (reference_engine.py) with one planted defect, for the tests of
``--engine exec:PROGRAM``: ``broken_engine.py DEFECT [the example's arguments]``.

Defects of the description: ``describe-not-json``, ``describe-no-dialect``; of the run:
``exit-3`` (fails, saying why on stderr), ``no-samples``, ``drop-column`` (no omegaz),
``drop-step`` (no rows at the last step), ``nan`` (vx of the first row),
``perturb`` (the velocity of every row times 1 + 1e-6).
"""

from __future__ import annotations

import csv
import json
import sys
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference_engine  # noqa: E402

Rows = list[list[str]]
Edit = Callable[[float], str]


def _drop_column(rows: Rows) -> Rows:
    k = rows[0].index("omegaz")
    return [r[:k] + r[k + 1 :] for r in rows]


def _drop_step(rows: Rows) -> Rows:
    last = max(int(r[0]) for r in rows[1:])
    return [rows[0], *(r for r in rows[1:] if int(r[0]) != last)]


def _edited(rows: Rows, columns: tuple[str, ...], first_only: bool, value: Edit) -> Rows:
    """``rows`` with ``value`` applied to ``columns`` of the first row or of every row."""
    ks = [rows[0].index(c) for c in columns]
    out = [rows[0]]
    for n, row in enumerate(rows[1:]):
        if n == 0 or not first_only:
            row = [value(float(v)) if k in ks else v for k, v in enumerate(row)]
        out.append(row)
    return out


EDITS: dict[str, Callable[[Rows], Rows]] = {
    "drop-column": _drop_column,
    "drop-step": _drop_step,
    "nan": lambda rows: _edited(rows, ("vx",), True, lambda v: "nan"),
    "perturb": lambda rows: _edited(rows, ("vx", "vy", "vz"), False, lambda v: repr(v * 1.000001)),
}


def main(argv: list[str]) -> int:
    defect, args = argv[0], argv[1:]
    if "--describe" in args:
        if defect == "describe-not-json":
            print("refmodel example-1 (liggghts dialect, wear)")
            return 0
        if defect == "describe-no-dialect":
            described = reference_engine.description(True, "liggghts")
            del described["dialect"]
            print(json.dumps(described))
            return 0
        return reference_engine.main(args)
    if defect == "exit-3":
        print("broken_engine: the solver diverged at step 17", file=sys.stderr)
        return 3
    if defect == "no-samples":
        return 0
    status = reference_engine.main(args)
    samples = Path(args[-1]) / reference_engine.SAMPLES
    with samples.open(newline="") as f:
        rows = list(csv.reader(f))
    with samples.open("w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows(EDITS[defect](rows))
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
