"""Particle generators for ``[[particle_blocks]]``: a lattice block, or a seeded loose
random packing without overlaps.

Both are deterministic: the same block gives the same particles on every machine
(NumPy's PCG64 generator, draws in a fixed order: diameters, cells, jitter, types,
velocities). Lengths in m.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: how a block places its spheres: a simple cubic lattice or a loose random packing
BlockKind = Literal["lattice", "random"]


@dataclass(frozen=True)
class Generated:
    """Positions (N, 3), diameters (N,), 1-based types (N,), velocities (N, 3)."""

    position: Array
    diameter: Array
    type: NDArray[np.int64]
    velocity: Array


def _grid(lo: Array, hi: Array, pitch: float, margin: float) -> Array:
    """Centres of a cubic grid of ``pitch`` inside [lo + margin, hi - margin], x fastest."""
    span = hi - lo - 2.0 * margin
    n = np.floor(span / pitch + 1e-9).astype(int) + 1
    if np.any(span < 0.0) or np.any(n < 1):
        return np.zeros((0, 3))
    iz, iy, ix = np.meshgrid(np.arange(n[2]), np.arange(n[1]), np.arange(n[0]), indexing="ij")
    idx = np.column_stack([ix.ravel(), iy.ravel(), iz.ravel()])
    return lo + margin + idx * pitch


def lattice(
    lo: Array, hi: Array, spacing: float, diameter: Array | float, count: int | None
) -> Array:
    """Centres of a simple cubic lattice of ``spacing`` in the box [lo, hi], particles
    inside the box; the first ``count`` (x fastest, then y, then z) if given."""
    d_max = float(np.max(diameter))
    points = _grid(lo, hi, spacing, 0.5 * d_max)
    if count is not None:
        if count > len(points):
            raise ValueError(f"count {count} exceeds the {len(points)} lattice sites of the box")
        points = points[:count]
    return points


def random_packing(
    lo: Array, hi: Array, diameter: Array, rng: np.random.Generator, gap: float = 0.05
) -> Array:
    """Loose random packing: each sphere in its own randomly chosen cell of size
    ``(1 + gap) d_max``, jittered inside it, so no two spheres overlap."""
    d_max = float(np.max(diameter))
    cell = (1.0 + gap) * d_max
    cells = _grid(lo, hi, cell, 0.5 * cell)
    count = len(diameter)
    if count > len(cells):
        raise ValueError(
            f"count {count} does not fit: the box holds {len(cells)} cells of {cell:.4g} m"
        )
    chosen = np.sort(rng.choice(len(cells), size=count, replace=False))
    room = 0.5 * (cell - diameter)[:, None]
    jitter = rng.uniform(-1.0, 1.0, size=(count, 3)) * room
    return np.asarray(cells[chosen] + jitter)


def generate_block(
    *,
    kind: BlockKind,
    lo: tuple[float, float, float],
    hi: tuple[float, float, float],
    seed: int,
    diameter: float | None,
    diameter_range: tuple[float, float] | None,
    types: dict[int, float],
    velocity: tuple[float, float, float],
    velocity_spread: float,
    count: int | None,
    spacing: float | None,
) -> Generated:
    """The particles of one block (see cases/README.md for the fields)."""
    rng = np.random.Generator(np.random.PCG64(seed))
    lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    if kind == "lattice":
        d_fixed = diameter if diameter is not None else max(diameter_range or (0.0, 0.0))
        pitch = spacing if spacing is not None else d_fixed
        position = lattice(lo_a, hi_a, pitch, d_fixed, count)
        n = len(position)
        if diameter_range is not None:
            diam = rng.uniform(diameter_range[0], diameter_range[1], size=n)
        else:
            diam = np.full(n, float(d_fixed))
    else:
        assert count is not None
        if diameter_range is not None:
            diam = rng.uniform(diameter_range[0], diameter_range[1], size=count)
        else:
            diam = np.full(count, float(diameter or 0.0))
        position = random_packing(lo_a, hi_a, diam, rng)
        n = count
    type_ids = np.array(sorted(types), dtype=np.int64)
    weights = np.array([types[t] for t in type_ids])
    typ = (
        rng.choice(type_ids, size=n, p=weights / weights.sum())
        if len(type_ids) > 1
        else np.full(n, type_ids[0], dtype=np.int64)
    )
    vel = np.tile(np.asarray(velocity, dtype=float), (n, 1))
    if velocity_spread > 0.0:
        vel = vel + rng.uniform(-velocity_spread, velocity_spread, size=(n, 3))
    return Generated(position=position, diameter=diam, type=typ, velocity=vel)
