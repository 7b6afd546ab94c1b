"""What the accuracy sweep measures of a two-body scene (one particle and a wall, or
two particles), by any integration mode: the converged solution and every fixed step.

First-contact quantities cover the scene's first contact, from its start to its end;
the state and the wear are taken at the end of the run (the same end time for every
time step of a sweep). Units: SI.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .contact import kinematics

if TYPE_CHECKING:
    from .integrate import Result

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ContactOutcome:
    """One run's measured quantities. Arrays have one row per particle (1 or 2)."""

    #: (n, 3) m/s and rad/s, at the end of the run
    velocity: Array
    omega: Array
    #: the first contact: -v_n(after) / v_n(before) of the normal relative velocity
    restitution: float
    #: the first contact: v_t(after) / v_t(before) of the contact point's tangential
    #: relative velocity (nan when it had none before)
    tangential_restitution: float
    #: s and m, of the first contact
    contact_duration: float
    max_overlap: float
    #: (n,) volume fractions at the end of the run (zeros where the case has no wear)
    xi_erosive: Array
    xi_abrasive: Array
    attrition: Array


# -- measuring a fixed-step run ---------------------------------------------------------


@dataclass(frozen=True)
class Walls:
    """Plane walls: ``axis`` 0/1/2, ``offset`` (m), in-plane ``velocity`` (W, 3) m/s."""

    axis: NDArray[np.intp]
    offset: Array
    velocity: Array


def _contact_overlaps(x: Array, radius: Array, walls: Walls) -> list[tuple[int, int, Array]]:
    """(i, partner, overlap over the steps) of each possible contact: the pair (partner
    j >= 0) and every particle-wall contact (partner -1 - wall). Overlaps in m."""
    n = x.shape[1]
    out = []
    if n == 2:
        d = x[:, 0] - x[:, 1]
        distance = np.sqrt(np.einsum("sk,sk->s", d, d))
        out.append((0, 1, kinematics.pair_overlap(distance, radius[:, 0] + radius[:, 1])))
    for i in range(n):
        for k in range(len(walls.axis)):
            gap = kinematics.wall_gap(x[:, i, walls.axis[k]], walls.offset[k], radius[:, i])
            out.append((i, -1 - k, -gap))
    return out


def _contact_velocities(
    i: int, partner: int, x: Array, v: Array, omega: Array, radius: Array, walls: Walls
) -> tuple[float, Array]:
    """Normal relative speed (negative approaching) and the contact point's tangential
    relative velocity (3,) of one state (x, v, omega (N, 3)), lever arms at zero overlap."""
    if partner >= 0:
        d = x[i] - x[partner]
        en = d / np.linalg.norm(d)
        v_rel = v[i] - v[partner]
        w_lever = radius[i] * omega[i] + radius[partner] * omega[partner]
    else:
        k = -1 - partner
        en = np.zeros(3)
        en[walls.axis[k]] = np.sign(x[i, walls.axis[k]] - walls.offset[k])
        v_rel = v[i] - walls.velocity[k]
        w_lever = radius[i] * omega[i]
    return kinematics.contact_point_velocity(en, v_rel, w_lever)


def _crossing(t0: float, t1: float, d0: float, d1: float) -> float:
    """Time at which an overlap linear between (t0, d0) and (t1, d1) is zero."""
    return t0 + (t1 - t0) * d0 / (d0 - d1)


def _peak(d: Array, k: int) -> float:
    """The largest overlap near sample k: the vertex of the parabola through samples
    k-1, k, k+1 (so the sampling adds an error of third order only)."""
    if 0 < k < len(d) - 1:
        y0, y1, y2 = d[k - 1], d[k], d[k + 1]
        curvature = y0 - 2.0 * y1 + y2
        if curvature < 0.0:
            return float(y1 - (y2 - y0) ** 2 / (8.0 * curvature))
    return float(d[k])


def measure_states(
    time: Array,
    x: Array,
    v: Array,
    omega: Array,
    radius: Array,
    walls: Walls,
    gravity: Array,
    xi_erosive: Array,
    xi_abrasive: Array,
    attrition: Array,
) -> ContactOutcome:
    """The outcome of a run of one or two particles, from every step's state: ``time``
    (S,) s, ``x`` m, ``v`` m/s, ``omega`` rad/s (S, N, 3), ``radius`` (S, N) m; full-step
    velocities; ``gravity`` (3,) m/s^2; the wear (N,) at the end of the run.

    The first contact is the earliest of the pair and the particle-wall contacts. Its
    start and end times are where the overlap, linear between the two steps around
    the change, is zero (second order in the step). The velocities before and after
    are the free-flight states of the last step before the contact and of the first
    step after it, carried to those times under gravity (exact in free flight)."""
    n = x.shape[1]
    if n not in (1, 2):
        raise ValueError(f"measure needs a scene of one or two particles, not {n}")
    contacts = []
    for i, partner, d in _contact_overlaps(x, radius, walls):
        touching = np.flatnonzero(d > 0.0)
        if len(touching):
            contacts.append((int(touching[0]), i, partner, d))
    if not contacts:
        raise ValueError("the run has no contact to measure")
    a, i, partner, d = min(contacts, key=lambda c: c[0])
    out = np.flatnonzero(d[a:] <= 0.0)
    b = a + int(out[0]) if len(out) else None

    def state_at(s: int, t: float) -> tuple[float, Array]:
        tau = t - time[s]
        xs = x[s] + v[s] * tau + 0.5 * gravity * tau * tau
        return _contact_velocities(i, partner, xs, v[s] + gravity * tau, omega[s], radius[s], walls)

    t_start = float(time[0]) if a == 0 else _crossing(time[a - 1], time[a], d[a - 1], d[a])
    vn0, vt0 = state_at(max(a - 1, 0), t_start)
    nan = float("nan")
    duration = restitution = tangential = nan
    if b is not None:
        t_end = _crossing(time[b - 1], time[b], d[b - 1], d[b])
        duration = t_end - t_start
        vn1, vt1 = state_at(b, t_end)
        restitution = -vn1 / vn0 if vn0 != 0.0 else nan
        speed0 = float(np.linalg.norm(vt0))
        # no tangential velocity to speak of before: the ratio means nothing
        if speed0 > 1e-12 * max(abs(vn0), 1e-300):
            tangential = float(vt1 @ vt0) / (speed0 * speed0)
    stretch = d[a:b]
    return ContactOutcome(
        velocity=v[-1].copy(),
        omega=omega[-1].copy(),
        restitution=restitution,
        tangential_restitution=tangential,
        contact_duration=duration,
        max_overlap=_peak(d, a + int(np.argmax(stretch))),
        xi_erosive=xi_erosive,
        xi_abrasive=xi_abrasive,
        attrition=attrition,
    )


def measure(result: Result) -> ContactOutcome:
    """The outcome of a fixed-step reference run of a two-body scene, run with
    ``trace=True`` (every step's state is needed for the contact's start and end)."""
    traj = result.trajectory
    if traj is None:
        raise ValueError("measure needs a run with trace=True (every step's state)")
    s = result.scene
    walls = Walls(s.walls.axis, s.walls.offset, s.walls.velocity)
    return measure_states(
        traj.step.astype(np.float64) * s.dt,
        traj.x,
        traj.v,
        traj.omega,
        traj.radius,
        walls,
        s.gravity,
        result.erosive.copy(),
        result.abrasive.copy(),
        result.attrition.copy(),
    )
