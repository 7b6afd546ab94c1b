"""What the accuracy sweep measures of a two-body scene (one particle and a wall, or
two particles), by any integration mode: the converged solution and every fixed step.

First-contact quantities cover the scene's first contact, from its start to its end;
the state and the wear are taken at the end of the run (the same end time for every
time step of a sweep). Units: SI.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from refmodel.contact import kinematics
from refmodel.integrate.neighbors import blocks
from refmodel.integrate.results import Result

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
        return _vertex(d[k - 1], d[k], d[k + 1])
    return float(d[k])


def _vertex(y0: float, y1: float, y2: float) -> float:
    """The top of the parabola through three equally spaced samples, y1 the largest
    (y1 itself where they do not bend down)."""
    curvature = y0 - 2.0 * y1 + y2
    if curvature < 0.0:
        return float(y1 - (y2 - y0) ** 2 / (8.0 * curvature))
    return float(y1)


def _carried(x: Array, v: Array, gravity: Array, tau: float) -> tuple[Array, Array]:
    """Positions and velocities (N, 3) carried ``tau`` s on in free flight under gravity."""
    return x + v * tau + 0.5 * gravity * tau * tau, v + gravity * tau


def _tangential_ratio(vn0: float, vt0: Array, vt1: Array) -> float:
    """v_t(after) . v_t(before) / |v_t(before)|^2; nan without a tangential velocity
    to speak of before."""
    speed0 = float(np.linalg.norm(vt0))
    if speed0 > 1e-12 * max(abs(vn0), 1e-300):
        return float(vt1 @ vt0) / (speed0 * speed0)
    return float("nan")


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
        xs, vs = _carried(x[s], v[s], gravity, t - time[s])
        return _contact_velocities(i, partner, xs, vs, omega[s], radius[s], walls)

    t_start = float(time[0]) if a == 0 else _crossing(time[a - 1], time[a], d[a - 1], d[a])
    vn0, vt0 = state_at(max(a - 1, 0), t_start)
    nan = float("nan")
    duration = restitution = tangential = nan
    if b is not None:
        t_end = _crossing(time[b - 1], time[b], d[b - 1], d[b])
        duration = t_end - t_start
        vn1, vt1 = state_at(b, t_end)
        restitution = -vn1 / vn0 if vn0 != 0.0 else nan
        tangential = _tangential_ratio(vn0, vt0, vt1)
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


# -- measuring an ensemble as it runs -----------------------------------------------------


class FirstContactMeter:
    """:func:`measure_states` of every member of an ensemble, step by step, without
    keeping every step's state: the same contacts in the same order, the same crossings,
    velocities and peak, on the same numbers, so each member's outcome equals that of
    its run alone bit for bit (tests/refmodel/integrate/test_ensemble.py).

    ``member`` (N,) and ``wall_member`` (W,): each particle's and wall's member
    (non-decreasing); ``walls``: all walls; ``dt`` s; ``gravity`` (3,) m/s^2. Call
    :meth:`observe` after the set-up (step 0) and after every step."""

    def __init__(
        self,
        member: NDArray[np.intp],
        wall_member: NDArray[np.intp],
        walls: Walls,
        dt: float,
        gravity: Array,
    ) -> None:
        n_members = int(member.max()) + 1 if len(member) else 0
        self.first, count = blocks(member, n_members)
        if np.any((count < 1) | (count > 2)):
            raise ValueError("every member of an ensemble has one or two particles")
        self.count = count
        self.wall_first, wall_count = blocks(wall_member, n_members)
        self.wall_count = wall_count
        self.walls, self.dt, self.gravity = walls, dt, gravity
        # the possible contacts of each member in measure_states' order: its pair, then
        # every particle with every wall; (member, i, j or -1, wall or -1, partner code)
        rows: list[tuple[int, int, int, int, int]] = []
        for m in range(n_members):  # once, at the start
            f, n = int(self.first[m]), int(count[m])
            if n == 2:
                rows.append((m, f, f + 1, -1, 1))
            for i in range(n):
                for k in range(int(wall_count[m])):
                    rows.append((m, f + i, -1, int(self.wall_first[m]) + k, -1 - k))
        table = np.array(rows, dtype=np.intp).reshape(-1, 5)
        self.c_member, self.c_i, self.c_j, self.c_wall, self.c_partner = table.T
        self.pair_rows = np.flatnonzero(self.c_j >= 0)
        self.wall_rows = np.flatnonzero(self.c_j < 0)
        self.wall_axis = walls.axis[self.c_wall[self.wall_rows]]
        self.wall_offset = walls.offset[self.c_wall[self.wall_rows]]
        # per member: 0 before its first contact, 1 in it, 2 after it
        self.phase = np.zeros(n_members, dtype=np.int8)
        self.contact = np.full(n_members, -1, dtype=np.intp)  # the first contact's row
        self.t_start = np.zeros(n_members)
        self.vn0 = np.zeros(n_members)
        self.vt0 = np.zeros((n_members, 3))
        self.best = np.zeros(n_members)  # the largest overlap so far, at step k
        self.k = np.zeros(n_members, dtype=np.int64)
        self.y0 = np.zeros(n_members)  # the overlaps at k - 1 and k + 1
        self.y2 = np.zeros(n_members)
        self.has_y2 = np.zeros(n_members, dtype=bool)
        #: members whose first contact ended: (duration s, restitution, tangential one)
        self.ended: dict[int, tuple[float, float, float]] = {}
        self.prev: tuple[Array, Array, Array, Array, Array] | None = None  # x v w r d

    def _overlaps(self, x: Array, radius: Array) -> Array:
        """Every possible contact's overlap (m), as _contact_overlaps computes it."""
        d = np.empty(len(self.c_member))
        i, j = self.c_i[self.pair_rows], self.c_j[self.pair_rows]
        delta = x[i] - x[j]
        distance = np.sqrt(np.einsum("sk,sk->s", delta, delta))
        d[self.pair_rows] = kinematics.pair_overlap(distance, radius[i] + radius[j])
        iw = self.c_i[self.wall_rows]
        gap = kinematics.wall_gap(x[iw, self.wall_axis], self.wall_offset, radius[iw])
        d[self.wall_rows] = -gap
        return d

    def _member_walls(self, m: int) -> Walls:
        w, f, n = self.walls, int(self.wall_first[m]), int(self.wall_count[m])
        return Walls(w.axis[f : f + n], w.offset[f : f + n], w.velocity[f : f + n])

    def _velocities(
        self, m: int, row: int, state: tuple[Array, Array, Array, Array], tau: float
    ) -> tuple[float, Array]:
        """measure_states' state_at for member m's contact ``row``, from ``state``."""
        f, n = int(self.first[m]), int(self.count[m])
        x, v, omega, radius = (a[f : f + n] for a in state)
        xs, vs = _carried(x, v, self.gravity, tau)
        i = int(self.c_i[row]) - f
        return _contact_velocities(
            i, int(self.c_partner[row]), xs, vs, omega, radius, self._member_walls(m)
        )

    def observe(self, step: int, x: Array, v: Array, omega: Array, radius: Array) -> None:
        """Take the state after ``step`` (x, v, omega (N, 3), radius (N,))."""
        d = self._overlaps(x, radius)
        time = float(np.float64(step) * self.dt)
        state = (x, v, omega, radius)
        prev = self.prev
        # a peak's right-hand neighbour is this step's overlap, contact or not
        fill = np.flatnonzero((self.phase > 0) & ~self.has_y2 & (self.k == step - 1))
        self.y2[fill] = d[self.contact[fill]]
        self.has_y2[fill] = True
        active = np.flatnonzero(self.phase == 1)
        if len(active):
            dc = d[self.contact[active]]
            for m in active[dc <= 0.0]:  # contacts that end now: a few a run
                self._end(int(m), step, time, d, state)
            higher = active[dc > np.where(dc > 0.0, self.best[active], np.inf)]
            if len(higher):
                assert prev is not None
                self.best[higher] = d[self.contact[higher]]
                self.k[higher] = step
                self.y0[higher] = prev[4][self.contact[higher]]
                self.has_y2[higher] = False
        fresh = np.flatnonzero((d > 0.0) & (self.phase[self.c_member] == 0))
        if len(fresh):
            members, first_row = np.unique(self.c_member[fresh], return_index=True)
            for m, row in zip(members, fresh[first_row], strict=True):  # once a member
                self._begin(int(m), int(row), step, time, d, state)
        self.prev = (x.copy(), v.copy(), omega.copy(), radius.copy(), d)

    def _begin(
        self,
        m: int,
        row: int,
        step: int,
        time: float,
        d: Array,
        state: tuple[Array, Array, Array, Array],
    ) -> None:
        prev = self.prev
        t_start, at, t_at = time, state, time
        if step > 0 and prev is not None:
            t_prev = float(np.float64(step - 1) * self.dt)
            t_start = _crossing(t_prev, time, prev[4][row], d[row])
            at, t_at = prev[:4], t_prev
        self.vn0[m], self.vt0[m] = self._velocities(m, row, at, t_start - t_at)
        self.phase[m], self.contact[m] = 1, row
        self.t_start[m] = t_start
        self.best[m], self.k[m] = d[row], step
        self.y0[m] = 0.0 if prev is None else prev[4][row]
        self.has_y2[m] = False

    def _end(
        self,
        m: int,
        step: int,
        time: float,
        d: Array,
        state: tuple[Array, Array, Array, Array],
    ) -> None:
        assert self.prev is not None
        row = int(self.contact[m])
        t_prev = float(np.float64(step - 1) * self.dt)
        t_end = _crossing(t_prev, time, self.prev[4][row], d[row])
        vn1, vt1 = self._velocities(m, row, state, t_end - time)
        vn0 = float(self.vn0[m])
        restitution = -vn1 / vn0 if vn0 != 0.0 else float("nan")
        tangential = _tangential_ratio(vn0, self.vt0[m], vt1)
        self.ended[m] = (float(t_end - self.t_start[m]), restitution, tangential)
        self.phase[m] = 2

    def outcome(
        self,
        m: int,
        v: Array,
        omega: Array,
        erosive: Array,
        abrasive: Array,
        attrition: Array,
    ) -> ContactOutcome:
        """Member m's outcome at the end of the run: ``v``, ``omega`` (N, 3) and the wear
        (N,) of the whole ensemble; ValueError if it had no contact (as measure)."""
        if self.phase[m] == 0:
            raise ValueError("the run has no contact to measure")
        f, n = int(self.first[m]), int(self.count[m])
        nan = float("nan")
        duration, restitution, tangential = self.ended.get(m, (nan, nan, nan))
        k = int(self.k[m])
        peak = (
            _vertex(self.y0[m], self.best[m], self.y2[m])
            if 0 < k and self.has_y2[m]
            else float(self.best[m])
        )
        part = slice(f, f + n)
        return ContactOutcome(
            velocity=v[part].copy(),
            omega=omega[part].copy(),
            restitution=restitution,
            tangential_restitution=tangential,
            contact_duration=duration,
            max_overlap=peak,
            xi_erosive=erosive[part].copy(),
            xi_abrasive=abrasive[part].copy(),
            attrition=attrition[part].copy(),
        )
