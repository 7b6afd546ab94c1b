"""The touching contacts of one kind in one force evaluation (:class:`Group`): particle
pairs or particle-wall contacts, with their constants and geometry."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from refmodel.contact import kinematics
from refmodel.contact.kinematics import Kinematics, ParticleColumns
from refmodel.integrate.neighbors import (
    Candidates,
)

Array = NDArray[np.float64]
Index = NDArray[np.intp]


@dataclass
class Group:
    """The touching contacts of one kind in one force evaluation: particle pairs
    (``wall`` None) or particle-wall contacts (``wall``: the wall of each).
    Kinematics are computed a chunk at a time (:meth:`kinematics`)."""

    candidates: Candidates
    touching: Index  # their indices among the candidates
    i: Index
    j: Index  # partner particle (pairs)
    #: the contacts' constants (rows as :meth:`Stepper._contact_settings` lays them out), (K, C)
    constants: Array
    wall: Index | None = None
    ij: Index | None = None  # pairs: (2, C), i and j as rows (``i``, ``j`` view them)
    delta: Array | None = None  # pairs: x_i - x_j, (3, C)
    rsq: Array | None = None  # pairs: |delta|^2
    axis: Index | None = None  # walls
    offset: Array | None = None  # walls
    along: Array | None = None  # walls: x_i - offset along the axis
    distance: Array | None = None  # walls: |along|
    on_axis: NDArray[np.bool_] | None = None  # walls: (3, C), the axis' row
    velocity: Array | None = None  # walls, (3, C)
    #: the dialect's kinematics (refmodel.contact.dialect)
    geometry: kinematics.Geometry = kinematics.LIGGGHTS

    def __len__(self) -> int:
        return len(self.touching)

    def part(self, sl: slice) -> Group:
        """Contacts ``sl`` of the group, as a group (a chunk)."""

        def cut(a: Any) -> Any:
            return None if a is None else a[..., sl]

        return Group(
            self.candidates,
            self.touching[sl],
            self.i[sl],
            self.j[sl],
            self.constants[:, sl],
            wall=cut(self.wall),
            ij=cut(self.ij),
            delta=cut(self.delta),
            rsq=cut(self.rsq),
            axis=cut(self.axis),
            offset=cut(self.offset),
            along=cut(self.along),
            distance=cut(self.distance),
            on_axis=cut(self.on_axis),
            velocity=cut(self.velocity),
            geometry=self.geometry,
        )

    def kinematics(self, vw: Array, rm: Array) -> Kinematics:
        """Kinematics of the contacts at the particles' state: ``vw`` (2, 3, N) their v
        and omega, ``rm`` (2, N) their radii and masses."""
        if self.wall is None:
            assert self.ij is not None and self.delta is not None and self.rsq is not None
            return self.geometry.pair(self.ij, self.delta, self.rsq, vw, rm)
        assert self.along is not None and self.distance is not None
        assert self.on_axis is not None and self.velocity is not None
        return self.geometry.wall(
            self.i, self.j, self.on_axis, self.along, self.distance, self.velocity, vw, rm
        )

    def kinematics_at(self, cols: ParticleColumns) -> Kinematics:
        """Kinematics of the contacts with the particles at ``cols`` (another time
        level than the one the group was found at; the overlap may be negative)."""
        if self.wall is None:
            return self.geometry.pair_contacts(self.i, self.j, cols)
        assert self.axis is not None and self.offset is not None and self.velocity is not None
        return self.geometry.wall_contacts(self.i, self.axis, self.offset, self.velocity, cols)


@dataclass
class WallSet:
    """What the wall candidates keep while they are the candidates: their constants
    (rows of :attr:`Group.constants`), the walls' axes, offsets and velocities (3, C),
    the flat index of the particle's coordinate along the axis in ``x`` (N, 3), the
    axis' row of each as a (3, C) mask, and -1 for every partner."""

    candidates: Candidates
    constants: Array
    axis: Index
    offset: Array
    velocity: Array
    flat: Index
    on_axis: NDArray[np.bool_]
    none: Index
