"""A sweep run into its folder: sweep.csv (table.py), the plots (plots.py), and
sweep.json: the spec, the mode, the members (total, this folder's range), the elapsed
seconds, the engine ("reference") and the columns with their units."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from refmodel.identity import REFERENCE
from refmodel.integrate.contract import FixedStepMode
from refmodel.integrate.modes import STANDARD
from refmodel.study.sweep.chunks import run_built_chunks
from refmodel.study.sweep.expect import ExpectCheck, check_expectations, reference_values
from refmodel.study.sweep.folder import CSV_NAME, JSON_NAME
from refmodel.study.sweep.plots import write_plots
from refmodel.study.sweep.spec import Sweep
from refmodel.study.sweep.table import StreamedCsv, columns, rows
from refmodel.write import atomic_write

ENGINE = REFERENCE


def _write_json(path: Path, data: dict[str, Any]) -> None:
    atomic_write(path, (json.dumps(data, indent=2, allow_nan=False) + "\n").encode())


def run_sweep(
    sweep: Sweep,
    out: Path,
    mode: FixedStepMode = STANDARD,
    start: int = 0,
    stop: int | None = None,
    shard: str | None = None,
    progress: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """Run members ``start`` to ``stop`` (``shard`` "K/N" names the block) and write
    sweep.csv, sweep.json and the plots into ``out`` (created). The members must have
    been validated (Sweep.validate): an error midway (a member refused as not physics,
    refmodel.integrate.run_warnings.UnresolvedRun) leaves no sweep.csv or sweep.json of
    this run, nor the folder if it made it. Returns what sweep.json holds."""
    stop = sweep.total if stop is None else stop
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    try:
        return _run_into(sweep, out, mode, start, stop, shard, progress)
    except BaseException:
        if created and not any(out.iterdir()):
            out.rmdir()  # a refused sweep leaves no folder it made
        raise


def _run_into(
    sweep: Sweep,
    out: Path,
    mode: FixedStepMode,
    start: int,
    stop: int,
    shard: str | None,
    progress: Callable[[int], None] | None,
) -> dict[str, Any]:
    cols = columns(sweep)
    began = time.perf_counter()
    checks = [ExpectCheck(e) for e in sweep.expect]
    with StreamedCsv(out / CSV_NAME, [c.name for c in cols]) as table:
        for members, cases, results in run_built_chunks(sweep, start, stop, mode, progress):
            table.write(rows(sweep, members, results))
            if checks:
                indexed = [(m.index, c) for m, c in zip(members, cases, strict=True)]
                check_expectations(checks, indexed, reference_values(results))
        elapsed = time.perf_counter() - began
        meta = {
            "name": sweep.name,
            "engine": ENGINE,
            "mode": mode.name,
            "sweep_hash": sweep.sweep_hash(mode.name),
            "spec": sweep.spec(),
            "members": {"total": sweep.total, "start": start, "stop": stop, "shard": shard},
            "elapsed_s": elapsed,
            "columns": [{"name": c.name, "unit": c.unit} for c in cols],
            "impact_frame": None if sweep.frame is None else sweep.frame.describe(),
            "expect": [c.record() for c in checks],
        }
        table.commit()
    return finish(out, meta)


def finish(out: Path, meta: dict[str, Any]) -> dict[str, Any]:
    """Plots from the folder's sweep.csv, then sweep.json (last: a folder with a
    sweep.json is complete)."""
    plots = write_plots(out, meta)
    meta = {**meta, "plots": [p.name for p in plots]}
    _write_json(out / JSON_NAME, meta)
    return meta
