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
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from refmodel.case.scene import Scene
from refmodel.integrate.converged.events import Event, SigmaEvent, Watch, in_sigma, watch
from refmodel.integrate.converged.flight import Candidate, Flight
from refmodel.integrate.converged.ode import SLIP, STICK, ContactODE
from refmodel.integrate.converged.record import FirstContact, RunWear
from refmodel.integrate.converged.refusal import UnsupportedCase
from refmodel.wear.laws import erosion

Array = NDArray[np.float64]
#: A guard against a scene that switches mode without end.
MAX_SEGMENTS = 200_000


@dataclass(frozen=True)
class Stages:
    """The stages of the case's pipeline and the contact settings that the converged
    mode reads, each on (True) or off, read once a solve."""

    #: the abrasion stage runs
    abrasion: bool
    #: the erosion stage runs
    erosion: bool
    #: useVelocityLimit: no erosion unless |v_n| > u_0
    use_velocity_limit: bool
    #: useForceLimit: no abrasion while |F_n| < F_n,min
    use_force_limit: bool
    #: the mass_change stage runs (changeParticleMass)
    mass_change: bool
    #: the size_change stage runs (changeParticleSize)
    size_change: bool


@dataclass(frozen=True)
class ContactRun:
    """What every contact of one converged solve shares."""

    #: the scene solved; its particles' masses (kg) and radii (m) follow the attrition
    scene: Scene
    #: every pair of bodies that may touch (refmodel.integrate.converged.flight.candidates)
    candidates: tuple[Candidate, ...]
    stages: Stages
    #: the end time of the run (s)
    t_end: float
    #: solve_ivp's relative tolerance (1)
    rtol: float
    #: solve_ivp's absolute tolerance in each state component's unit (m, m/s, rad/s; the
    #: abrasion request 1); None: rtol times a scale of each (:func:`tolerances`)
    atol: float | None
    #: the solve_ivp method ("DOP853", "Radau", ...)
    method: str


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
    run: ContactRun,
    flight: Flight,
    wear: RunWear,
    cand: Candidate,
    *,
    from_flight: bool,
    first: FirstContact | None,
    segments: int,
) -> tuple[FirstContact | None, int, bool]:
    """Integrate one contact of ``cand`` from ``flight.t`` until it ends or the run
    does; ``flight`` then holds every particle's state at that time. ``from_flight``:
    the contact starts from free flight (not touching at t = 0); ``first``: the first
    contact's record so far (None before it); ``segments``: the segments integrated so
    far. Returns the first contact's record, the segment count and False where the
    contact's erosion shrank a particle out of touch (the contact then has not
    started)."""
    scene, stages = run.scene, run.stages
    involved = [cand.i] if cand.is_wall else [cand.i, cand.j]
    ode = _ode(run, wear, cand, involved)
    y = ode.state(flight, cand)
    others = [k for k in range(scene.particles.n) if k not in involved]
    t0_contact = flight.t
    _, _, vn0, _, _, _, _ = ode.eval(y)
    if stages.erosion and _erode(run, wear, ode, involved, vn0):
        # the jump of mass and size at the start; the radius may leave the touch
        wear.follow(scene, mass_change=stages.mass_change, size_change=stages.size_change)
        ode = _ode(run, wear, cand, involved)
        y = ode.state(flight, cand)
        if stages.size_change and not flight.touching(scene, cand):
            return first, segments + 1, False
    tol = tolerances(scene, ode, run.rtol, run.atol)
    vtr0 = ode.vtr(y)
    record = first is None
    if record:
        first = FirstContact(
            t_start=flight.t, vn_start=vn0, vtr_start=vtr0, max_overlap=max(ode.eval(y)[1], 0.0)
        )
    assert first is not None
    ode.mode = ode.start_mode(y, from_flight=from_flight)
    events = watch(scene, flight, ode, cand, [c for c in run.candidates if c != cand])
    # the segments run in the time since the contact start, tau, so that the early
    # window keeps its digits
    t = 0.0
    horizon = run.t_end - t0_contact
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
            raise RuntimeError(f"{scene.case.name}: more than {MAX_SEGMENTS} contact segments")
        early = t < window_end
        sol, active = _segment(
            run, ode, events, y, tol, t=t, horizon=horizon, window_end=window_end
        )
        if record:
            for yv in sol.y_events[active.index(events.turn)]:
                first.max_overlap = max(first.max_overlap, ode.eval(yv)[1])
        fired, t_new, y_new = _segment_end(sol, active)
        if record:
            first.max_overlap = max(first.max_overlap, ode.eval(y_new)[1])
        _grant_abrasion(run, wear, ode, involved, y_new)
        for ev in events.all:
            ev.past = False
        if fired is None and early and t_new < horizon:
            t, y = min(t_new, window_end), y_new  # on from the early window, in t
            window_end = t
            continue
        if fired is None or fired.name == "end":
            break
        if fired.name == "other":
            raise UnsupportedCase(
                f"{scene.case.name}: bodies: a third body is touched while {cand.name()} "
                "touch; the converged mode solves one contact of two bodies"
            )
        _switch(ode, events, fired, t_new, y_new)
        t, y = t_new, y_new
    ode.store(y_new, flight, cand)
    flight.advance(t_new, others)
    flight.t = t0_contact + t_new if t_new < horizon else run.t_end
    if record and fired is not None and fired.name == "end":
        first.t_end = flight.t
        first.vn_end = ode.eval(y_new)[2]
        first.vtr_end = ode.vtr(y_new)
    elif record:
        first.t_end = flight.t  # still touching at the end of the run
    return first, segments, True


def _ode(run: ContactRun, wear: RunWear, cand: Candidate, involved: list[int]) -> ContactODE:
    """The contact's ODE at the attrition and the room of its bodies now."""
    stages = run.stages
    attrition, room = wear.of_contact(involved)
    return ContactODE(
        run.scene,
        cand,
        abrasion=stages.abrasion,
        use_force_limit=stages.use_force_limit,
        mass_change=stages.mass_change,
        size_change=stages.size_change,
        attrition=attrition,
        room=room,
    )


def _erode(
    run: ContactRun, wear: RunWear, ode: ContactODE, involved: list[int], vn0: float
) -> bool:
    """Erosion, once, at the start with the exact approach speed ``vn0`` (m/s); whether it
    changed the attrition of bodies whose mass or size follows it."""
    stages, p = run.stages, run.scene.particles
    u0 = ode.u0 if stages.use_velocity_limit else None
    before = [wear.attrition(k) for k in involved]
    xi = erosion(abs(vn0), p.density[involved], 2.0 * p.radius[involved], ode.a_e, u0)
    wear.grant(involved, erosive=xi)
    follows = stages.mass_change or stages.size_change
    return follows and before != [wear.attrition(k) for k in involved]


def _segment(
    run: ContactRun,
    ode: ContactODE,
    events: Watch,
    y: Array,
    tol: Array,
    *,
    t: float,
    horizon: float,
    window_end: float,
) -> tuple[Any, list[Event]]:
    """solve_ivp's solution (scipy's OdeResult, its times in tau) of one segment from
    state ``y`` at tau ``t`` (s) to the next terminal event, the early window's end
    ``window_end`` or ``horizon``, and the events it watched, in its order."""
    active = events.active(ode.mode)
    if t < window_end:
        span = (t**0.25, min(window_end, horizon) ** 0.25)
        # a first step whose overlap is well above the positions' round-off; the
        # contact cannot end within the window, so its end is not watched there
        step = min((1e-10 * window_end) ** 0.25, 0.5 * (span[1] - span[0]))
        active = [ev for ev in active if ev is not events.end]
        sol = solve_ivp(
            in_sigma(ode),
            span,
            y,
            method=run.method,
            rtol=run.rtol,
            atol=tol,
            events=[SigmaEvent(ev, span[0], t) for ev in active],
            first_step=step if t == 0.0 else None,
        )
        sol.t = sol.t**4
        sol.t_events = [te**4 for te in sol.t_events]
    else:
        sol = solve_ivp(
            ode.rhs, (t, horizon), y, method=run.method, rtol=run.rtol, atol=tol, events=active
        )
    if sol.status < 0:
        raise RuntimeError(f"{run.scene.case.name}: solve_ivp failed: {sol.message}")
    return sol, active


def _segment_end(sol: Any, active: list[Event]) -> tuple[Event | None, float, Array]:
    """Where a segment ended: the earliest terminal event (None at the span's end), its
    tau (s) and the state there (a copy)."""
    fired: Event | None = None
    if sol.status == 1:
        t_new = math.inf
        for k, ev in enumerate(active):
            if ev.terminal and len(sol.t_events[k]) and sol.t_events[k][0] < t_new:
                t_new, fired, y_new = sol.t_events[k][0], ev, sol.y_events[k][0]
    else:
        t_new, y_new = float(sol.t[-1]), sol.y[:, -1]
    return fired, t_new, np.array(y_new, dtype=float)


def _grant_abrasion(
    run: ContactRun, wear: RunWear, ode: ContactODE, involved: list[int], y: Array
) -> None:
    """Grant the segment's abrasion request (the last state of ``y``), then restart the
    request from 0; the mass and size follow the attrition."""
    request = float(y[-1])
    if request > 0.0:
        wear.grant(involved, abrasive=request)
        if ode.changes:
            ode.rebase(*wear.of_contact(involved))
            stages = run.stages
            wear.follow(run.scene, mass_change=stages.mass_change, size_change=stages.size_change)
    y[-1] = 0.0


def _switch(ode: ContactODE, events: Watch, fired: Event, t: float, y: Array) -> None:
    """Stick or slip, and the shear ``y`` holds, after terminal event ``fired`` at tau
    ``t`` (s); ``fired`` (and a slide that starts at its zero) will not fire again
    there."""
    fired.t0, fired.past = t, True
    s_at = ode.s_at
    if fired.name == "cap":
        pass  # the motion goes on in its mode; only the rates of m and r stop
    elif fired is events.slide:
        ode.mode = SLIP
    elif fired is events.stick:
        ode.mode = STICK
        s = y[s_at : s_at + 3]
        length = ode.quantity(y, 6)
        norm = float(np.linalg.norm(s))
        if norm > 0.0:
            y[s_at : s_at + 3] = s * (length / norm)  # exactly on the cap
        events.slide.t0, events.slide.past = t, True
    else:
        zero_cap = fired.name.startswith("fn_")
        if zero_cap:
            ode.fn_side = -1.0 if fired.name == "fn_down" else 1.0
            y[s_at : s_at + 3] = 0.0  # the cap is 0 here
        ode.mode = ode.decide(y, zero_cap=zero_cap)
        if zero_cap and ode.mode == STICK:
            # k_t|s| - mu|F_n| starts at 0 heading down: not a switch to slip
            events.slide.t0, events.slide.past = t, True
