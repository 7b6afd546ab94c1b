"""The converged solve of a two-body scene: free flight to the next contact, the
contact, again, to the end time; :func:`converged` and :func:`converged_bodies`.
Units: SI.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from refmodel.case.model import Case
from refmodel.case.pipeline import compile_pipeline
from refmodel.case.scene import Scene, build_scene
from refmodel.integrate.converged.contact import ContactRun, Stages, contact
from refmodel.integrate.converged.flight import Candidate, Flight, candidates
from refmodel.integrate.converged.record import FirstContact, RunWear, outcome
from refmodel.integrate.converged.refusal import UnsupportedCase, check_supported
from refmodel.integrate.outcome import ContactOutcome
from refmodel.wear.accounting import WearState

Array = NDArray[np.float64]
#: A guard against erosion that shrinks a particle out of touch again and again.
MAX_RETOUCHES = 10_000
METHODS = ("DOP853", "Radau", "RK45", "LSODA", "BDF")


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
    """The outcome, and the scene at the end (its particles' radii and masses)."""
    if method not in METHODS:
        raise ValueError(f"method: '{method}' is not one of {', '.join(METHODS)}")
    scene = build_scene(case)
    check_supported(case)
    pipe = compile_pipeline(case)
    settings = case.contact.settings
    stages = Stages(
        abrasion=pipe.active("abrasion"),
        erosion=pipe.active("erosion"),
        use_velocity_limit=settings.on("use_velocity_limit"),
        use_force_limit=settings.on("use_force_limit"),
        mass_change=pipe.active("mass_change"),
        size_change=pipe.active("size_change"),
    )
    t_end = scene.steps * scene.dt
    n = scene.particles.n
    wear = RunWear(WearState.for_scene(scene, pipe), n)
    flight = Flight(scene)
    cands = candidates(scene)
    run = ContactRun(
        scene=scene,
        candidates=tuple(cands),
        stages=stages,
        t_end=t_end,
        rtol=rtol,
        atol=atol,
        method=method,
    )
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
    while flight.t < t_end:
        if primary is None or not touching:
            # free flight to the next contact of any candidate
            times = [(flight.time_to_touch(scene, c, ended=(c == ended)), c) for c in cands]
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
        first, segments, started = contact(
            run, flight, wear, primary, from_flight=from_flight, first=first, segments=segments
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
    return outcome(flight, first, wear, n), scene
