"""A sweep's folder: the names of its files, and reading them back (sweep.json, and
columns of sweep.csv)."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

CSV_NAME = "sweep.csv"
JSON_NAME = "sweep.json"


class SweepOutputError(ValueError):
    """A sweep folder that cannot be read or merged; the message names the folder."""


def read_meta(folder: Path) -> dict[str, Any]:
    """The sweep.json of ``folder``; SweepOutputError naming the folder if it has none."""
    path = folder / JSON_NAME
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepOutputError(
            f"{folder}: no {JSON_NAME}: not a (finished) sweep's folder"
        ) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise SweepOutputError(f"{folder}: {JSON_NAME} cannot be read: {err}") from None
    for key in ("sweep_hash", "members", "columns", "spec", "name", "mode"):
        if key not in meta:
            raise SweepOutputError(f"{folder}: {JSON_NAME} has no '{key}': not a sweep's record")
    return dict(meta)


def read_columns(path: Path, names: Sequence[str]) -> dict[str, Array]:
    """The named columns of a sweep.csv as floats (an empty cell: nan); ``member`` too."""
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        where = {n: header.index(n) for n in (*names, "member") if n in header}
        data: dict[str, list[float]] = {n: [] for n in where}
        for row in reader:
            for n, k in where.items():
                data[n].append(float(row[k]) if row[k] != "" else math.nan)
    return {n: np.array(v, dtype=np.float64) for n, v in data.items()}
