"""Candidate contacts: particle pairs and particle-wall pairs that may touch.

Two ways to find them:

- ``all_pairs``: every pair, for scenes of a few bodies (no rebuilds ever);
- a neighbour list with a skin, as LIGGGHTS builds it: candidates are the pairs
  closer than ``r_i + r_j + skin`` (walls: gap below ``skin``), and the list is
  rebuilt only when some particle has moved more than half the skin since the
  last build (LIGGGHTS' ``neigh_modify check yes``).

Each candidate carries its contact history (shear displacement, whether it has
eroded, diagnostics); a rebuild carries the history of every candidate that is
still a candidate, so a contact that persists across a rebuild is the same
contact. Candidates are kept sorted by (i, j), which makes the order, and so the
floating-point sums, the same on every machine.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

Array = NDArray[np.float64]
Index = NDArray[np.intp]

#: how a run finds candidate contacts: "all" every pair, "list" a neighbour list with a
#: skin, "auto" every pair for a few bodies, else the list (refmodel.integrate.stepper)
Neighbors = Literal["auto", "list", "all"]


@dataclass
class Candidates:
    """Candidate contacts of one kind: particle ``i`` with partner ``j`` (a particle
    index for pairs, a wall index for walls), sorted by (i, j), and their history."""

    i: Index
    j: Index
    n_partners: int  # number of particles (pairs) or walls (walls), for the sort key
    history: dict[str, NDArray] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.i)

    @property
    def keys(self) -> NDArray[np.int64]:
        return self.i.astype(np.int64) * self.n_partners + self.j

    def add_history(self, name: str, width: int | None, dtype: type = float) -> None:
        """Allocate a zeroed history slot: one value a contact (``width`` None), or a
        vector, stored component-major as (width, C)."""
        shape = (len(self),) if width is None else (width, len(self))
        self.history[name] = np.zeros(shape, dtype=dtype)

    def carry_history_to(self, new: Candidates) -> None:
        """Give ``new`` the history slots of ``self``, values kept for the candidates in both."""
        old_keys, new_keys = self.keys, new.keys
        pos = np.searchsorted(new_keys, old_keys)
        pos = np.minimum(pos, max(len(new_keys) - 1, 0))
        kept = (new_keys[pos] == old_keys) if len(new_keys) else np.zeros(len(old_keys), bool)
        for name, values in self.history.items():
            fresh = np.zeros(values.shape[:-1] + (len(new),), dtype=values.dtype)
            fresh[..., pos[kept]] = values[..., kept]
            new.history[name] = fresh


def _sorted(i: Index, j: Index, n_partners: int) -> tuple[Index, Index]:
    order = np.argsort(i.astype(np.int64) * n_partners + j, kind="stable")
    return i[order], j[order]


def all_pairs(n: int) -> Candidates:
    """Every particle pair i < j."""
    i, j = np.triu_indices(n, k=1)
    return Candidates(i.astype(np.intp), j.astype(np.intp), n)


def all_walls(n: int, n_walls: int) -> Candidates:
    """Every particle with every wall."""
    i, k = np.meshgrid(np.arange(n), np.arange(n_walls), indexing="ij")
    return Candidates(i.ravel().astype(np.intp), k.ravel().astype(np.intp), n_walls)


def pair_candidates(x: Array, radius: Array, skin: float) -> Candidates:
    """Pairs i < j with centre distance below r_i + r_j + skin."""
    n = len(x)
    if n < 2:
        return Candidates(np.zeros(0, np.intp), np.zeros(0, np.intp), n)
    tree = cKDTree(x)
    pairs = tree.query_pairs(2.0 * float(radius.max()) + skin, output_type="ndarray")
    i, j = pairs[:, 0].astype(np.intp), pairs[:, 1].astype(np.intp)
    d = x[i] - x[j]
    reach = radius[i] + radius[j] + skin
    close = np.einsum("ij,ij->i", d, d) < reach * reach
    i, j = _sorted(i[close], j[close], n)
    return Candidates(i, j, n)


def wall_candidates(x: Array, radius: Array, axis: Index, offset: Array, skin: float) -> Candidates:
    """Particles whose gap to a plane wall is below the skin."""
    n_walls = len(axis)
    gap = np.abs(x[:, axis] - offset[None, :]) - radius[:, None]  # (N, W)
    i, k = np.nonzero(gap < skin)
    i, k = _sorted(i.astype(np.intp), k.astype(np.intp), n_walls)
    return Candidates(i, k, n_walls)


@dataclass
class NeighborList:
    """Rebuilds candidates when a particle moved more than half the skin (m)."""

    skin: float
    x_at_build: Array = field(default_factory=lambda: np.zeros((0, 3)))
    builds: int = 0

    def needs_rebuild(self, x: Array) -> bool:
        if self.builds == 0 or len(x) != len(self.x_at_build):
            return True
        moved = x - self.x_at_build
        return bool(np.max(np.einsum("ij,ij->i", moved, moved)) > (0.5 * self.skin) ** 2)

    def build(
        self, x: Array, radius: Array, axis: Index, offset: Array
    ) -> tuple[Candidates, Candidates]:
        self.x_at_build = x.copy()
        self.builds += 1
        return (
            pair_candidates(x, radius, self.skin),
            wall_candidates(x, radius, axis, offset, self.skin),
        )


# -- ensembles: independent members in one scene -----------------------------------------


def blocks(member: Index, n_members: int) -> tuple[Index, Index]:
    """(first index, count) of each member's block in ``member`` (non-decreasing)."""
    count = np.bincount(member, minlength=n_members).astype(np.intp)
    first = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.intp)
    return first, count


def member_pairs(member: Index, n_members: int) -> Candidates:
    """Every pair i < j of particles of the same member, sorted by (i, j): the pairs
    each member alone would test (:func:`all_pairs`), never a pair across members.
    ``member`` (N,) is each particle's member, non-decreasing."""
    n = len(member)
    first, count = blocks(member, n_members)
    parts_i, parts_j = [np.zeros(0, np.intp)], [np.zeros(0, np.intp)]
    for size in np.unique(count[count > 1]):  # one array operation per member size
        a, b = np.triu_indices(int(size), k=1)
        starts = first[count == size][:, None]
        parts_i.append((starts + a).ravel())
        parts_j.append((starts + b).ravel())
    i, j = _sorted(np.concatenate(parts_i), np.concatenate(parts_j), n)
    return Candidates(i, j, n)


def member_walls(member: Index, wall_member: Index, n_members: int) -> Candidates:
    """Every particle with every wall of its own member, sorted by (i, wall)."""
    first, count = blocks(wall_member, n_members)
    per_particle = count[member]
    i = np.repeat(np.arange(len(member), dtype=np.intp), per_particle)
    # the k-th wall of particle i's member: its block's first wall plus k
    rank = np.arange(len(i), dtype=np.intp) - np.repeat(
        np.cumsum(per_particle) - per_particle, per_particle
    )
    k = first[member[i]] + rank
    return Candidates(i, k.astype(np.intp), len(wall_member))


@dataclass
class MemberRebuilds:
    """The neighbour-rebuild events of independent members, each as if it ran alone: a
    member rebuilds when one of its particles moved more than half its own skin (m)
    since its last build (:meth:`NeighborList.needs_rebuild`). Every pair of a member
    stays a candidate (members are small), so a rebuild changes no candidate; it only
    clears the history of the member's pairs that do not touch then (LIGGGHTS)."""

    member: Index  # (N,) each particle's member, non-decreasing
    first: Index  # (M,) each member's first particle
    skin: Array  # (M,) m
    x_at_build: Array

    @classmethod
    def start(cls, member: Index, skin: Array, x: Array) -> MemberRebuilds:
        """The first build of every member, at positions ``x`` (N, 3) m."""
        first, _ = blocks(member, len(skin))
        return cls(member, first, skin, x.copy())

    def due(self, x: Array) -> NDArray[np.bool_]:
        """(M,) whether each member rebuilds now, at positions ``x``; records the builds'
        positions."""
        moved = x - self.x_at_build
        farthest = np.maximum.reduceat(np.einsum("ij,ij->i", moved, moved), self.first)
        due = np.asarray(farthest > (0.5 * self.skin) ** 2)
        if due.any():
            rebuilt = due[self.member]
            self.x_at_build[rebuilt] = x[rebuilt]
        return due
