#!/usr/bin/env python3
"""The example engine (reference_engine.py) with one planted defect, for the tests of
``--engine exec:PROGRAM``: ``broken_engine.py DEFECT [the example's arguments]``.

Defects of the description: ``describe-not-json``, ``describe-no-dialect``; of the run:
``exit-3`` (fails, saying why on stderr), ``no-samples``, ``drop-column`` (no omegaz),
``drop-step`` (no rows at the last step), ``nan`` (vx of the first row),
``perturb`` (the velocity of every row times 1 + 1e-6); of the ids: ``swap-ids`` (the
first two bodies' ids swapped), ``positions-as-ids`` (1..N, protocol 1's numbering,
under protocol 2); and one that is none: ``reverse-rows`` (the rows in reverse order,
which the protocol allows); of the answer: ``refuse-empty`` (an empty
not_runnable.txt), ``refuse-and-run`` (not_runnable.txt beside the samples).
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


def _ids(rows: Rows, new: Callable[[int, int], int]) -> Rows:
    """``rows`` with each id replaced by ``new(id, position)`` (position from 1 in the
    order of the rows' first step)."""
    k = rows[0].index("id")
    first = rows[1][0]
    order = [int(r[k]) for r in rows[1:] if r[0] == first]
    out = [rows[0]]
    for row in rows[1:]:
        body = int(row[k])
        out.append([*row[:k], str(new(body, order.index(body) + 1)), *row[k + 1 :]])
    return out


def _swap(body: int, position: int, ids: list[int]) -> int:
    a, b = ids[:2]
    return b if body == a else a if body == b else body


EDITS: dict[str, Callable[[Rows], Rows]] = {
    "reverse-rows": lambda rows: [rows[0], *reversed(rows[1:])],
    "positions-as-ids": lambda rows: _ids(rows, lambda body, position: position),
    "swap-ids": lambda rows: _ids(
        rows, lambda body, position: _swap(body, position, _first_ids(rows))
    ),
    "drop-column": _drop_column,
    "drop-step": _drop_step,
    "nan": lambda rows: _edited(rows, ("vx",), True, lambda v: "nan"),
    "perturb": lambda rows: _edited(rows, ("vx", "vy", "vz"), False, lambda v: repr(v * 1.000001)),
}


def _first_ids(rows: Rows) -> list[int]:
    k = rows[0].index("id")
    return [int(r[k]) for r in rows[1:] if r[0] == rows[1][0]]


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
    if defect == "refuse-empty":
        (Path(args[-1]) / reference_engine.REFUSAL).write_text("\n")
        return 0
    if defect == "refuse-and-run":
        (Path(args[-1]) / reference_engine.REFUSAL).write_text("too hard\n")
        return reference_engine.main(args)
    status = reference_engine.main(args)
    samples = Path(args[-1]) / reference_engine.SAMPLES
    with samples.open(newline="") as f:
        rows = list(csv.reader(f))
    with samples.open("w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows(EDITS[defect](rows))
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
