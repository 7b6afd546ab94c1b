"""The high-accuracy ("converged") mode: the continuous model that the fixed-step code
discretises, solved to a tolerance for a two-body scene. Units: SI.

A two-body scene is one or two particles in which only one pair of bodies (particle
and plane wall, or particle and particle) ever touches; other walls may exist if they
are never touched. Contacts of that pair may repeat (a ball bouncing under gravity).

Free flight is exact: constant gravity gives a parabola and a constant spin, and
the next contact start is the first root of a quadratic (|gap| along a wall's axis,
or |x_i - x_j|^2 = (R_i + R_j)^2 for a pair, whose relative motion is linear),
polished by a Newton step. Each contact phase is integrated with
``scipy.integrate.solve_ivp`` with terminal events at contact end (overlap back to
0), at the stick/slip transitions of the history model, at sign changes of F_n
(|F_n| has a kink there) and at |F_n| = F_n,min under useForceLimit (the abrasion
integrand jumps there); a non-terminal event at v_n = 0 finds the largest overlap.

Mechanics: the laws have their homes elsewhere and are taken from there. The case's
normal model (refmodel.contact.registry) gives its coefficients at unit overlap, and its
declared scaling (``scale``, ``size_scale``, ``Scaling``: Hertz k_n, k_t ~ sqrt(delta),
the damping ~ delta^(1/4); Hooke constant) takes them to the overlap, R* and m* of the
moment; the touch tests, the lever arm R - delta/2 and the contact-point velocity
``vtr = vt - (cri w_i + crj w_j) x en`` are refmodel.contact.kinematics'; erosion and
abrasion are refmodel.wear's; the caps, the moisture gate, the compensated totals and
mass and size following the attrition are refmodel.accounting's. Where this module
needs a law on Python floats (its right-hand side is evaluated some 10^5 times a solve),
the law's home keeps a float form beside the array form, and tests/test_law_forms.py
holds the two equal on random states (1e-14). The tangential model must declare a
continuous limit (``continuous``): this module implements the history model's.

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

Numerics. At a contact's start the force grows as a fractional power of the overlap
(delta^(1/4) with damping), so its derivatives are unbounded there; the first 1 % of
an impact is integrated in sigma with t - t0 = sigma^4, in which those powers are
smooth. Positions are held as displacements from the contact start and the overlap
is formed without cancellation. The switching quantities carry a relative
hysteresis of 1e-11 (right after a switch both sit at 0 with zero slope, and
rounding would switch back), and |F_n| is taken on the side of 0 that the last F_n
event left it on. Without these the sequence of stick and slip, and so the
rebound, changed with the tolerance.

Wear. Erosion once per contact, at its start, with u the exact normal approach speed
(``refmodel.wear.erosion``, useVelocityLimit as there). Abrasion request
``alpha_a |F_n| |vtr|`` per unit time is an extra ODE state (ds = |vtr| dt, the
quantity the fixed-step code uses, sliding or sticking), zero while |F_n| < F_n,min
under useForceLimit; both particles of a pair request the same. Requests are granted
by ``refmodel.accounting.WearState`` (whole volume, attritionLimit, coating, species,
moisture gate; compensated sums) after each integration segment. The cap does not act
back on the motion, and min(request, room) of an integral is exact at any time, so
reaching the cap inside a contact needs no event.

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
terminal event. The radius change since the contact start enters the overlap as
``r0 (a_c - a) / (x^2 + x z + z^2)`` (x, z the cube roots of 1 - a, 1 - a_c), free of
cancellation.

Erosion at a contact's start makes m and r jump (erosion uses the current diameter,
as the stepper). If the jump of r opens the gap again, the contact has not started:
the bodies fly on at the same approach speed, touch again and erode again (the
stepper does the same once ``|v_n| dt`` is below the jump, docs/model.md R14), until
the cap stops the jumps; the first contact reported is the one that goes on.

Refused (:func:`refusal`): more than two particles or more than one pair of touching
bodies, a tangential model without a continuous limit here (``no_history``).
heating_tangential_history is accepted: it changes nothing
the outcome reports.

Outcome: the first contact's restitution ``-v_n(end)/v_n(start)`` and tangential
restitution ``(vtr(end) . vtr(start)) / |vtr(start)|^2`` (signed, along the incoming
direction); nan where the contact has no end before the end time or no incoming
value. A first contact still open at the end time has duration ``T - t_start``; a
scene without contact has duration 0 and max overlap 0.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from refmodel.case.errors import CaseError
from refmodel.case.model import Case
from refmodel.case.pipeline import compile_pipeline
from refmodel.case.scene import Scene, build_scene
from refmodel.contact import kinematics, registry
from refmodel.contact.dialect import LIGGGHTS
from refmodel.contact.kinematics import INERTIA, contact_velocity_floats, lever_arm
from refmodel.integrate.outcome import ContactOutcome
from refmodel.wear.accounting import WearState, follow_attrition, mass_after, radius_change
from refmodel.wear.laws import abrasion_float, erosion

Array = NDArray[np.float64]
#: What ContactODE.eval returns.
_Eval = tuple[list[float], float, float, float, float, float, float]
STICK, SLIP = 0, 1
#: Relative margin of the stick/slip switches (see ContactODE.eval).
HYSTERESIS = 1e-11
#: A guard against a scene that switches mode without end.
MAX_SEGMENTS = 200_000
#: A guard against erosion that shrinks a particle out of touch again and again.
MAX_RETOUCHES = 10_000
METHODS = ("DOP853", "Radau", "RK45", "LSODA", "BDF")


class UnsupportedCase(CaseError):
    """A case the converged mode does not solve; the message names the setting and why."""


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


@dataclass
class FirstContact:
    """What the outcome reports of the first contact (SI)."""

    t_start: float
    vn_start: float
    vtr_start: Array
    t_end: float = math.nan
    vn_end: float = math.nan
    vtr_end: Array | None = None
    max_overlap: float = 0.0


# -- refusal ----------------------------------------------------------------------------


def refusal(case: Case) -> str | None:
    """Why the converged mode does not solve ``case`` (the field and the reason), or None
    when it may (a third body touched during the run is found only by solving)."""
    n = len(case.bodies)
    if n > 2:
        return f"particles: the converged mode solves two-body scenes, this case has {n} particles"
    if case.contact.dialect_switches != LIGGGHTS:
        return (
            f"contact.dialect: the converged mode implements the continuous limit of the "
            f"liggghts dialect, not of '{case.contact.dialect}'"
        )
    model = case.contact.tangential_model
    if not model.continuous:
        solved = [name for name, m in registry.TANGENTIAL.items() if m.continuous]
        return (
            f"contact.tangential: the converged mode implements the continuous limit of "
            f"{' and '.join(repr(m) for m in solved)}, not of '{model.name}'"
        )
    return None


def _check_supported(case: Case) -> None:
    reason = refusal(case)
    if reason is not None:
        raise UnsupportedCase(f"{case.name}: {reason}")


# -- free flight ------------------------------------------------------------------------


def _first_root(a: float, b: float, c: float, ended: bool) -> float:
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

    def time_to_touch(self, scene: Scene, cand: Candidate, ended: bool) -> float:
        """s until ``cand`` touches in free flight from now (inf if never)."""
        p, w = scene.particles, scene.walls
        i = cand.i
        if cand.is_wall:
            axis, off = int(w.axis[cand.wall]), float(w.offset[cand.wall])
            x = float(self.x[i, axis])
            side = 1.0 if x - off >= 0.0 else -1.0
            return _first_root(
                0.5 * side * float(self.g[axis]),
                side * float(self.v[i, axis]),
                kinematics.wall_gap(x, off, float(p.radius[i])),
                ended,
            )
        dx = self.x[i] - self.x[cand.j]
        dv = self.v[i] - self.v[cand.j]
        dist = float(np.sqrt(dx @ dx))
        radsum = float(p.radius[i] + p.radius[cand.j])
        if ended:
            return math.inf  # the relative motion is a straight line: no return
        return _first_root(
            float(dv @ dv), 2.0 * float(dx @ dv), (dist - radsum) * (dist + radsum), False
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


# -- one contact ------------------------------------------------------------------------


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

    def start_mode(self, y: Array, from_flight: bool) -> int:
        """Stick or slip at the start of a contact (s = 0)."""
        _, delta, vn, fn, _, _, _ = self.eval(y)
        if not from_flight and delta > 0.0 and fn != 0.0:
            return STICK  # s = 0 is within any positive cap
        if self.gn1 != 0.0:
            return STICK  # damped: the cap over k_t grows without bound as delta -> 0
        # elastic: c = mu (k_n/k_t) delta grows at mu (k_n/k_t) |v_n|
        cdot0 = self.mu * self.kn1 / self.kt1 * max(-vn, 0.0)
        return SLIP if float(np.linalg.norm(self.vtr(y))) > cdot0 else STICK

    def decide(self, y: Array, zero_cap: bool) -> int:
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


class _Event:
    """An event quantity of ``ContactODE.eval`` (index ``k``, scaled by ``sign``),
    terminal or not; at t0 it may be told it is already past its zero, so a zero it
    starts on (it just fired, or the contact just began) does not fire again."""

    def __init__(
        self,
        name: str,
        fun: Callable[[float, Array], float],
        direction: float,
        terminal: bool = True,
    ) -> None:
        self.name = name
        self.fun = fun
        self.direction = direction
        self.terminal = terminal
        self.t0 = math.nan
        self.past = False

    def __call__(self, t: float, y: Array) -> float:
        if self.past and t == self.t0:
            return self.direction if self.direction != 0.0 else 1.0
        return self.fun(t, y)


# -- the run ----------------------------------------------------------------------------


@dataclass
class _Wear:
    """The run's wear: refmodel.accounting's per-particle state (caps, moisture gate,
    compensated totals), read and granted one contact's bodies at a time."""

    state: WearState | None
    n: int

    def grant(
        self, bodies: list[int], erosive: Array | float = 0.0, abrasive: Array | float = 0.0
    ) -> None:
        """Grant requests (volume fractions) to ``bodies``: erosive and abrasive, one
        value for all or one a body."""
        if self.state is None:
            return
        e, a = np.zeros(self.n), np.zeros(self.n)
        e[bodies], a[bodies] = erosive, abrasive
        self.state.grant(e, a)

    def attrition(self, k: int) -> float:
        return 0.0 if self.state is None else float(self.state.attrition[k])

    def room(self, k: int) -> float:
        """What particle ``k`` may still lose (WearState.room)."""
        return 0.0 if self.state is None else float(self.state.room()[k])

    def totals(self, name: str) -> Array:
        """Per-particle ``attrition``, ``erosive`` or ``abrasive`` (zeros where that
        stage did not run)."""
        value = None if self.state is None else getattr(self.state, name)
        return np.zeros(self.n) if value is None else value.copy()

    def follow(self, scene: Scene, mass_change: bool, size_change: bool) -> None:
        """Mass and radius from the attrition, as the stepper at the end of a step."""
        if self.state is not None:
            follow_attrition(scene.particles, self.state.attrition, mass_change, size_change)


def _candidates(scene: Scene) -> list[Candidate]:
    n, w = scene.particles.n, scene.walls.n
    out = [Candidate(i, wall=k) for i in range(n) for k in range(w)]
    if n == 2:
        out.append(Candidate(0, 1))
    return out


def _tolerances(scene: Scene, ode: ContactODE, rtol: float, atol: float | None) -> Array:
    """Absolute tolerances per state component: ``atol`` if given, else rtol times a
    scale of each (positions and shear: a thousandth of the smallest radius, whose
    overlaps are of that order; velocities: the relative speed; spins: that over R)."""
    if atol is not None:
        return np.full(ode.n, atol)
    p = scene.particles
    r = float(p.radius.min())
    speed = float(np.abs(p.v).max()) + math.sqrt(float(np.abs(scene.gravity).max()) * r) + 1e-3
    per_body = [1e-3 * r] * 3 + [speed] * 3 + [speed / r] * 3
    scales = per_body * (2 if ode.pair else 1) + [1e-3 * r] * 3 + [1e-20]
    return rtol * np.asarray(scales)


def converged(
    case: Case, rtol: float = 1e-12, atol: float | None = None, method: str = "DOP853"
) -> ContactOutcome:
    """Solve the two-body scene of ``case`` to ``simulation.steps * timestep`` s.

    ``rtol``, ``atol``: solve_ivp's tolerances for the contact phases (``atol`` None:
    rtol times a scale per state component). ``method``: a solve_ivp method ("DOP853",
    "Radau", ...). Raises UnsupportedCase for scenes or settings it does not solve."""
    return _solve(case, rtol, atol, method)[0]


def converged_bodies(
    case: Case, rtol: float = 1e-12, atol: float | None = None, method: str = "DOP853"
) -> tuple[ContactOutcome, Array, Array]:
    """As :func:`converged`, with the particles' radii (m) and masses (kg) at the end
    (they change under changeParticleSize / changeParticleMass)."""
    out, scene = _solve(case, rtol, atol, method)
    return out, scene.particles.radius.copy(), scene.particles.mass.copy()


def _solve(
    case: Case, rtol: float, atol: float | None, method: str
) -> tuple[ContactOutcome, Scene]:
    if method not in METHODS:
        raise ValueError(f"method: '{method}' is not one of {', '.join(METHODS)}")
    scene = build_scene(case)
    _check_supported(case)
    pipe = compile_pipeline(case)
    settings = case.contact.settings
    t_end = scene.steps * scene.dt
    n = scene.particles.n
    wear = _Wear(WearState.for_scene(scene, pipe), n)
    flight = Flight(scene)
    cands = _candidates(scene)
    touching = [c for c in cands if flight.touching(scene, c)]
    if len(touching) > 1:
        raise UnsupportedCase(
            f"{case.name}: bodies: {touching[0].name()} and {touching[1].name()} touch at "
            "once; the converged mode solves one contact of two bodies"
        )
    primary: Candidate | None = touching[0] if touching else None
    first: FirstContact | None = None
    ended: Candidate | None = None
    segments = retouches = 0
    changes = (pipe.active("mass_change"), pipe.active("size_change"))
    while flight.t < t_end:
        if primary is None or not touching:
            # free flight to the next contact of any candidate
            times = [(flight.time_to_touch(scene, c, c == ended), c) for c in cands]
            dt, cand = min(times, key=lambda tc: tc[0])
            if flight.t + dt >= t_end:
                flight.advance(t_end - flight.t)
                flight.t = t_end
                break
            if primary is not None and cand != primary:
                raise UnsupportedCase(
                    f"{case.name}: bodies: {cand.name()} touch after {primary.name()} did; "
                    "the converged mode solves scenes where one pair of bodies touches"
                )
            primary = cand
            flight.advance(dt)
            flight.t += dt
            from_flight = True
        else:
            from_flight = False  # touching at t = 0
        assert primary is not None
        first, segments, started = _contact(
            scene,
            flight,
            primary,
            cands,
            from_flight,
            first,
            wear,
            pipe.active("abrasion"),
            pipe.active("erosion"),
            settings.on("use_velocity_limit"),
            settings.on("use_force_limit"),
            t_end,
            rtol,
            atol,
            method,
            segments,
            changes,
        )
        # a contact whose erosion shrank the particle out of touch has not started: the
        # bodies still approach, and touch (and erode) again
        ended = primary if started else None
        retouches += not started
        if retouches > MAX_RETOUCHES:
            raise UnsupportedCase(
                f"{case.name}: contact.settings.changeParticleSize: erosion shrinks "
                f"{primary.name()} out of touch at every start, more than "
                f"{MAX_RETOUCHES} times; the converged mode does not follow so many"
            )
        touching = []
    return _outcome(flight, first, wear, n), scene


def _contact(
    scene: Scene,
    flight: Flight,
    cand: Candidate,
    cands: list[Candidate],
    from_flight: bool,
    first: FirstContact | None,
    wear: _Wear,
    abrasion: bool,
    erosive: bool,
    use_velocity_limit: bool,
    use_force_limit: bool,
    t_end: float,
    rtol: float,
    atol: float | None,
    method: str,
    segments: int,
    changes: tuple[bool, bool] = (False, False),
) -> tuple[FirstContact | None, int, bool]:
    """Integrate one contact of ``cand`` from ``flight.t`` until it ends or the run
    does; ``flight`` then holds every particle's state at that time. ``changes``:
    changeParticleMass, changeParticleSize. Returns the first contact's record, the
    segment count and False where the contact's erosion shrank a particle out of
    touch (the contact then has not started)."""
    case = scene.case
    involved = [cand.i] if cand.is_wall else [cand.i, cand.j]
    mass_change, size_change = changes

    def make() -> ContactODE:
        pick = involved * 2
        att = (wear.attrition(pick[0]), wear.attrition(pick[1]))
        return ContactODE(
            scene,
            cand,
            abrasion,
            use_force_limit,
            mass_change,
            size_change,
            att,
            (wear.room(pick[0]), wear.room(pick[1])),
        )

    ode = make()
    y = ode.state(flight, cand)
    others = [k for k in range(scene.particles.n) if k not in involved]
    t0_contact = flight.t
    _, _, vn0, _, _, _, _ = ode.eval(y)
    # erosion, once, at the start with the exact approach speed
    if erosive:
        p = scene.particles
        u0 = ode.u0 if use_velocity_limit else None
        before = [wear.attrition(k) for k in involved]
        xi = erosion(abs(vn0), p.density[involved], 2.0 * p.radius[involved], ode.a_e, u0)
        wear.grant(involved, erosive=xi)
        if (mass_change or size_change) and before != [wear.attrition(k) for k in involved]:
            # the jump of mass and size at the start; the radius may leave the touch
            wear.follow(scene, mass_change, size_change)
            ode = make()
            y = ode.state(flight, cand)
            if size_change and not flight.touching(scene, cand):
                return first, segments + 1, False
    tol = _tolerances(scene, ode, rtol, atol)
    vtr0 = ode.vtr(y)
    record = first is None
    if record:
        first = FirstContact(
            t_start=flight.t, vn_start=vn0, vtr_start=vtr0, max_overlap=max(ode.eval(y)[1], 0.0)
        )
    assert first is not None
    ode.mode = ode.start_mode(y, from_flight)

    def q(k: int) -> Callable[[float, Array], float]:
        return lambda tt, yy: ode.quantity(yy, k)

    ev_end = _Event("end", q(1), -1.0)
    ev_stick_to_slip = _Event("slide", q(4), 1.0)
    ev_slip_to_stick = _Event("stick", q(5), -1.0)
    ev_vn = _Event("turn", q(2), 1.0, terminal=False)
    common = [ev_end, ev_vn]
    if ode.gn1 != 0.0:
        common += [_Event("fn_down", q(3), -1.0), _Event("fn_up", q(3), 1.0)]
    fmin = ode.force_limit
    if fmin is not None and ode.a_a > 0.0:

        def fgap(tt: float, yy: Array) -> float:
            return abs(ode.quantity(yy, 3)) - fmin

        common += [_Event("fmin_down", fgap, -1.0), _Event("fmin_up", fgap, 1.0)]
    if ode.changes:  # mass and size stop changing at a cap: a kink in the motion
        common.append(_Event("cap", lambda tt, yy: ode.cap_gap(yy), 1.0))
    for c in cands:
        if c != cand:
            common.append(_Event("other", _gap_fun(scene, flight, ode, c, cand), -1.0))
    events = common + [ev_stick_to_slip, ev_slip_to_stick]
    for ev in events:  # the contact just began: these quantities start at their zero
        ev.t0, ev.past = 0.0, ev is not ev_vn and ev.name != "other"
    # the segments run in the time since the contact start, tau, so that the early
    # window keeps its digits
    t = 0.0
    horizon = t_end - t0_contact
    # Near the start the force grows as a fractional power of the overlap (delta^(1/4)
    # with damping, delta^(3/2) without): its derivatives are unbounded at t0 and the
    # error estimate of a step from t0 fails. In the early window the segments run in
    # sigma with t = t0 + sigma^4, in which the overlap's powers are smooth.
    window_end = 0.0
    if from_flight:
        window_end = 1e-2 * ode.model.duration_estimate(ode.kn1, ode.meff, abs(vn0))
    while True:
        segments += 1
        if segments > MAX_SEGMENTS:
            raise RuntimeError(f"{case.name}: more than {MAX_SEGMENTS} contact segments")
        active = common + [ev_stick_to_slip if ode.mode == STICK else ev_slip_to_stick]
        early = t < window_end
        if early:
            span = (t**0.25, min(window_end, horizon) ** 0.25)
            # a first step whose overlap is well above the positions' round-off; the
            # contact cannot end within the window, so its end is not watched there
            step = min((1e-10 * window_end) ** 0.25, 0.5 * (span[1] - span[0]))
            sol = solve_ivp(
                _in_sigma(ode),
                span,
                y,
                method=method,
                rtol=rtol,
                atol=tol,
                events=[_SigmaEvent(ev, span[0], t) for ev in active if ev is not ev_end],
                first_step=step if t == 0.0 else None,
            )
            active = [ev for ev in active if ev is not ev_end]
            sol.t = sol.t**4
            sol.t_events = [te**4 for te in sol.t_events]
        else:
            sol = solve_ivp(
                ode.rhs, (t, horizon), y, method=method, rtol=rtol, atol=tol, events=active
            )
        if sol.status < 0:
            raise RuntimeError(f"{case.name}: solve_ivp failed: {sol.message}")
        if record:
            turns = active.index(ev_vn)
            for yv in sol.y_events[turns]:
                first.max_overlap = max(first.max_overlap, ode.eval(yv)[1])
        fired: _Event | None = None
        if sol.status == 1:
            # the earliest terminal event
            t_fire = math.inf
            for k, ev in enumerate(active):
                if ev.terminal and len(sol.t_events[k]) and sol.t_events[k][0] < t_fire:
                    t_fire, fired, y_new = sol.t_events[k][0], ev, sol.y_events[k][0]
            t_new = t_fire
        else:
            t_new, y_new = float(sol.t[-1]), sol.y[:, -1]
        y_new = np.array(y_new, dtype=float)
        if record:
            first.max_overlap = max(first.max_overlap, ode.eval(y_new)[1])
        # grant this segment's abrasion request, then restart the request from 0
        request = float(y_new[-1])
        if request > 0.0:
            wear.grant(involved, abrasive=request)
            if ode.changes:
                pick = involved * 2
                ode.rebase(
                    (wear.attrition(pick[0]), wear.attrition(pick[1])),
                    (wear.room(pick[0]), wear.room(pick[1])),
                )
                wear.follow(scene, mass_change, size_change)
        y_new[-1] = 0.0
        for ev in events:
            ev.past = False
        if fired is None and early and t_new < horizon:
            t, y = min(t_new, window_end), y_new  # on from the early window, in t
            window_end = t
            continue
        if fired is None or fired.name == "end":
            break
        if fired.name == "other":
            raise UnsupportedCase(
                f"{case.name}: bodies: a third body is touched while {cand.name()} touch; "
                "the converged mode solves one contact of two bodies"
            )
        fired.t0, fired.past = t_new, True
        if fired.name == "cap":
            pass  # the motion goes on in its mode; only the rates of m and r stop
        elif fired is ev_stick_to_slip:
            ode.mode = SLIP
        elif fired is ev_slip_to_stick:
            ode.mode = STICK
            s = y_new[ode.s_at : ode.s_at + 3]
            length = ode.quantity(y_new, 6)
            norm = float(np.linalg.norm(s))
            if norm > 0.0:
                y_new[ode.s_at : ode.s_at + 3] = s * (length / norm)  # exactly on the cap
            ev_stick_to_slip.t0, ev_stick_to_slip.past = t_new, True
        else:
            zero_cap = fired.name.startswith("fn_")
            if zero_cap:
                ode.fn_side = -1.0 if fired.name == "fn_down" else 1.0
                y_new[ode.s_at : ode.s_at + 3] = 0.0  # the cap is 0 here
            ode.mode = ode.decide(y_new, zero_cap)
            if zero_cap and ode.mode == STICK:
                # k_t|s| - mu|F_n| starts at 0 heading down: not a switch to slip
                ev_stick_to_slip.t0, ev_stick_to_slip.past = t_new, True
        t, y = t_new, y_new
    ode.store(y_new, flight, cand)
    flight.advance(t_new, others)
    flight.t = t0_contact + t_new if t_new < horizon else t_end
    if record and fired is not None and fired.name == "end":
        first.t_end = flight.t
        first.vn_end = ode.eval(y_new)[2]
        first.vtr_end = ode.vtr(y_new)
    elif record:
        first.t_end = flight.t  # still touching at the end of the run
    return first, segments, True


def _in_sigma(ode: ContactODE) -> Callable[[float, Array], list[float]]:
    """The right-hand side in sigma, tau = sigma^4: dy/dsigma = 4 sigma^3 dy/dtau."""

    def fun(sig: float, yy: Array) -> list[float]:
        j = 4.0 * sig * sig * sig
        return [j * v for v in ode.eval(yy)[0]]

    return fun


class _SigmaEvent:
    """An event of a segment run in sigma; at the segment's start it is evaluated at
    exactly its start time (sigma^4 may round differently)."""

    def __init__(self, event: _Event, sigma0: float, tau0: float) -> None:
        self.event, self.sigma0, self.tau0 = event, sigma0, tau0
        self.terminal, self.direction = event.terminal, event.direction

    def __call__(self, sig: float, yy: Array) -> float:
        return self.event(self.tau0 if sig == self.sigma0 else sig**4, yy)


def _gap_fun(
    scene: Scene, flight: Flight, ode: ContactODE, c: Candidate, cand: Candidate
) -> Callable[[float, Array], float]:
    """The gap (m) of candidate ``c`` at time tau since the contact start and contact
    state y; a particle not in the contact flies freely from its state in ``flight``."""
    p, w = scene.particles, scene.walls

    def position(k: int, tt: float, yy: Array) -> Array:
        if k == cand.i:
            return ode.origin_i + yy[0:3]
        if not cand.is_wall and k == cand.j:
            return ode.origin_j + yy[9:12]
        return flight.position(k, tt)

    def gap(tt: float, yy: Array) -> float:
        xi = position(c.i, tt, yy)
        if c.is_wall:
            axis = int(w.axis[c.wall])
            return float(kinematics.wall_gap(xi[axis], w.offset[c.wall], p.radius[c.i]))
        d = xi - position(c.j, tt, yy)
        return float(np.sqrt(d @ d) - (p.radius[c.i] + p.radius[c.j]))

    return gap


def _outcome(flight: Flight, first: FirstContact | None, wear: _Wear, n: int) -> ContactOutcome:
    nan = math.nan
    if first is None:
        restitution = tangential = nan
        duration = overlap = 0.0
    else:
        duration = first.t_end - first.t_start
        overlap = first.max_overlap
        if first.vtr_end is None or first.vn_start == 0.0:
            restitution = nan
        else:
            restitution = -first.vn_end / first.vn_start
        v_in = float(first.vtr_start @ first.vtr_start)
        scale = first.vn_start * first.vn_start + v_in
        if first.vtr_end is None or v_in <= 1e-24 * scale:
            tangential = nan
        else:
            tangential = float(first.vtr_end @ first.vtr_start) / v_in
    return ContactOutcome(
        velocity=flight.v.copy(),
        omega=flight.w.copy(),
        restitution=restitution,
        tangential_restitution=tangential,
        contact_duration=duration,
        max_overlap=overlap,
        xi_erosive=wear.totals("erosive"),
        xi_abrasive=wear.totals("abrasive"),
        attrition=wear.totals("attrition"),
    )
