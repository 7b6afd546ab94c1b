"""One contact's right-hand side and event quantities, on Python floats: the
continuous limit of the fixed-step contact. Units: SI.

Mechanics: the laws have their homes elsewhere and are taken from there. The case's
normal model (refmodel.contact.registry) gives its coefficients at unit overlap, and its
declared scaling (``scale``, ``size_scale``, ``Scaling``: Hertz k_n, k_t ~ sqrt(delta),
the damping ~ delta^(1/4); Hooke constant) takes them to the overlap, R* and m* of the
moment; the touch tests, the lever arm R - delta/2 and the contact-point velocity
``vtr = vt - (cri w_i + crj w_j) x en`` are refmodel.contact.kinematics'; abrasion is
refmodel.wear's; mass and size following the attrition are refmodel.wear.accounting's.
Where this module needs a law on Python floats (its right-hand side is evaluated some
10^5 times a solve), the law's home keeps a float form beside the array form, and
tests/refmodel/contact/test_law_forms.py holds the two equal on random states (1e-14). The
tangential model must declare a continuous limit (``continuous``): this module implements the
history model's.

The history model in the limit dt -> 0
--------------------------------------
Per step the fixed-step code does ``s <- P'(s + vtr dt)`` (P' projects on the new
tangent plane), then, if k_t |s| > mu |F_n|, rescales s to length c = mu |F_n| / k_t.
Its force is ``-k_t s - gamma_t vtr`` while sticking and ``-mu |F_n| s/|s|`` while
sliding.

Stick. With s perpendicular to en before the step, ``s.en' = s.(d en/dt) dt`` to
first order, so the projection removes that part and
``ds/dt = vtr - (s . d en/dt) en`` (vtr is already tangential). For a wall en is
constant; for a pair ``d en/dt = vt / |x_i - x_j|``.

Slip. Write s = c e with |e| = 1. The trial ``c e + vtr dt`` normalised has direction
``e + (vtr - (vtr.e) e) dt / c - (e . d en/dt) dt en``, and its length is reset to the
new c, so
``ds/dt = (dc/dt) e + vtr - (vtr.e) e - (s . d en/dt) en``. The step keeps sliding
while the trial exceeds the new cap: ``k_t(t+dt)(c + (vtr.e) dt) > mu|F_n(t+dt)|``,
i.e. ``vtr.e > dc/dt`` in the limit. So the contact slides while ``vtr.e - dc/dt > 0``
(event to stick when it falls to 0, where s is set to exactly c e) and sticks while
``k_t|s| < mu|F_n|`` (event to slide when they meet). dc/dt needs dF_n/dt, which
needs the normal acceleration; the tangential force is perpendicular to en, so it
does not enter and there is no algebraic loop. At the instant a contact starts
(s = 0, delta = 0) both sides of the stick test vanish; the limit decides: with
damping mu|F_n|/k_t grows like delta^(-1/4), so the contact sticks; without,
c = mu (k_n/k_t) delta and it slides iff |vtr| > mu (k_n/k_t) |v_n|. Where F_n
changes sign the cap is 0: s is 0 and its direction becomes that of vtr, as the
trial step ``0 + vtr dt`` has it.

Numerics. Positions are held as displacements from the contact start and the overlap
is formed without cancellation. The switching quantities carry a relative hysteresis
of 1e-11 (right after a switch both sit at 0 with zero slope, and rounding would
switch back), and |F_n| is taken on the side of 0 that the last F_n event left it on.
Without these the sequence of stick and slip, and so the rebound, changed with the
tolerance.

Abrasion. The request ``alpha_a |F_n| |vtr|`` per unit time is an extra ODE state
(ds = |vtr| dt, the quantity the fixed-step code uses, sliding or sticking), zero
while |F_n| < F_n,min under useForceLimit; both particles of a pair request the same.
It is granted after each segment (refmodel.integrate.converged.contact).

Mass and size change in the limit dt -> 0
------------------------------------------
The stepper sets, at the end of each step, ``m = m0 (1 - a)`` (changeParticleMass) and
``r = r0 (1 - a)^(1/3)`` (changeParticleSize) from the attrition a granted so far, and
leaves v and w as they are: the lost mass leaves with the particle's velocity (no
thrust term) and the spin is kept (not the angular momentum). The next step's
forces and kicks use the new values everywhere: the overlap ``r_i + r_j - |x_i - x_j|``
(wall: ``r_i - |gap|``), the lever arm ``r - delta/2``, R* and m* in k_n, k_t,
gamma_n, gamma_t, and ``dv/dt = F/m``, ``dw/dt = T/(0.4 m r^2)``. As dt -> 0 these are
functions of the attrition at time t, ``a(t) = a0 + min(A(t), room)``, with A the
abrasion request state of the segment, a0 the attrition at the segment's start and
room what the cap leaves (0 under the moisture gate). The coefficients at unit
overlap scale with the current R*, m* (Hertz: k ~ R*^(1/2), gamma ~ R*^(1/4) m*^(1/2);
Hooke: k ~ R*^(2/5) m*^(1/5), gamma ~ R*^(1/5) m*^(3/5)), and dc/dt of the slip test
gains the rates: ``delta' = r_i' + r_j' - v_n`` and ``d ln R*/dt``, ``d ln m*/dt``
from ``dr/da = -r / (3 (1 - a))``, ``dm/da = -m0`` times ``da/dt = dA/dt``. Where A
reaches a body's room the rates of m and r drop to 0 (a kink in the motion): a
terminal event (:meth:`ContactODE.cap_gap`). The radius change since the contact start
enters the overlap as ``r0 (a_c - a) / (x^2 + x z + z^2)`` (x, z the cube roots of
1 - a, 1 - a_c), free of cancellation.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from refmodel.case.scene import Scene
from refmodel.contact import kinematics
from refmodel.contact.kinematics import INERTIA, contact_velocity_floats, lever_arm
from refmodel.integrate.converged.flight import Candidate, Flight
from refmodel.wear.accounting import mass_after, radius_change
from refmodel.wear.laws import abrasion_float

Array = NDArray[np.float64]
#: What ContactODE.eval returns.
_Eval = tuple[list[float], float, float, float, float, float, float]
STICK, SLIP = 0, 1
#: Relative margin of the stick/slip switches (see ContactODE.eval).
HYSTERESIS = 1e-11


class ContactODE:
    """The continuous contact between ``cand``'s bodies: the right-hand side and the
    event quantities, on Python floats.

    State: particle i's x, v, w (9), particle j's (9, pairs only), the shear s (3),
    the abrasion request A (1) of this segment. Positions are held as displacements
    from the contact start (``origin``), and the overlap is computed from them without
    cancellation, so that it keeps its digits while it is tiny."""

    def __init__(
        self,
        scene: Scene,
        cand: Candidate,
        *,
        abrasion: bool,
        use_force_limit: bool,
        mass_change: bool = False,
        size_change: bool = False,
        attrition: tuple[float, float] = (0.0, 0.0),
        room: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        p, t, w = scene.particles, scene.tables, scene.walls
        case = scene.case
        i = cand.i
        self.pair = not cand.is_wall
        ti = int(p.type[i])
        tj = int(p.type[cand.j]) if self.pair else int(w.type[cand.wall])
        self.ri, self.mi = float(p.radius[i]), float(p.mass[i])
        self.ii = INERTIA * self.mi * self.ri * self.ri
        if self.pair:
            self.rj, self.mj = float(p.radius[cand.j]), float(p.mass[cand.j])
            self.ij = INERTIA * self.mj * self.rj * self.rj
            reff = self.ri * self.rj / (self.ri + self.rj)
            meff = self.mi * self.mj / (self.mi + self.mj)
        else:
            self.rj = self.mj = self.ij = 0.0
            reff, meff = self.ri, self.mi
            self.axis = int(w.axis[cand.wall])
            self.offset = float(w.offset[cand.wall])
            self.vwall = [float(c) for c in w.velocity[cand.wall]]
        self.radsum = self.ri + self.rj
        self.meff = meff
        # the normal law's coefficients at unit overlap; the model's scaling takes them to
        # the overlap, R* and m* of the moment (refmodel.contact.base.Scaling)
        self.model = case.contact.normal_model
        self.scaling = self.model.scaling
        coefficients = self.model.coefficients(t, slice(ti, ti + 1), tj)
        c = self.model.force(
            np.array([1.0]), np.array([0.0]), np.array([reff]), np.array([meff]), **coefficients
        )
        self.kn1, self.kt1 = float(c.kn[0]), float(c.kt[0])
        self.gn1, self.gt1 = float(c.gamman[0]), float(c.gammat[0])
        self.mu = float(t.friction[ti, tj])
        self.a_a = float(t.abrasive_severity[ti, tj]) if abrasion else 0.0
        self.a_e = float(t.erosive_severity[ti, tj])
        self.u0 = float(t.velocity_limit[ti, tj])
        #: F_n,min of useForceLimit on (N), None with it off
        self.force_limit = float(t.force_limit[ti, tj]) if use_force_limit else None
        self.g = [float(c) for c in scene.gravity]
        # mass and size follow the attrition a(A) = a0 + min(A, room) inside the contact
        self.mass_change, self.size_change = mass_change, size_change
        self.changes = (mass_change or size_change) and self.a_a > 0.0
        j = cand.j if self.pair else i
        self.m0 = (float(p.mass0[i]), float(p.mass0[j]))
        self.rad0 = (float(p.radius0[i]), float(p.radius0[j]))
        self.reff_c = reff
        #: the attrition at the contact start (the radii ri, rj are of it) and its cube
        #: roots of 1 - a
        self.a_c = attrition
        self.cb_c = ((1.0 - attrition[0]) ** (1 / 3), (1.0 - attrition[1]) ** (1 / 3))
        self.a0, self.room = attrition, room
        self.mode = STICK
        self.fn_side = 1.0  # F_n > 0 from the start of a contact; -1 after it turns
        self.n = 22 if self.pair else 13
        # set by state(): where the displacements start, and the geometry there
        self.origin_i = self.origin_j = np.zeros(3)
        self.d0 = [0.0, 0.0, 0.0]
        self.r0 = self.delta0 = 0.0
        self.side = 1.0
        self.s_at = 18 if self.pair else 9
        #: the last evaluation, keyed on (y, mode, fn_side): solve_ivp evaluates the
        #: events at the state it has just evaluated the derivative at. Cleared where
        #: what eval reads besides these changes (state, rebase).
        self._memo: tuple[tuple[bytes, int, float], _Eval] | None = None

    def eval(self, y: Array) -> _Eval:
        """(dy/dt, delta, v_n, F_n, k_t|s| - mu|F_n|, vtr.e - dc/dt, c) at state y."""
        key = (y.tobytes(), self.mode, self.fn_side)
        memo = self._memo
        if memo is not None and memo[0] == key:
            return memo[1]
        out = self._eval(y)
        self._memo = (key, out)
        return out

    def _eval(self, y: Array) -> _Eval:
        Y = y.tolist()
        xi0, xi1, xi2, vi0, vi1, vi2, wi0, wi1, wi2 = Y[0:9]
        kn1, kt1, gn1, gt1 = self.kn1, self.kt1, self.gn1, self.gt1
        if self.changes:
            # radii (as changes since the contact start), masses, and their rates per
            # unit abrasion request A
            shrink_i, mi, dri, dmi = self._body(0, Y[-1])
            ri = self.ri + shrink_i
            if self.pair:
                shrink_j, mj, drj, dmj = self._body(1, Y[-1])
                rj = self.rj + shrink_j
                reff, meff = ri * rj / (ri + rj), mi * mj / (mi + mj)
                # d ln(reff)/dA, d ln(meff)/dA
                l_r = dri / ri + drj / rj - (dri + drj) / (ri + rj)
                l_m = dmi / mi + dmj / mj - (dmi + dmj) / (mi + mj)
            else:
                shrink_j, mj, drj, rj = 0.0, 0.0, 0.0, 0.0
                reff, meff, l_r, l_m = ri, mi, dri / ri, dmi / mi
            kf, gf = self.model.size_scale(reff / self.reff_c, meff / self.meff)
            kn1, kt1, gn1, gt1 = kn1 * kf, kt1 * kf, gn1 * gf, gt1 * gf
            ii, ij = INERTIA * mi * ri * ri, INERTIA * mj * rj * rj
            shrink = shrink_i + shrink_j
        else:
            ri, rj, mi, mj, ii, ij = self.ri, self.rj, self.mi, self.mj, self.ii, self.ij
            shrink = 0.0
        if self.pair:
            xj0, xj1, xj2, vj0, vj1, vj2, wj0, wj1, wj2, s0, s1, s2 = Y[9:21]
            q0, q1, q2 = xi0 - xj0, xi1 - xj1, xi2 - xj2  # change of x_i - x_j
            D0, D1, D2 = self.d0
            d0, d1, d2 = D0 + q0, D1 + q1, D2 + q2
            r = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            e0, e1, e2 = d0 / r, d1 / r, d2 / r
            # radsum - r = delta0 - (r^2 - r0^2) / (r + r0), without cancellation
            grow = 2.0 * (D0 * q0 + D1 * q1 + D2 * q2) + q0 * q0 + q1 * q1 + q2 * q2
            delta = self.delta0 - grow / (r + self.r0) + shrink
            cri, crj = lever_arm(ri, delta), lever_arm(rj, delta)
            u0, u1, u2 = vi0 - vj0, vi1 - vj1, vi2 - vj2
            l0, l1, l2 = cri * wi0 + crj * wj0, cri * wi1 + crj * wj1, cri * wi2 + crj * wj2
        else:
            s0, s1, s2 = Y[9:12]
            side = self.side
            en = [0.0, 0.0, 0.0]
            en[self.axis] = side
            e0, e1, e2 = en
            delta = self.delta0 - side * Y[self.axis] + shrink
            r = ri - delta
            cri, crj = lever_arm(ri, delta), 0.0
            vw = self.vwall
            u0, u1, u2 = vi0 - vw[0], vi1 - vw[1], vi2 - vw[2]
            l0, l1, l2 = cri * wi0, cri * wi1, cri * wi2
        # vtr = vt - (cri w_i + crj w_j) x en
        vn, vt0, vt1, vt2, vr0, vr1, vr2 = contact_velocity_floats(
            e0, e1, e2, u0, u1, u2, l0, l1, l2
        )
        dp = delta if delta > 0.0 else 0.0
        sk, sg = self.model.scale(dp)
        kn, kt, gn, gt = kn1 * sk, kt1 * sk, gn1 * sg, gt1 * sg
        # the spring-dashpot form of both LIGGGHTS laws, Fn = kn delta - gamman vn
        fn = kn * dp - gn * vn
        # |F_n| on the side of 0 that F_n is on in this segment: at the event where it
        # changes sign it may sit a rounding on the old side
        side = self.fn_side
        afn = fn * side if fn * side > 0.0 else 0.0
        cap = self.mu * afn
        smag = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
        vrm = math.sqrt(vr0 * vr0 + vr1 * vr1 + vr2 * vr2)
        if smag > 0.0:
            h0, h1, h2 = s0 / smag, s1 / smag, s2 / smag
        elif vrm > 0.0:  # s = 0: it grows along vtr (the trial step 0 + vtr dt)
            h0, h1, h2 = vr0 / vrm, vr1 / vrm, vr2 / vrm
        else:
            h0 = h1 = h2 = 0.0
        slip = self.mode == SLIP
        if slip:
            ft0, ft1, ft2 = -cap * h0, -cap * h1, -cap * h2
        else:
            ft0 = -kt * s0 - gt * vr0
            ft1 = -kt * s1 - gt * vr1
            ft2 = -kt * s2 - gt * vr2
        f0, f1, f2 = fn * e0 + ft0, fn * e1 + ft1, fn * e2 + ft2
        # torque on i: -cri en x Ft; on j: -crj en x Ft
        x0, x1, x2 = e1 * ft2 - e2 * ft1, e2 * ft0 - e0 * ft2, e0 * ft1 - e1 * ft0
        g0, g1, g2 = self.g
        ai0, ai1, ai2 = f0 / mi + g0, f1 / mi + g1, f2 / mi + g2
        bi = -cri / ii
        dy = [vi0, vi1, vi2, ai0, ai1, ai2, bi * x0, bi * x1, bi * x2]
        if self.pair:
            aj0, aj1, aj2 = -f0 / mj + g0, -f1 / mj + g1, -f2 / mj + g2
            bj = -crj / ij
            dy += [vj0, vj1, vj2, aj0, aj1, aj2, bj * x0, bj * x1, bj * x2]
            # d en/dt = vt / r; d vn/dt = a_rel . en + vr . d en/dt
            an = (ai0 - aj0) * e0 + (ai1 - aj1) * e1 + (ai2 - aj2) * e2
            an += (vt0 * vt0 + vt1 * vt1 + vt2 * vt2) / r
            sen = (s0 * vt0 + s1 * vt1 + s2 * vt2) / r
        else:
            an = ai0 * e0 + ai1 * e1 + ai2 * e2
            sen = 0.0
        # dA/dt: abrasion per unit time, the law at a sliding distance of |vtr| a second
        rate = abrasion_float(afn, vrm, self.a_a, self.force_limit)
        # dc/dt of the cap c = mu |F_n| / k_t (delta' = -v_n), from the law's scaling:
        # k ~ delta^a R*^kr m*^km, gamma ~ delta^b R*^gr m*^gm
        sc = self.scaling
        if dp > 0.0 and kt > 0.0 and self.changes:
            # and with mass and size change: delta' = r_i' + r_j' - v_n, and the
            # coefficients change at d ln(R*)/dt = l_r A', d ln(m*)/dt = l_m A'
            ddel = (dri + drj) * rate - vn
            rho_r, rho_m = l_r * rate, l_m * rate
            # d ln(k_n)/dt (also of k_t) and d ln(gamma_n)/dt
            dkn = sc.k_reff * rho_r + sc.k_meff * rho_m + sc.k_overlap * ddel / dp
            dgn = sc.g_reff * rho_r + sc.g_meff * rho_m + sc.g_overlap * ddel / dp
            dfn = kn * dp * dkn + kn * ddel - gn * dgn * vn - gn * an
            cdot = self.mu * (side * dfn - afn * dkn) / kt
        elif dp > 0.0 and kt > 0.0:
            dfn = -(1.0 + sc.k_overlap) * kn * vn + sc.g_overlap * gn * vn * vn / dp - gn * an
            dkt = -sc.k_overlap * kt * vn / dp
            cdot = self.mu * (side * dfn - afn * dkt / kt) / kt
        else:
            cdot = 0.0
        along = vr0 * h0 + vr1 * h1 + vr2 * h2
        if slip:
            dy += [
                cdot * h0 + vr0 - along * h0 - sen * e0,
                cdot * h1 + vr1 - along * h1 - sen * e1,
                cdot * h2 + vr2 - along * h2 - sen * e2,
            ]
        else:
            dy += [vr0 - sen * e0, vr1 - sen * e1, vr2 - sen * e2]
        dy.append(rate)
        c = cap / kt if kt > 0.0 else 0.0
        # The switching quantities carry a hysteresis of HYSTERESIS of their scale: right
        # after a switch both sit at 0 with zero slope, and round-off would switch back.
        over = kt * smag - cap * (1.0 + HYSTERESIS)
        return dy, delta, vn, fn, over, along - cdot + HYSTERESIS * (vrm + abs(cdot)), c

    def _body(self, k: int, request: float) -> tuple[float, float, float, float]:
        """Body ``k`` (0: i, 1: j) at abrasion request ``request`` of this segment:
        (radius change since the contact start (m), mass (kg), dr/dA, dm/dA)."""
        room = self.room[k]
        growing = request < room
        a = self.a0[k] + (request if growing else room)
        shrink, m, dr, dm = 0.0, self.mj if k else self.mi, 0.0, 0.0
        if self.size_change:
            shrink, rate = radius_change(self.rad0[k], self.a_c[k], a, self.cb_c[k])
            if growing:
                dr = rate
        if self.mass_change:
            m = mass_after(self.m0[k], a)
            if growing:
                dm = -self.m0[k]
        return shrink, m, dr, dm

    def rebase(self, attrition: tuple[float, float], room: tuple[float, float]) -> None:
        """The attrition and the room under the cap at a segment's start (the request
        restarts from 0 there)."""
        self.a0, self.room = attrition, room
        self._memo = None

    def cap_gap(self, y: Array) -> float:
        """Request (volume fraction) beyond the nearest cap of the bodies; the mass and
        size stop changing there (-1 when no body has room left)."""
        rooms = [r for r in self.room[: 2 if self.pair else 1] if r > 0.0]
        return float(y[-1]) - min(rooms) if rooms else -1.0

    def radii(self, y: Array) -> tuple[float, float]:
        """Current radii (m) of i and j (0 for a wall) at state y."""
        if not self.changes:
            return self.ri, self.rj
        ri = self.ri + self._body(0, float(y[-1]))[0]
        rj = self.rj + self._body(1, float(y[-1]))[0] if self.pair else 0.0
        return ri, rj

    def rhs(self, t: float, y: Array) -> list[float]:
        return self.eval(y)[0]

    def quantity(self, y: Array, k: int) -> float:
        """Item ``k`` (1..6) of :meth:`eval`."""
        value = self.eval(y)[k]
        assert isinstance(value, float)
        return value

    # -- pieces of the state -----------------------------------------------------------

    def state(self, flight: Flight, cand: Candidate) -> Array:
        """The state at the contact start; sets the origin of the displacements."""
        self._memo = None
        zero = np.zeros(3)
        self.origin_i = flight.x[cand.i].copy()
        parts = [zero, flight.v[cand.i], flight.w[cand.i]]
        if self.pair:
            self.origin_j = flight.x[cand.j].copy()
            parts += [zero, flight.v[cand.j], flight.w[cand.j]]
            d = self.origin_i - self.origin_j
            self.d0 = [float(c) for c in d]
            self.r0 = float(np.sqrt(d @ d))
            self.delta0 = self.radsum - self.r0
        else:
            dist = float(self.origin_i[self.axis]) - self.offset
            self.side = 1.0 if dist >= 0.0 else -1.0
            self.delta0 = self.ri - abs(dist)
        return np.concatenate([*parts, np.zeros(4)])

    def positions(self, y: Array) -> tuple[Array, Array | None]:
        """Positions (m) of i and j (None for a wall) at state y."""
        xi = self.origin_i + y[0:3]
        return xi, (self.origin_j + y[9:12]) if self.pair else None

    def store(self, y: Array, flight: Flight, cand: Candidate) -> None:
        xi, xj = self.positions(y)
        flight.x[cand.i], flight.v[cand.i], flight.w[cand.i] = xi, y[3:6], y[6:9]
        if xj is not None:
            flight.x[cand.j], flight.v[cand.j], flight.w[cand.j] = xj, y[12:15], y[15:18]

    def vtr(self, y: Array) -> Array:
        """The contact point's tangential relative velocity (m/s) at state y."""
        delta = self.eval(y)[1]
        xi, xj = self.positions(y)
        if xj is not None:
            d = xi - xj
            en = d / np.linalg.norm(d)
            u = y[3:6] - y[12:15]
            ri, rj = self.radii(y)
            lever = lever_arm(ri, delta) * y[6:9] + lever_arm(rj, delta) * y[15:18]
        else:
            en = np.zeros(3)
            en[self.axis] = self.side
            u = y[3:6] - np.asarray(self.vwall)
            lever = lever_arm(self.radii(y)[0], delta) * y[6:9]
        return kinematics.contact_point_velocity(en, u, lever)[1]

    def start_mode(self, y: Array, *, from_flight: bool) -> int:
        """Stick or slip at the start of a contact (s = 0)."""
        _, delta, vn, fn, _, _, _ = self.eval(y)
        if not from_flight and delta > 0.0 and fn != 0.0:
            return STICK  # s = 0 is within any positive cap
        if self.gn1 != 0.0:
            return STICK  # damped: the cap over k_t grows without bound as delta -> 0
        # elastic: c = mu (k_n/k_t) delta grows at mu (k_n/k_t) |v_n|
        cdot0 = self.mu * self.kn1 / self.kt1 * max(-vn, 0.0)
        return SLIP if float(np.linalg.norm(self.vtr(y))) > cdot0 else STICK

    def decide(self, y: Array, *, zero_cap: bool) -> int:
        """Stick or slip where the state itself decides: under the cap, stick; at it,
        slide while vtr.e > dc/dt. With ``zero_cap`` (F_n = 0 and s = 0: both sides of
        the stick test vanish) only the second test decides."""
        keep = self.mode
        self.mode = SLIP  # dc/dt and e do not depend on the mode; the force does
        _, _, _, _, over, h, _ = self.eval(y)
        self.mode = keep
        if over < 0.0 and not zero_cap:
            return STICK
        return SLIP if h > 0.0 else STICK
