"""Merging shards: the folders of a sweep's shards joined into one, every member
exactly once, as if the sweep had run whole."""

from __future__ import annotations

import csv
import math
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from refmodel.study.sweep.expect import merged_records
from refmodel.study.sweep.folder import CSV_NAME, JSON_NAME, SweepOutputError, read_meta
from refmodel.study.sweep.run import finish
from refmodel.study.sweep.table import StreamedCsv


def merge(folders: Sequence[Path], out: Path | None = None) -> tuple[Path, dict[str, Any]]:
    """Join the shards in ``folders`` into ``out`` (default: out/sweeps/<name>): the
    same sweep (sweep hash), every member exactly once. Writes sweep.csv, sweep.json
    and the plots; SweepOutputError naming the folder and the reason, and nothing
    written, if they do not join."""
    if not folders:
        raise SweepOutputError("merge needs the folders of the shards")
    metas = [(f, read_meta(f)) for f in folders]
    first, meta0 = metas[0]
    for folder, meta in metas[1:]:
        if meta["sweep_hash"] != meta0["sweep_hash"]:
            raise SweepOutputError(
                f"{folder}: a different sweep from {first} (sweep hash {meta['sweep_hash'][:12]}, "
                f"not {meta0['sweep_hash'][:12]}: another case, axes, seed or mode)"
            )
    total = int(meta0["members"]["total"])
    ordered = sorted(metas, key=lambda fm: (fm[1]["members"]["start"], fm[1]["members"]["stop"]))
    reached, last = 0, None
    if len({f.resolve() for f in folders}) < len(folders):
        twice = next(
            f for k, f in enumerate(folders) if f.resolve() in {g.resolve() for g in folders[:k]}
        )
        raise SweepOutputError(f"{twice}: given twice")
    for folder, meta in ordered:
        start, stop = int(meta["members"]["start"]), int(meta["members"]["stop"])
        if start > reached:
            after = f"after {last}, " if last is not None else ""
            raise SweepOutputError(
                f"{folder}: members {reached}..{start - 1} are missing ({after}before this "
                "shard): a shard is not given"
            )
        if start < reached:
            raise SweepOutputError(
                f"{folder}: members {start}..{min(stop, reached) - 1} are also in {last}"
            )
        reached, last = stop, folder
    if reached < total:
        raise SweepOutputError(
            f"{last}: members {reached}..{total - 1} are missing (after this shard): a shard "
            "is not given"
        )
    out = out if out is not None else Path("out") / "sweeps" / str(meta0["name"])
    out.mkdir(parents=True, exist_ok=True)
    header = [c["name"] for c in meta0["columns"]]
    with StreamedCsv(out / CSV_NAME, header) as table:
        for folder, meta in ordered:
            table.write(_shard_rows(folder, meta, header))
        merged = {
            **{k: v for k, v in meta0.items() if k != "plots"},
            "members": {"total": total, "start": 0, "stop": total, "shard": None},
            "elapsed_s": math.fsum(float(m["elapsed_s"]) for _, m in metas),
            "expect": merged_records([m.get("expect", []) for _, m in ordered]),
            "merged_from": [
                {
                    "folder": str(f),
                    "shard": m["members"]["shard"],
                    "start": m["members"]["start"],
                    "stop": m["members"]["stop"],
                    "elapsed_s": m["elapsed_s"],
                }
                for f, m in ordered
            ],
        }
        table.commit()
    return out, finish(out, merged)


def _shard_rows(folder: Path, meta: dict[str, Any], header: list[str]) -> Iterator[list[str]]:
    """The rows of a shard's sweep.csv, checked to be its members start..stop-1 in
    order, each once."""
    path = folder / CSV_NAME
    start, stop = int(meta["members"]["start"]), int(meta["members"]["stop"])
    try:
        fh = open(path, newline="", encoding="utf-8")
    except OSError as err:
        raise SweepOutputError(f"{folder}: {CSV_NAME} cannot be read: {err.strerror}") from None
    with fh:
        reader = csv.reader(fh)
        if next(reader, None) != header:
            raise SweepOutputError(f"{folder}: {CSV_NAME} has other columns than {JSON_NAME} says")
        expected = start
        for row in reader:
            got = int(row[0]) if row and row[0].isdigit() else None
            if got != expected:
                if got is None:
                    what = f"a row without a member index after member {expected - 1}"
                elif start <= got < expected:
                    what = f"member {got} is duplicated"
                elif expected < got < stop:
                    what = f"member {expected} is missing"
                else:
                    what = f"member {got} is outside the shard's members {start}..{stop - 1}"
                raise SweepOutputError(f"{folder}: {CSV_NAME}: {what}")
            expected += 1
            yield row
        if expected != stop:
            raise SweepOutputError(
                f"{folder}: {CSV_NAME}: members {expected}..{stop - 1} are missing"
            )
