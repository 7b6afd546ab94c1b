"""Contact kinematics, as LIGGGHTS 3.8's ``surface_model_default.h`` computes them.

For a particle-particle contact, ``delta = x_i - x_j`` and the unit normal
``en = delta / r`` points from j to i. A plane wall acts like a particle j of
infinite radius and mass whose centre is the particle's projection on the plane:
``delta = x_i - projection`` (``fix_wall_gran`` primitive walls, two-sided).

The lever arm for the contact-point velocity and the torque is ``R - deltan / 2``
(not R); the relative tangential velocity at the contact point is
``vtr = vt - (cri w_i + crj w_j) / r x delta``.

Vectors over contacts are stored component-major, shape (3, C): NumPy's
broadcasts and dot products run about four times faster so than on (C, 3), and
``dot`` adds the components left to right as LIGGGHTS does.

The touch tests and the lever arm are written once, with operators only, so that they
serve arrays and Python floats alike. The converged mode (refmodel.converged) evaluates
one contact on Python floats, some 10^5 times a solve, where a NumPy call on a 3-vector
costs about a microsecond; :func:`contact_velocity_floats` is the float form of the
contact-point velocity for it, and :func:`contact_point_velocity` the (3,)-vector form
for measuring outcomes. tests/refmodel/contact/test_law_forms.py holds both to :func:`pair_contacts`
and :func:`wall_contacts` on random states (1e-14).

A dialect (refmodel.contact.dialect) may compute the kinematics otherwise: LAMMPS takes the
full radii as the lever of the contact-point velocity (:data:`RADIUS`) and the radius as a
wall contact's torque arm (:func:`full_radius`). :class:`Geometry` holds a dialect's
choices; :data:`LIGGGHTS` is the functions above. (LAMMPS tests a wall contact on squared
distances, ``rsq > rad*rad`` apart, fix_wall_gran.cpp:680: in binary64 that is the gap's
test exactly, since d > R implies fl(d^2) > fl(R^2); docs/model.md, "Dialects".)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property, partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Index = NDArray[np.intp]
#: a solid sphere's moment of inertia, in units of m r^2
INERTIA = 0.4


@dataclass
class Kinematics:
    """Per-contact geometry and relative motion of C touching contacts.

    ``i``: index of the particle; ``j``: index of the partner particle, -1 for a wall.
    Lengths in m, velocities in m/s; vectors (3, C).
    """

    i: Index
    j: Index
    en: Array  # (3, C) unit normal, pointing towards particle i
    deltan: Array  # (C,) overlap
    vn: Array  # (C,) normal relative velocity, negative while approaching
    vtr: Array  # (3, C) relative tangential velocity at the contact point
    cri: Array  # (C,) lever arm of i
    crj: Array  # (C,) lever arm of j (0 for a wall)
    reff: Array  # (C,) effective radius
    meff: Array  # (C,) effective mass
    radii: Array | None = None  # pairs: (2, C) radii of i and j
    levers: Array | None = None  # pairs: (2, C) cri and crj


@dataclass
class ParticleColumns:
    """Particle state component-major, (3, N), for gathers into (3, C) arrays."""

    x: Array
    v: Array
    omega: Array
    radius: Array
    mass: Array

    @cached_property
    def vw(self) -> Array:
        """(2, 3, N) v and omega, as the contacts' gathers take them (built once)."""
        return np.stack((self.v, self.omega))

    @cached_property
    def rm(self) -> Array:
        """(2, N) radii and masses, as the contacts' gathers take them (built once)."""
        return np.stack((self.radius, self.mass))

    @classmethod
    def of(cls, x: Array, v: Array, omega: Array, radius: Array, mass: Array) -> ParticleColumns:
        """From (N, 3) state arrays."""
        return cls(
            np.ascontiguousarray(x.T),
            np.ascontiguousarray(v.T),
            np.ascontiguousarray(omega.T),
            radius,
            mass,
        )


def pair_touching(rsq: Any, radsum: Any) -> Any:
    """Whether two spheres touch: their centre distance squared ``rsq`` (m^2) below the
    square of the sum of their radii (m), strictly, as LIGGGHTS' pair gran."""
    return rsq < radsum * radsum


def pair_overlap(distance: Any, radsum: Any) -> Any:
    """Overlap (m) of two spheres at centre ``distance`` (m) with radii summing to
    ``radsum`` (m); negative while apart."""
    return radsum - distance


def wall_gap(x_along: Any, offset: Any, radius: Any) -> Any:
    """Gap (m) between a sphere and a two-sided plane wall: the distance of the centre
    coordinate ``x_along`` along the wall's axis from the plane at ``offset``, less the
    radius; negative while they overlap."""
    return abs(x_along - offset) - radius


def wall_touching(gap: Any) -> Any:
    """Whether a sphere touches a plane wall: gap <= 0, inclusive, as fix wall/gran."""
    return gap <= 0.0


def lever_arm(radius: Any, deltan: Any) -> Any:
    """The lever arm (m) of the contact-point velocity and the torque, ``R - deltan/2``
    (surface_model_default.h)."""
    return radius - 0.5 * deltan


def contact_point_velocity(en: Array, v_rel: Array, w_lever: Array) -> tuple[float, Array]:
    """Normal relative speed (m/s, negative approaching) and the contact point's
    tangential relative velocity ``vt - w_lever x en`` (3,) of one contact with unit
    normal ``en`` (3,), relative velocity ``v_rel`` (3,) m/s and ``w_lever = cri w_i +
    crj w_j`` (3,) m rad/s."""
    vn = float(v_rel @ en)
    return vn, v_rel - vn * en - np.cross(w_lever, en)


def contact_velocity_floats(
    e0: float,
    e1: float,
    e2: float,
    u0: float,
    u1: float,
    u2: float,
    l0: float,
    l1: float,
    l2: float,
) -> tuple[float, float, float, float, float, float, float]:
    """:func:`contact_point_velocity` on Python floats: unit normal (e0, e1, e2), relative
    velocity (u0, u1, u2), ``w_lever`` (l0, l1, l2); returns the normal speed, vt and
    vtr = vt - w_lever x en, component by component."""
    vn = u0 * e0 + u1 * e1 + u2 * e2
    vt0, vt1, vt2 = u0 - vn * e0, u1 - vn * e1, u2 - vn * e2
    return (
        vn,
        vt0,
        vt1,
        vt2,
        vt0 - (l1 * e2 - l2 * e1),
        vt1 - (l2 * e0 - l0 * e2),
        vt2 - (l0 * e1 - l1 * e0),
    )


def dot(a: Array, b: Array) -> Array:
    """Per-contact dot product of (3, C) arrays, summed x + y + z as LIGGGHTS (one
    product of the arrays, then its rows added left to right: not ``sum``, which may
    add them in another order)."""
    ab = a * b
    return ab[0] + ab[1] + ab[2]


#: the rows of a and b whose products make a x b: rows 0-2 less rows 3-5
_CROSS_A = np.array([1, 2, 0, 2, 0, 1])
_CROSS_B = np.array([2, 0, 1, 1, 2, 0])


def cross(a: Array, b: Array) -> Array:
    """Per-contact cross product of (3, C) arrays: (a1 b2 - a2 b1, a2 b0 - a0 b2,
    a0 b1 - a1 b0), the six products as one."""
    ab = a.take(_CROSS_A, axis=0) * b.take(_CROSS_B, axis=0)
    return ab[:3] - ab[3:]


def _relative_motion(
    delta: Array, r: Array, v_rel: Array, w_lever: Array
) -> tuple[Array, Array, Array]:
    """Normal, normal speed and contact-point tangential velocity.

    ``w_lever`` is ``cri * w_i + crj * w_j`` (rad m/s)."""
    rinv = 1.0 / r
    en = delta * rinv
    vn = dot(v_rel, en)
    vt = v_rel - vn * en
    wr = w_lever * rinv
    # LIGGGHTS: vtr1 = vt1 - (dz*wr2 - dy*wr3), i.e. vt - wr x delta
    vtr = vt - cross(wr, delta)
    return en, vn, vtr


def pair_kinematics(
    ij: Index, delta: Array, rsq: Array, vw: Array, rm: Array, slip: SlipArm | None = None
) -> Kinematics:
    """Kinematics of the touching particle pairs (ij[0, k], ij[1, k]), ``ij`` (2, C), with
    ``delta = x_i - x_j`` (3, C) and its squared length ``rsq``; ``vw`` (2, 3, N) are the
    particles' v and omega, ``rm`` (2, N) their radii and masses. The quantities of i and
    of j are gathered together and computed as one: (2, C) rows for the lever arms, R* and
    m*. ``slip``: a dialect's lever arm of the contact-point velocity (None: LIGGGHTS'
    R - deltan/2); the torque arm is R - deltan/2 in both codes (pair_granular.cpp:663,
    693)."""
    g = rm.take(ij, axis=1)  # (radius, mass) x (i, j)
    r = np.sqrt(rsq)
    sums = g[:, 0] + g[:, 1]  # ri + rj, mi + mj
    eff = g[:, 0] * g[:, 1] / sums  # R*, m*
    deltan = pair_overlap(r, sums[0])
    lever = lever_arm(g[0], deltan)  # cri, crj
    vg, wg = vw.take(ij, axis=2)  # v, omega of i and j
    w = wg * (lever if slip is None else slip.lever(g[0], deltan))
    motion = _relative_motion if slip is None else slip.relative_motion
    en, vn, vtr = motion(delta, r, vg[:, 0] - vg[:, 1], w[:, 0] + w[:, 1])
    return Kinematics(
        i=ij[0],
        j=ij[1],
        en=en,
        deltan=deltan,
        vn=vn,
        vtr=vtr,
        cri=lever[0],
        crj=lever[1],
        reff=eff[0],
        meff=eff[1],
        radii=g[0],
        levers=lever,
    )


def pair_contacts(
    pi: Index,
    pj: Index,
    p: ParticleColumns,
    delta: Array | None = None,
    rsq: Array | None = None,
    slip: SlipArm | None = None,
) -> Kinematics:
    """Kinematics of the touching particle pairs (pi[k], pj[k]); ``delta = x_i - x_j``
    (3, C) and its squared length ``rsq`` may be passed in when already computed;
    ``slip`` as for :func:`pair_kinematics`."""
    if delta is None or rsq is None:
        delta = p.x.take(pi, axis=1) - p.x.take(pj, axis=1)
        rsq = dot(delta, delta)
    return pair_kinematics(np.stack((pi, pj)), delta, rsq, p.vw, p.rm, slip)


def wall_kinematics(
    pi: Index,
    pj: Index,
    on_axis: NDArray[np.bool_],
    along: Array,
    distance: Array,
    wall_velocity: Array,
    vw: Array,
    rm: Array,
    slip: SlipArm | None = None,
    torque_lever: Callable[[Any, Any], Any] | None = None,
) -> Kinematics:
    """Kinematics of particles pi[k] touching plane walls, ``on_axis`` (3, C) the row of
    each wall's axis, the centres ``along[k]`` (signed, m) from the plane along that axis
    and ``distance`` = |along|, the walls moving in their plane at ``wall_velocity`` (3,
    C) m/s; ``pj`` the partners (-1); ``vw`` (2, 3, N) and ``rm`` (2, N) as for
    :func:`pair_kinematics`. A dialect's ``slip`` lever arm (as for pair_kinematics) and
    ``torque_lever`` (radius, deltan) -> m, which ``cri`` holds (None: R - deltan/2)."""
    delta = np.where(on_axis, along, 0.0)
    g = rm.take(pi, axis=1)  # radius, mass
    deltan = pair_overlap(distance, g[0])  # a wall: the radius is the sum of the radii
    arm = lever_arm(g[0], deltan)
    cri = arm if torque_lever is None else np.asarray(torque_lever(g[0], deltan))
    vi, wi = vw.take(pi, axis=2)
    w_lever = (arm if slip is None else slip.lever(g[0], deltan)) * wi
    v_rel = vi - wall_velocity
    motion = _relative_motion if slip is None else slip.relative_motion
    en, vn, vtr = motion(delta, distance, v_rel, w_lever)
    return Kinematics(
        i=pi,
        j=pj,
        en=en,
        deltan=deltan,
        vn=vn,
        vtr=vtr,
        cri=cri,
        crj=np.zeros(len(pi)),
        reff=g[0],
        meff=g[1],
    )


def wall_contacts(
    pi: Index,
    axis: Index,
    offset: Array,
    wall_velocity: Array,
    p: ParticleColumns,
    slip: SlipArm | None = None,
    torque_lever: Callable[[Any, Any], Any] | None = None,
) -> Kinematics:
    """Kinematics of particles pi[k] touching plane walls (axis[k], offset[k]) that
    move in their plane at ``wall_velocity`` (3, C) m/s; ``slip`` and ``torque_lever``
    as for :func:`wall_kinematics`."""
    along = p.x[axis, pi] - offset
    return wall_kinematics(
        pi,
        np.full(len(pi), -1, dtype=np.intp),
        np.arange(3)[:, None] == axis,
        along,
        np.abs(along),
        wall_velocity,
        p.vw,
        p.rm,
        slip,
        torque_lever,
    )


# -- dialects ------------------------------------------------------------------------------


def full_radius(radius: Any, deltan: Any) -> Any:
    """LAMMPS' lever arm: the radius itself (m), whatever the overlap
    (pair_granular.cpp:395, fix_wall_gran.cpp:1236 and, a wall's torque, 1512)."""
    return radius


def _relative_motion_lammps(
    delta: Array, r: Array, v_rel: Array, w_lever: Array
) -> tuple[Array, Array, Array]:
    """:func:`_relative_motion` in LAMMPS' arithmetic (pair_granular.cpp:298-402,
    fix_wall_gran.cpp:1159-1243): ``vtr = vt - w_lever x n`` with ``w_lever = R_i w_i +
    R_j w_j``, not divided by r."""
    rinv = 1.0 / r
    en = delta * rinv
    vn = dot(v_rel, en)
    vt = v_rel - vn * en
    # LAMMPS: vtr1 = vt1 - (nz*wr2-ny*wr3), i.e. vt - wr x n
    return en, vn, vt - cross(w_lever, en)


Motion = Callable[[Array, Array, Array, Array], tuple[Array, Array, Array]]


@dataclass(frozen=True)
class SlipArm:
    """A dialect's switch ``slip_arm``: the lever arm (radius, deltan) -> m of the
    contact-point velocity, and the relative motion (en, vn, vtr) formed with it."""

    lever: Callable[[Any, Any], Any]
    relative_motion: Motion


#: LIGGGHTS: R - deltan/2 (surface_model_default.h)
CONTACT_POINT = SlipArm(lever_arm, _relative_motion)
#: LAMMPS: the full radii
RADIUS = SlipArm(full_radius, _relative_motion_lammps)


class Geometry:
    """A dialect's contact kinematics, from its slip lever arm and its wall torque arm:
    ``pair`` and ``wall`` are :func:`pair_kinematics` and :func:`wall_kinematics` with
    them (for LIGGGHTS' arms, the functions themselves)."""

    def __init__(self, slip: SlipArm, wall_torque_lever: Callable[[Any, Any], Any]) -> None:
        # None: the functions' own arms, LIGGGHTS'
        self._slip = None if slip is CONTACT_POINT else slip
        self._torque = None if wall_torque_lever is lever_arm else wall_torque_lever
        self.pair: Callable[..., Kinematics] = (
            pair_kinematics if self._slip is None else partial(pair_kinematics, slip=self._slip)
        )
        self.wall: Callable[..., Kinematics] = (
            wall_kinematics
            if self._slip is None and self._torque is None
            else partial(wall_kinematics, slip=self._slip, torque_lever=self._torque)
        )

    def pair_contacts(self, pi: Index, pj: Index, p: ParticleColumns) -> Kinematics:
        """:func:`pair_contacts` in this geometry."""
        return pair_contacts(pi, pj, p, slip=self._slip)

    def wall_contacts(
        self, pi: Index, axis: Index, offset: Array, wall_velocity: Array, p: ParticleColumns
    ) -> Kinematics:
        """:func:`wall_contacts` in this geometry."""
        return wall_contacts(pi, axis, offset, wall_velocity, p, self._slip, self._torque)


#: LIGGGHTS' kinematics
LIGGGHTS = Geometry(CONTACT_POINT, lever_arm)
