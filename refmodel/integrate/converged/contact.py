"""One contact of a converged solve: from its start in free flight (or at t = 0) until
it ends or the run does, integrated segment by segment between the events of
refmodel.integrate.converged.events. Units: SI.

Each segment is integrated with ``scipy.integrate.solve_ivp``; a terminal event ends a
segment, and the state is switched there (stick/slip, the side of F_n) before the next.

Numerics. At a contact's start the force grows as a fractional power of the overlap
(delta^(1/4) with damping), so its derivatives are unbounded there; the first 1 % of
an impact is integrated in sigma with t - t0 = sigma^4, in which those powers are
smooth.

Wear. Erosion once per contact, at its start, with u the exact normal approach speed
(``refmodel.wear.laws.erosion``, useVelocityLimit as there). The abrasion request
(a state of refmodel.integrate.converged.ode) is granted by
``refmodel.wear.accounting.WearState`` (whole volume, attritionLimit, coating, species,
moisture gate; compensated sums) after each segment. The cap does not act back on the
motion, and min(request, room) of an integral is exact at any time, so reaching the cap
inside a contact needs no event.

Erosion at a contact's start makes m and r jump (erosion uses the current diameter,
as the stepper). If the jump of r opens the gap again, the contact has not started:
the bodies fly on at the same approach speed, touch again and erode again (the
stepper does the same once ``|v_n| dt`` is below the jump, docs/model.md R14), until
the cap stops the jumps; the first contact reported is the one that goes on.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from refmodel.case.scene import Scene
from refmodel.integrate.converged.events import Event, SigmaEvent, gap_fun, in_sigma
from refmodel.integrate.converged.flight import Candidate, Flight
from refmodel.integrate.converged.ode import SLIP, STICK, ContactODE
from refmodel.integrate.converged.record import FirstContact, RunWear
from refmodel.integrate.converged.refusal import UnsupportedCase
from refmodel.wear.laws import erosion

Array = NDArray[np.float64]
#: A guard against a scene that switches mode without end.
MAX_SEGMENTS = 200_000


def tolerances(scene: Scene, ode: ContactODE, rtol: float, atol: float | None) -> Array:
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


def contact(
    scene: Scene,
    flight: Flight,
    cand: Candidate,
    cands: list[Candidate],
    from_flight: bool,
    first: FirstContact | None,
    wear: RunWear,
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
    tol = tolerances(scene, ode, rtol, atol)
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

    ev_end = Event("end", q(1), -1.0)
    ev_stick_to_slip = Event("slide", q(4), 1.0)
    ev_slip_to_stick = Event("stick", q(5), -1.0)
    ev_vn = Event("turn", q(2), 1.0, terminal=False)
    common = [ev_end, ev_vn]
    if ode.gn1 != 0.0:
        common += [Event("fn_down", q(3), -1.0), Event("fn_up", q(3), 1.0)]
    fmin = ode.force_limit
    if fmin is not None and ode.a_a > 0.0:

        def fgap(tt: float, yy: Array) -> float:
            return abs(ode.quantity(yy, 3)) - fmin

        common += [Event("fmin_down", fgap, -1.0), Event("fmin_up", fgap, 1.0)]
    if ode.changes:  # mass and size stop changing at a cap: a kink in the motion
        common.append(Event("cap", lambda tt, yy: ode.cap_gap(yy), 1.0))
    for c in cands:
        if c != cand:
            common.append(Event("other", gap_fun(scene, flight, ode, c, cand), -1.0))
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
                in_sigma(ode),
                span,
                y,
                method=method,
                rtol=rtol,
                atol=tol,
                events=[SigmaEvent(ev, span[0], t) for ev in active if ev is not ev_end],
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
        fired: Event | None = None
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
