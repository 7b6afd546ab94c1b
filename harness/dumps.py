"""Readers of LIGGGHTS ``dump custom`` files."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray


@dataclass
class Frame:
    """One dumped time step: per-atom columns, rows sorted by atom id."""

    step: int
    columns: dict[str, NDArray[np.float64]]


def read_dump_custom(path: str | Path) -> list[Frame]:
    """All frames of a ``dump custom`` file, in file order."""
    frames: list[Frame] = []
    lines = Path(path).read_text(encoding="ascii").splitlines()
    k = 0
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            step = int(lines[k + 1])
            n = int(lines[k + 3])
            header = lines[k + 8].split()[2:]
            rows = np.array([[float(v) for v in lines[k + 9 + r].split()] for r in range(n)])
            rows = rows.reshape(n, len(header))
            order = np.argsort(rows[:, header.index("id")]) if "id" in header else slice(None)
            frames.append(Frame(step, {h: rows[order, c] for c, h in enumerate(header)}))
            k += 9 + n
        else:
            k += 1
    return frames
