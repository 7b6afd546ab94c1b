"""The impact frame of a sphere-wall or two-body scene, from the base case, in which
the impact helpers ``impact.speed`` (m/s), ``impact.angle`` (degrees) and
``impact.spin`` (rad/s) are defined (docs/sweeps.md has the formulas)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from refmodel.case.model import Case

Array = NDArray[np.float64]

#: the impact helpers, their units and the range their values must lie in
IMPACT_HELPERS: dict[str, tuple[str, tuple[float, float]]] = {
    "impact.speed": ("m/s", (0.0, math.inf)),
    "impact.angle": ("deg", (0.0, 90.0)),
    "impact.spin": ("rad/s", (-math.inf, math.inf)),
}
#: a tangential part of the relative velocity below this fraction of its magnitude is
#: round-off of a head-on approach, not a direction
TANGENTIAL_ROUND_OFF = 1e-12


@dataclass(frozen=True)
class ImpactFrame:
    """The frame of a scene's impact, from the base case. A sphere-wall scene (one
    particle): the wall with the smallest gap, ``normal`` n the unit normal from it to
    the sphere's centre, the reference velocity the wall's (in-plane) velocity. A
    two-body scene: particle 1 impacts particle 2, n the unit vector from particle 2's
    centre to particle 1's at the start, the reference velocity particle 2's.

    w = v1 - reference is the relative velocity; ``tangent`` t is the unit direction
    of w's part perpendicular to n, or, where w has none, the coordinate axis least
    aligned with n (the first of x, y, z) made perpendicular to n. ``speed`` |w| (m/s)
    and ``angle`` (degrees between -w and n) are the base case's."""

    kind: Literal["sphere-wall", "two-body"]
    normal: Array
    tangent: Array
    reference_velocity: Array
    speed: float
    angle: float
    wall: int | None

    @property
    def spin_axis(self) -> Array:
        """n x t: a positive spin about it rolls particle 1 along t on the surface."""
        return np.cross(self.normal, self.tangent)

    def velocity(self, speed: float, angle: float) -> Array:
        """Particle 1's velocity (m/s) for relative speed ``speed`` (m/s) at ``angle``
        (degrees): v1 = reference + speed (-cos(angle) n + sin(angle) t)."""
        theta = math.radians(angle)
        w = speed * (-math.cos(theta) * self.normal + math.sin(theta) * self.tangent)
        return self.reference_velocity + w

    def describe(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "wall": None if self.wall is None else self.wall + 1,
            "normal": self.normal.tolist(),
            "tangent": self.tangent.tolist(),
            "spin_axis": self.spin_axis.tolist(),
            "speed": self.speed,
            "angle": self.angle,
        }


def impact_frame(case: Case) -> ImpactFrame:
    """The impact frame of a sphere-wall or two-body ``case``; ValueError otherwise."""
    bodies = case.bodies
    if case.particle_blocks:
        raise ValueError("the impact helpers need the particles listed in [[particles]]")
    p = bodies[0]
    x1, v1 = np.array(p.position), np.array(p.velocity)
    if len(bodies) == 2:
        q = bodies[1]
        d = x1 - np.array(q.position)
        normal = d / np.linalg.norm(d)
        reference, wall = np.array(q.velocity), None
        kind: Literal["sphere-wall", "two-body"] = "two-body"
    elif len(bodies) == 1 and case.walls:
        gaps = [abs(p.position[w.axis] - w.offset) - p.radius for w in case.walls]
        wall = int(np.argmin(gaps))
        w = case.walls[wall]
        normal = np.zeros(3)
        # a centre on the plane has no side: take the positive one
        normal[w.axis] = 1.0 if p.position[w.axis] >= w.offset else -1.0
        reference, kind = np.array(w.velocity), "sphere-wall"
    else:
        raise ValueError(
            "the impact helpers need one particle and a wall, or two particles; the case "
            f"has {len(bodies)} particle(s) and {len(case.walls)} wall(s)"
        )
    rel = v1 - reference
    speed = float(np.linalg.norm(rel))
    along = rel - (rel @ normal) * normal
    if speed > 0.0 and float(np.linalg.norm(along)) > TANGENTIAL_ROUND_OFF * speed:
        tangent = along / np.linalg.norm(along)
    else:
        axis = np.eye(3)[int(np.argmin(np.abs(normal)))]
        tangent = axis - (axis @ normal) * normal
        tangent /= np.linalg.norm(tangent)
    # no approach at all: the base direction is head-on
    angle = (
        math.degrees(math.acos(max(-1.0, min(1.0, float(-(rel @ normal)) / speed))))
        if speed > 0.0
        else 0.0
    )
    return ImpactFrame(kind, normal, tangent, reference, speed, angle, wall)
