"""Contact kinematics, as LIGGGHTS 3.8's ``surface_model_default.h`` computes them.

For a particle-particle contact, ``delta = x_i - x_j`` and the unit normal
``en = delta / r`` points from j to i. A plane wall acts like a particle j of
infinite radius and mass whose centre is the particle's projection on the plane:
``delta = x_i - projection`` (``fix_wall_gran`` primitive walls, two-sided).

The lever arm for the contact-point velocity and the torque is ``R - deltan / 2``
(not R); the relative tangential velocity at the contact point is
``vtr = vt - (cri w_i + crj w_j) / r x delta``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Index = NDArray[np.intp]


@dataclass
class Kinematics:
    """Per-contact geometry and relative motion of C touching contacts.

    ``i``: index of the particle; ``j``: index of the partner particle, -1 for a wall.
    Lengths in m, velocities in m/s.
    """

    i: Index
    j: Index
    en: Array  # (C, 3) unit normal, pointing towards particle i
    deltan: Array  # (C,) overlap
    vn: Array  # (C,) normal relative velocity, negative while approaching
    vtr: Array  # (C, 3) relative tangential velocity at the contact point
    cri: Array  # (C,) lever arm of i
    crj: Array  # (C,) lever arm of j (0 for a wall)
    reff: Array  # (C,) effective radius
    meff: Array  # (C,) effective mass

    @property
    def is_wall(self) -> NDArray[np.bool_]:
        return self.j < 0


def cross(a: Array, b: Array) -> Array:
    """Row-wise cross product of (C, 3) arrays (faster than np.cross for small C)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def _relative_motion(
    delta: Array, r: Array, radsum: Array, v_rel: Array, w_lever: Array
) -> tuple[Array, Array, Array, Array]:
    """Normal, overlap, normal speed and contact-point tangential velocity.

    ``w_lever`` is ``cri * w_i + crj * w_j`` (rad m/s)."""
    rinv = 1.0 / r
    en = delta * rinv[:, None]
    vn = np.einsum("ij,ij->i", v_rel, en)
    vt = v_rel - vn[:, None] * en
    deltan = radsum - r
    wr = w_lever * rinv[:, None]
    # LIGGGHTS: vtr1 = vt1 - (dz*wr2 - dy*wr3), i.e. vt - wr x delta
    vtr = vt - cross(wr, delta)
    return en, deltan, vn, vtr


def pair_contacts(
    pi: Index, pj: Index, x: Array, v: Array, omega: Array, radius: Array, mass: Array
) -> Kinematics:
    """Kinematics of the touching particle pairs (pi[k], pj[k])."""
    delta = x[pi] - x[pj]
    r = np.sqrt(np.einsum("ij,ij->i", delta, delta))
    ri, rj = radius[pi], radius[pj]
    radsum = ri + rj
    deltan = radsum - r
    cri = ri - 0.5 * deltan
    crj = rj - 0.5 * deltan
    w_lever = cri[:, None] * omega[pi] + crj[:, None] * omega[pj]
    en, deltan, vn, vtr = _relative_motion(delta, r, radsum, v[pi] - v[pj], w_lever)
    mi, mj = mass[pi], mass[pj]
    return Kinematics(
        i=pi,
        j=pj,
        en=en,
        deltan=deltan,
        vn=vn,
        vtr=vtr,
        cri=cri,
        crj=crj,
        reff=ri * rj / (ri + rj),
        meff=mi * mj / (mi + mj),
    )


def wall_contacts(
    pi: Index,
    axis: Index,
    offset: Array,
    wall_velocity: Array,
    x: Array,
    v: Array,
    omega: Array,
    radius: Array,
    mass: Array,
) -> Kinematics:
    """Kinematics of particles pi[k] touching plane walls (axis[k], offset[k]) that
    move in their plane at ``wall_velocity[k]`` (m/s)."""
    n = len(pi)
    delta = np.zeros((n, 3))
    rows = np.arange(n)
    delta[rows, axis] = x[pi, axis] - offset
    r = np.abs(delta[rows, axis])
    ri = radius[pi]
    deltan = ri - r
    cri = ri - 0.5 * deltan
    w_lever = cri[:, None] * omega[pi]
    en, deltan, vn, vtr = _relative_motion(delta, r, ri, v[pi] - wall_velocity, w_lever)
    return Kinematics(
        i=pi,
        j=np.full(n, -1, dtype=np.intp),
        en=en,
        deltan=deltan,
        vn=vn,
        vtr=vtr,
        cri=cri,
        crj=np.zeros(n),
        reff=ri.copy(),
        meff=mass[pi].copy(),
    )


def concatenate(a: Kinematics, b: Kinematics) -> Kinematics:
    """Pairs first, walls second: the order LIGGGHTS adds them in (pair, then fix wall/gran)."""
    if len(b.i) == 0:
        return a
    if len(a.i) == 0:
        return b
    return Kinematics(
        **{
            name: np.concatenate([getattr(a, name), getattr(b, name)])
            for name in Kinematics.__dataclass_fields__
        }
    )
