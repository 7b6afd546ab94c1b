"""The bodies that may touch, and the exact free flight between contacts. Units: SI.

Free flight is exact: constant gravity gives a parabola and a constant spin, and the
next contact start is the first root of a quadratic (|gap| along a wall's axis, or
|x_i - x_j|^2 = (R_i + R_j)^2 for a pair, whose relative motion is linear), polished by
a Newton step. The touch test is the fixed-step code's (refmodel.contact.kinematics).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from refmodel.case.scene import Scene
from refmodel.contact import kinematics

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Candidate:
    """A pair of bodies that may touch: particle ``i`` and particle ``j`` or wall ``wall``."""

    i: int
    j: int = -1
    wall: int = -1

    @property
    def is_wall(self) -> bool:
        return self.wall >= 0

    def name(self) -> str:
        return (
            f"particles {self.i}-{self.j}"
            if not self.is_wall
            else (f"particle {self.i}-walls[{self.wall}]")
        )


def candidates(scene: Scene) -> list[Candidate]:
    """Every pair of bodies of ``scene`` that may touch: each particle with each wall,
    and the two particles of a pair."""
    n, w = scene.particles.n, scene.walls.n
    out = [Candidate(i, wall=k) for i in range(n) for k in range(w)]
    if n == 2:
        out.append(Candidate(0, 1))
    return out


def first_root(a: float, b: float, c: float, *, ended: bool) -> float:
    """First t > 0 where a t^2 + b t + c falls to 0 from c > 0, or, with ``ended``
    (c ~ 0 at a contact that just ended, moving apart), the later root; inf if none."""
    if ended:
        if a >= 0.0 or b <= 0.0:
            return math.inf
        # c ~ 0: one root at ~0 (the end just found), the other the return
        q = -0.5 * (b + math.sqrt(max(b * b - 4.0 * a * c, 0.0)))
        return max(q / a, c / q)
    if a == 0.0:
        return -c / b if b < 0.0 else math.inf
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return math.inf
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    roots = [t for t in (q / a, c / q if q != 0.0 else math.inf) if t > 0.0]
    if not roots:
        return math.inf
    t = min(roots)
    slope = 2.0 * a * t + b
    if slope != 0.0:  # a Newton step polishes the stable formula's root
        t -= (a * t * t + b * t + c) / slope
    return t


class Flight:
    """All particles' state at one time; free flight is exact."""

    def __init__(self, scene: Scene) -> None:
        p = scene.particles
        self.x = p.x.copy()
        self.v = p.v.copy()
        self.w = p.omega.copy()
        self.g = scene.gravity.copy()
        self.t = 0.0

    def advance(self, dt: float, which: list[int] | None = None) -> None:
        """Parabolic flight of particles ``which`` (all) over ``dt`` s."""
        rows = slice(None) if which is None else which
        self.x[rows] += self.v[rows] * dt + 0.5 * self.g * dt * dt
        self.v[rows] += self.g * dt

    def position(self, k: int, dt: float) -> Array:
        return np.asarray(self.x[k] + self.v[k] * dt + 0.5 * self.g * dt * dt)

    def time_to_touch(self, scene: Scene, cand: Candidate, *, ended: bool) -> float:
        """s until ``cand`` touches in free flight from now (inf if never)."""
        p, w = scene.particles, scene.walls
        i = cand.i
        if cand.is_wall:
            axis, off = int(w.axis[cand.wall]), float(w.offset[cand.wall])
            x = float(self.x[i, axis])
            side = 1.0 if x - off >= 0.0 else -1.0
            return first_root(
                0.5 * side * float(self.g[axis]),
                side * float(self.v[i, axis]),
                kinematics.wall_gap(x, off, float(p.radius[i])),
                ended=ended,
            )
        dx = self.x[i] - self.x[cand.j]
        dv = self.v[i] - self.v[cand.j]
        dist = float(np.sqrt(dx @ dx))
        radsum = float(p.radius[i] + p.radius[cand.j])
        if ended:
            return math.inf  # the relative motion is a straight line: no return
        return first_root(
            float(dv @ dv), 2.0 * float(dx @ dv), (dist - radsum) * (dist + radsum), ended=False
        )

    def touching(self, scene: Scene, cand: Candidate) -> bool:
        """The fixed-step code's touch test (refmodel.contact.kinematics)."""
        p, w = scene.particles, scene.walls
        i = cand.i
        if cand.is_wall:
            axis = int(w.axis[cand.wall])
            gap = kinematics.wall_gap(self.x[i, axis], w.offset[cand.wall], p.radius[i])
            return bool(kinematics.wall_touching(gap))
        dx = self.x[i] - self.x[cand.j]
        radsum = p.radius[i] + p.radius[cand.j]
        return bool(kinematics.pair_touching(dx @ dx, radsum))
