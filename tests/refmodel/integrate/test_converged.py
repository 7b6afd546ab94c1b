"""The converged mode (refmodel.converged) against closed forms and conservation laws,
and the fixed-step stepper converging to it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import FEW_BODIES, approx, initial_momentum, run_named, variant

from refmodel import analytic
from refmodel.case.files import parse_case
from refmodel.case.model import Case
from refmodel.case.scene import build_scene
from refmodel.contact.hertz import hertz
from refmodel.contact.hooke import hooke
from refmodel.integrate.converged import (
    Candidate,
    ContactODE,
    Flight,
    UnsupportedCase,
    converged,
    converged_bodies,
)
from refmodel.integrate.outcome import ContactOutcome
from refmodel.integrate.results import Result
from refmodel.integrate.runner import run_case

Y, NU, RHO, D = 5.0e6, 0.45, 2500.0, 0.01


def _impact(
    v: float,
    restitution: float,
    wall: bool,
    mu: float = 0.3,
    angle: float = 0.0,
    gravity: float = 0.0,
    duration: float = 3e-3,
) -> Case:
    """A sphere on a wall (or a pair, head-on) at speed v, ``angle`` from the normal."""
    gap = 1e-4
    sphere = {"type": 1, "diameter": D, "density": RHO}
    vt, vn = v * math.sin(angle), v * math.cos(angle)
    if wall:
        particles = [{**sphere, "position": [0, 0, D / 2 + gap], "velocity": [vt, 0, -vn]}]
        walls = [{"type": 1, "plane": "zplane", "offset": 0.0}]
    else:
        particles = [
            {**sphere, "position": [-(D + gap) / 2, 0, 0], "velocity": [vn / 2, vt / 2, 0]},
            {**sphere, "position": [(D + gap) / 2, 0, 0], "velocity": [-vn / 2, -vt / 2, 0]},
        ]
        walls = []
    return parse_case(
        {
            "name": "impact",
            "simulation": {"timestep": 1e-6, "duration": duration, "gravity": [0, 0, -gravity]},
            "materials": {"1": {"youngsModulus": Y, "poissonsRatio": NU}},
            "interactions": {
                "1-1": {
                    "coefficientRestitution": restitution,
                    "coefficientFriction": mu,
                    "abrasiveWearSeverity": 1e-3,
                    "erosiveWearSeverity": 1e-7,
                }
            },
            "particles": particles,
            "walls": walls,
        }
    )


def _energy(case: Case, out: ContactOutcome | None = None) -> float:
    """Kinetic and rotational energy (J): of the case's start, or of an outcome."""
    m = np.array([analytic.sphere_mass(p.diameter, p.density) for p in case.particles])
    r = np.array([p.radius for p in case.particles])
    v = np.array([p.velocity for p in case.particles]) if out is None else out.velocity
    w = np.array([p.omega for p in case.particles]) if out is None else out.omega
    return float(
        0.5 * np.sum(m * np.sum(v**2, axis=1)) + 0.5 * np.sum(0.4 * m * r**2 * np.sum(w**2, axis=1))
    )


@pytest.mark.parametrize("wall", [False, True], ids=["particle-particle", "particle-wall"])
def test_elastic_hertz_impact_matches_closed_form(wall: bool) -> None:
    v = 2.0
    out = converged(_impact(v, 1.0, wall))
    m = analytic.sphere_mass(D, RHO)
    y_eff = analytic.youngs_eff(Y, NU, Y, NU)
    m_eff, r_eff = (m, D / 2) if wall else (m / 2, D / 4)
    assert out.contact_duration == approx(
        analytic.hertz_contact_time(m_eff, r_eff, y_eff, v), rel=1e-9
    )
    assert out.max_overlap == approx(analytic.hertz_max_overlap(m_eff, r_eff, y_eff, v), rel=1e-9)
    assert out.restitution == approx(1.0, abs=1e-9)
    assert math.isnan(out.tangential_restitution)  # head-on: no tangential velocity


def test_radau_is_selectable_and_agrees() -> None:
    v = 2.0
    out = converged(_impact(v, 1.0, wall=True), rtol=1e-10, method="Radau")
    m = analytic.sphere_mass(D, RHO)
    y_eff = analytic.youngs_eff(Y, NU, Y, NU)
    tc = analytic.hertz_contact_time(m, D / 2, y_eff, v)
    assert out.contact_duration == approx(tc, rel=1e-8)


@pytest.mark.parametrize("restitution", [0.3, 0.9])
def test_damped_hertz_restitutes_exactly_e(restitution: float) -> None:
    """LIGGGHTS' damping gives the binary restitution e at every speed (physics-facts)."""
    for v in (0.5, 3.0):
        out = converged(_impact(v, restitution, wall=False))
        assert out.restitution == approx(restitution, rel=1e-9)


@pytest.mark.rule("R3")
def test_head_on_impact_does_not_abrade() -> None:
    """No sliding, so no abrasion at all. (The erosion at the exact approach speed, the
    restitution, the rebound and the momentum of the bundled impacts are their cases'
    ``[[expect]]`` entries, with converged_tolerance.)"""
    assert np.all(converged(variant("headon_pp_damped")).xi_abrasive == 0.0)


@pytest.mark.rule("R1")
def test_bouncing_ball_erodes_at_every_impact() -> None:
    """A ball bouncing under gravity, contact after contact: each impact erodes. Without
    gravity in the contact each would come back at exactly e times the last speed (a
    geometric sum); gravity during the ~1 ms contacts shifts that by about g t_c / u,
    so the sum is held to 1 %, and the fixed-step run (3 impacts) to its step error."""
    g, e, u0, gap = 9.81, 0.5, 1.0, 1e-4
    flights = [2 * u0 * e**k / g for k in (1, 2)]  # between impacts 1-2 and 2-3
    duration = gap / u0 + sum(flights) + 0.5 * 2 * u0 * e**3 / g
    case = _impact(u0, e, wall=True, gravity=g, duration=duration)
    u1 = math.sqrt(u0 * u0 + 2 * g * gap)  # at the first impact
    out = converged(case)
    geometric = sum(analytic.erosion_normal_impact(1e-7, u1 * e**k, RHO, D) for k in range(3))
    assert out.xi_erosive[0] == approx(geometric, rel=1e-2)
    data = case.model_dump(by_alias=True, exclude_none=True)
    data["simulation"]["timestep"] = 1e-5
    fixed = run_case(parse_case(data))
    assert len(fixed.impacts) == 3
    assert fixed.erosive[0] == approx(out.xi_erosive[0], rel=2e-3)


def test_a_contact_from_the_start_lasts_the_whole_run() -> None:
    """slide_to_roll rests on the plane from the start: its first contact never ends.
    (The rolling speed and the abrasion against rigid Coulomb are the case's
    ``[[expect]]`` entries, with converged_tolerance; so are the force and attrition
    limits of the other sliding cases.)"""
    case = variant("slide_to_roll")
    out = converged(case)
    assert math.isnan(out.restitution)
    assert out.contact_duration == approx(case.simulation.steps * 1e-5, rel=1e-12)


@pytest.mark.rule("R6")
def test_a_capped_attrition_is_the_sum_of_its_parts() -> None:
    """(The cap itself, reached exactly, is an entry of attrition_limit_reached.)"""
    out = converged(variant("attrition_limit_reached"))
    assert out.xi_abrasive[0] + out.xi_erosive[0] == approx(out.attrition[0], rel=1e-15)


def test_elastic_energy_is_conserved_in_a_frictionless_oblique_impact() -> None:
    """(headon_pp_elastic's energy is an entry of that case.)"""
    case = _impact(2.0, 1.0, wall=True, mu=0.0, angle=0.6)
    out = converged(case)
    assert _energy(case, out) == approx(_energy(case), rel=1e-10)


def test_oblique_impacts_slide_then_stick_and_spin() -> None:
    """Coulomb bounds the tangential impulse: |dp_t| <= mu |dp_n| per contact."""
    case = variant("oblique_pw_45")
    out = converged(case)
    v0 = np.array(case.particles[0].velocity)
    dv = out.velocity[0] - v0
    assert abs(dv[0]) <= 0.4 * abs(dv[2]) * (1 + 1e-9)
    assert out.omega[0, 1] > 0.0  # rolling forward along +x


#: A non-planar oblique pair: offset in y and z, spins about all three axes.
SKEW = {
    "particles[0].velocity": [1.5, 0.6, -0.4],
    "particles[0].omega": [30.0, -50.0, 80.0],
    "particles[1].omega": [-20.0, 10.0, 40.0],
    "particles[0].position": [-0.00505, 0.0004, 0.0003],
}


@pytest.mark.parametrize(
    "name, changes",
    [
        ("oblique_pp_30", {}),
        ("oblique_pw_45", {}),
        ("oblique_pp_30", SKEW),
    ],
    ids=["oblique_pp_30", "oblique_pw_45", "skew-pair"],
)
def test_tolerance_does_not_change_the_sequence_of_stick_and_slip(
    name: str, changes: dict[str, object]
) -> None:
    """A loose tolerance gives the same answer to its precision: a missed or spurious
    stick/slip switch would change the rebound by far more."""
    case = variant(name, **changes)
    tight, loose = converged(case), converged(case, rtol=1e-8)
    scale = float(np.linalg.norm(tight.velocity))
    assert np.max(np.abs(loose.velocity - tight.velocity)) < 1e-6 * scale
    assert np.max(np.abs(loose.attrition - tight.attrition)) < 1e-6 * tight.attrition.max()


def test_skew_pair_conserves_momentum_and_fixed_step_approaches_it() -> None:
    """In 3D the shear turns with the contact plane (ds/dt = vtr - (s . d en/dt) en)."""
    case = variant("oblique_pp_30", **SKEW)
    m = np.array([analytic.sphere_mass(p.diameter, p.density) for p in case.particles])
    initial, scale = initial_momentum(case, analytic.sphere_mass)
    out = converged(case)
    drift = (m[:, None] * out.velocity).sum(axis=0) - initial
    assert np.max(np.abs(drift)) <= 1e-12 * scale
    fixed = run_case(variant("oblique_pp_30", **SKEW))
    p = fixed.scene.particles
    assert np.linalg.norm(p.v - out.velocity) < 2e-5 * np.linalg.norm(out.velocity)
    assert np.linalg.norm(p.omega - out.omega) < 1e-4 * np.linalg.norm(out.omega)


def test_coefficients_follow_refmodel_normal() -> None:
    """The contact uses refmodel.contact.normal's Hertz law at every overlap, which is
    LIGGGHTS': kn = 4/3 Y* sqrt(R delta), kt = 8 G* sqrt(R delta), and the dampings
    2 sqrt(5/6) |beta| sqrt(k m) with k = 2 Y* sqrt(R delta) and kt, beta from e = 0.7
    (the sphere-wall pair: Y 5e6 Pa, nu 0.45 on Y 5e7 Pa, nu 0.3)."""
    case = variant("oblique_pw_45")
    scene = build_scene(case)
    ode = ContactODE(scene, Candidate(0, wall=0), abrasion=True, use_force_limit=False)
    t = scene.tables
    m, y_eff = analytic.sphere_mass(D, RHO), analytic.youngs_eff(5e6, 0.45, 5e7, 0.3)
    g_eff = analytic.shear_eff(5e6, 0.45, 5e7, 0.3)
    beta = abs(math.log(0.7)) / math.sqrt(math.log(0.7) ** 2 + math.pi**2)
    for delta in (1e-9, 1e-6, 3e-4):
        c = hertz(
            np.array([delta]),
            np.array([0.0]),
            np.array([D / 2]),
            np.array([scene.particles.mass[0]]),
            t.youngs_eff[0:1, 1],
            t.shear_eff[0:1, 1],
            t.beta_eff[0:1, 1],
        )
        assert ode.kn1 * math.sqrt(delta) == approx(c.kn[0], rel=1e-14)
        assert ode.kt1 * math.sqrt(delta) == approx(c.kt[0], rel=1e-14)
        assert ode.gn1 * delta**0.25 == approx(c.gamman[0], rel=1e-14)
        assert ode.gt1 * delta**0.25 == approx(c.gammat[0], rel=1e-14)
        root = math.sqrt(D / 2 * delta)
        kn, kt = 4.0 / 3.0 * y_eff * root, 8.0 * g_eff * root
        assert c.kn[0] == approx(kn, rel=1e-13) and c.kt[0] == approx(kt, rel=1e-13)
        damping = 2.0 * math.sqrt(5.0 / 6.0) * beta
        assert c.gamman[0] == approx(damping * math.sqrt(2.0 * y_eff * root * m), rel=1e-13)
        assert c.gammat[0] == approx(damping * math.sqrt(kt * m), rel=1e-13)


def _rebound_error(result: Result, ref: ContactOutcome) -> float:
    v = result.scene.particles.v
    return float(np.linalg.norm(v - ref.velocity) / np.linalg.norm(ref.velocity))


def test_fixed_step_converges_at_second_order_for_a_smooth_impact() -> None:
    """An elastic Hertz impact on a wall (no damping: the force is C1 at the contact's
    start and end): the rebound velocity of velocity Verlet converges at order 2
    (measured 1.92, 1.95, 1.96 from t_c/100 to t_c/800). A head-on pair of equal
    spheres is symmetric and its leading error nearly cancels: there the error is
    small and irregular (order 1.2 to 1.5 from t_c/400 on)."""
    case = _impact(2.0, 1.0, wall=True, duration=1.3e-3)
    ref = converged(case, rtol=1e-13)
    per_contact = [100, 200, 400, 800]
    errors = []
    for n in per_contact:
        data = case.model_dump(by_alias=True, exclude_none=True)
        data["simulation"]["timestep"] = ref.contact_duration / n
        errors.append(_rebound_error(run_case(parse_case(data)), ref))
    order = -np.polyfit(np.log(per_contact), np.log(errors), 1)[0]
    assert 1.85 < order < 2.15, (order, errors)


def test_fixed_step_converges_to_it_for_a_damped_sliding_impact() -> None:
    """Damping (a force ~ delta^(1/4) at the contact's ends) and stick/slip switches cut
    the order to about 1 and make the error irregular (oblique_pw_45, relative rebound
    error 5.3e-5, 1.0e-4, 3.7e-5, 6.9e-6 at dt x 2, 1, 1/2, 1/4); the limit is the same."""
    name = "oblique_pw_45"
    ref = converged(variant(name))
    quarter = {"simulation.timestep": variant(name).simulation.timestep * 0.25}
    coarse = _rebound_error(run_named(name), ref)  # the case's own dt
    fine = _rebound_error(run_case(variant(name, **quarter)), ref)
    assert fine < coarse / 3
    assert fine < 2e-5


REFUSED = {
    "coating_moisture": "touch at once",  # two particles on one wall
    "pressed_sliding_pair": "touch at once",  # three bodies in contact
}


@pytest.mark.parametrize("name", FEW_BODIES)
def test_bundled_two_body_cases_run_or_are_refused_with_a_reason(name: str) -> None:
    case = variant(name)
    if name in REFUSED:
        with pytest.raises(UnsupportedCase, match=REFUSED[name]):
            converged(case)
        return
    out = converged(case)
    n = len(case.particles)
    assert out.velocity.shape == out.omega.shape == (n, 3)
    assert np.all(np.isfinite(out.velocity)) and np.all(np.isfinite(out.omega))
    assert out.contact_duration > 0.0 and out.max_overlap > 0.0
    for xi in (out.xi_erosive, out.xi_abrasive, out.attrition):
        assert xi.shape == (n,) and np.all(xi >= 0.0)
    assert np.allclose(out.xi_erosive + out.xi_abrasive, out.attrition, rtol=1e-12, atol=0)


def test_many_particles_are_refused() -> None:
    with pytest.raises(UnsupportedCase, match="particles: .* 6 particles"):
        converged(variant("newtons_cradle"))


def test_bad_method_is_refused() -> None:
    with pytest.raises(ValueError, match="method"):
        converged(variant("normal_pw"), method="Euler")


def test_walls_never_touched_are_allowed_and_a_touched_third_body_is_refused() -> None:
    far = {"walls": [{"type": 1, "plane": "zplane", "offset": -1.0}]}
    alone, with_wall = variant("headon_pp_elastic"), variant("headon_pp_elastic", **far)
    assert np.array_equal(converged(with_wall).velocity, converged(alone).velocity)
    # a wall in the way of the rebound: particle 1 reaches it after the pair's contact
    near = {"walls": [{"type": 1, "plane": "xplane", "offset": 0.0102}]}
    with pytest.raises(UnsupportedCase, match="touch after"):
        converged(variant("headon_pp_elastic", **near))


def test_free_flight_only() -> None:
    """No contact before the end: exact parabola, no first contact."""
    case = variant(
        "normal_pw",
        **{"particles[0].velocity": [0.1, 0.0, 1.0], "simulation.gravity": [0.0, 0.0, -9.81]},
    )
    out = converged(case)
    t = case.simulation.steps * case.simulation.timestep
    assert out.velocity[0] == approx([0.1, 0.0, 1.0 - 9.81 * t], rel=1e-15)
    assert math.isnan(out.restitution) and out.contact_duration == 0.0


# -- mass and size change ----------------------------------------------------------------

#: species_mass_size shortened: the sphere slides and loses its species (the cap) within
#: the run, at about 3 ms, so m and r change during the contact and then stop
MSZ = {"simulation.duration": 0.005, "interactions.1-1.abrasiveWearSeverity": 40.0}
NO_MASS = {"contact.settings.changeParticleMass": None}
NO_SIZE = {"contact.settings.changeParticleSize": None}
CHANGES = {"mass and size": {}, "size only": NO_MASS, "mass only": NO_SIZE}


@pytest.mark.rule("R14")
@pytest.mark.parametrize("changes", list(CHANGES.values()), ids=list(CHANGES))
def test_fixed_step_converges_with_mass_and_size_change(changes: dict[str, object]) -> None:
    """Fixed-step runs at dt, dt/2, dt/4, dt/8 approach the converged outcome, also in
    v_z, which only the change of mass or size sets moving (the centre follows the
    shrinking radius, the static overlap the falling weight); the change moves the
    outcome by far more than the finest step's error."""
    ref = converged(variant("species_mass_size", **MSZ, **changes))
    plain = converged(variant("species_mass_size", **MSZ, **NO_MASS, **NO_SIZE))
    dt = variant("species_mass_size").simulation.timestep
    errs, errs_z = [], []
    for factor in (1.0, 0.5, 0.25, 0.125):
        p = run_case(
            variant("species_mass_size", **MSZ, **changes, **{"simulation.timestep": dt * factor})
        ).scene.particles
        state, want = np.concatenate([p.v, p.omega]), np.concatenate([ref.velocity, ref.omega])
        errs.append(float(np.linalg.norm(state - want) / np.linalg.norm(want)))
        errs_z.append(abs(p.v[0, 2] - ref.velocity[0, 2]))
    assert errs[-1] < errs[0] / 5, errs
    assert all(b < a for a, b in zip(errs_z, errs_z[1:], strict=False)), errs_z
    assert errs_z[-1] < errs_z[0] / 4, errs_z
    assert abs(ref.velocity[0, 2] - plain.velocity[0, 2]) > 100 * errs_z[-1]
    if changes is not NO_SIZE:  # the lever arm shrinks: the spin-up is faster
        moved = np.concatenate([ref.velocity - plain.velocity, ref.omega - plain.omega])
        assert np.linalg.norm(moved) / np.linalg.norm(want) > 10 * errs[-1]


@pytest.mark.rule("R14", "R13")
@pytest.mark.parametrize("changes", list(CHANGES.values()), ids=list(CHANGES))
def test_mass_and_size_follow_the_attrition_at_the_end(changes: dict[str, object]) -> None:
    """The species (1e-6 kg) is gone: attrition = species0 / m0; then m = m0 (1 - a)
    and r = r0 (1 - a)^(1/3) for what changes, the initial value for what does not."""
    case = variant("species_mass_size", **MSZ, **changes)
    out, radius, mass = converged_bodies(case)
    p = case.particles[0]
    m0, r0 = analytic.sphere_mass(p.diameter, p.density), p.diameter / 2
    a = 1e-6 / m0
    assert out.attrition[0] == approx(a, rel=1e-12)
    want_m = m0 * (1 - a) if changes is not NO_MASS else m0
    want_r = r0 * (1 - a) ** (1 / 3) if changes is not NO_SIZE else r0
    assert mass[0] == approx(want_m, rel=1e-14)
    assert radius[0] == approx(want_r, rel=1e-14)


@pytest.mark.rule("R14")
def test_without_wear_mass_and_size_change_change_nothing() -> None:
    """Zero wear severities: with changeParticleMass/Size on the outcome is the one
    without them, in the converged mode and in the fixed-step run."""
    zero = {**MSZ, "interactions.1-1.abrasiveWearSeverity": 0.0}
    on, off = (
        variant("species_mass_size", **zero),
        variant("species_mass_size", **zero, **NO_MASS, **NO_SIZE),
    )
    a, b = converged(on), converged(off)
    assert np.array_equal(a.velocity, b.velocity) and np.array_equal(a.omega, b.omega)
    assert a.max_overlap == b.max_overlap and not a.attrition.any()
    quick = {**zero, "simulation.duration": 1e-3}
    p = run_case(variant("species_mass_size", **quick)).scene.particles
    q = run_case(variant("species_mass_size", **quick, **NO_MASS, **NO_SIZE))
    assert np.array_equal(p.v, q.scene.particles.v)
    assert np.array_equal(p.omega, q.scene.particles.omega)


@pytest.mark.rule("R14", "R7", "R1", "R2")
def test_erosion_that_shrinks_a_particle_out_of_touch_erodes_again() -> None:
    """R14: erosion at a contact's start shrinks the sphere, which then has to fly the
    radius change before it touches again, and erodes again: in the limit dt -> 0 a
    cascade at one approach speed (no gravity), a_{k+1} = a_k + xi(u, 2 r_k) with
    r_k = r0 (1 - a_k)^(1/3), until the species' cap."""
    u, a_e = 1.0, 1e-5
    changes = {
        "simulation.gravity": [0.0, 0.0, 0.0],
        "interactions.1-1.erosiveWearSeverity": a_e,
        "interactions.1-1.abrasiveWearSeverity": 0.0,
        "particles[0].position": [0.0, 0.0, 0.0051],
        "particles[0].velocity": [0.0, 0.0, -u],
    }
    case = variant("species_mass_size", **NO_MASS, **{**changes, "simulation.duration": 4e-3})
    out, radius, _ = converged_bodies(case)
    p = case.particles[0]
    m0, r0 = analytic.sphere_mass(p.diameter, p.density), p.diameter / 2
    cap, a, touches = 1e-6 / m0, 0.0, 0
    while a < cap:
        d = 2 * r0 * (1 - a) ** (1 / 3)
        a = min(cap, a + analytic.erosion_normal_impact(a_e, u, p.density, d))
        touches += 1
    assert touches > 2
    assert out.xi_erosive[0] == approx(cap, rel=1e-12)
    assert radius[0] == approx(r0 * (1 - cap) ** (1 / 3), rel=1e-14)
    assert out.restitution == approx(0.9, rel=1e-6)  # the contact that proceeds
    # the stepper resolves the cascade once u dt is below the radius change (~4e-7 m)
    short = variant(
        "species_mass_size",
        **NO_MASS,
        **{
            **changes,
            "simulation.duration": 2e-4,
            "simulation.timestep": 1e-7,
        },
    )
    fixed = run_case(short)
    assert len(fixed.impacts) == touches
    assert fixed.erosive[0] == approx(cap, rel=1e-12)


def test_pair_of_unequal_spheres_with_mass_and_size_change_converges() -> None:
    """oblique_pp_30 with a smaller second sphere, strong abrasion, mass and size change
    (each sphere its own R and m, R* and m* of both change): the fixed-step end state
    and attrition approach the converged ones, which the change moves far more."""
    s = "contact.settings."
    changes = {
        s + "changeParticleMass": "on",
        s + "changeParticleSize": "on",
        s + "useAttritionLimit": "on",
        "materials.1.attritionLimit": 0.5,
        "interactions.1-1.abrasiveWearSeverity": 3.0,
        "interactions.1-1.erosiveWearSeverity": 0.0,
        "particles[1].diameter": 0.008,
        "particles[1].position": [0.0047, 0.0, 0.0],
        "simulation.duration": 1.2e-3,
    }
    out, radius, mass = converged_bodies(variant("oblique_pp_30", **changes))
    off = {**changes, s + "changeParticleMass": "off", s + "changeParticleSize": "off"}
    plain = converged(variant("oblique_pp_30", **off))
    dt = variant("oblique_pp_30").simulation.timestep
    errs, errs_a = [], []
    for factor in (1.0, 0.5, 0.25):
        res = run_case(variant("oblique_pp_30", **changes, **{"simulation.timestep": dt * factor}))
        v = res.scene.particles.v
        errs.append(float(np.linalg.norm(v - out.velocity) / np.linalg.norm(out.velocity)))
        errs_a.append(float(np.max(np.abs(res.attrition - out.attrition))))
    assert errs[-1] < errs[0] / 4, errs
    assert all(b < a for a, b in zip(errs_a, errs_a[1:], strict=False)), errs_a
    moved = np.linalg.norm(out.velocity - plain.velocity) / np.linalg.norm(out.velocity)
    assert moved > 100 * errs[-1]
    m0 = np.array([analytic.sphere_mass(d, RHO) for d in (0.01, 0.008)])
    assert np.allclose(mass, m0 * (1 - out.attrition), rtol=1e-14, atol=0)
    assert np.allclose(radius, [0.005, 0.004] * np.cbrt(1 - out.attrition), rtol=1e-14, atol=0)


@pytest.mark.parametrize("law", ["hertz", "hooke"])
def test_changed_overlap_and_force_follow_refmodel_normal(law: str) -> None:
    """Mid-contact, at attrition a_i = min(A, room_i): the overlap is r_i(a_i) +
    r_j(a_j) - |x_i - x_j| and F_n is refmodel.contact.normal's law at the current R*
    and m* (r = r0 (1 - a)^(1/3), m = m0 (1 - a)), for both normal laws; the slip
    test's rate of mu|F_n|/kt (with the radii's and R*, m*'s rates) is its derivative."""
    s = "contact.settings."
    case = variant(
        "oblique_pp_30",
        **{
            "globals.characteristicVelocity": 2.0,
            "interactions.1-1.abrasiveWearSeverity": 50.0,
            "contact.normal": law,
            s + "changeParticleMass": "on",
            s + "changeParticleSize": "on",
            s + "useAttritionLimit": "on",
            "materials.1.attritionLimit": 0.5,
            "particles[1].diameter": 0.008,
            "particles[0].position": [-0.0049, 0.0, 0.0],
            "particles[1].position": [0.004, 0.0, 0.0],
        },
    )
    scene = build_scene(case)
    t = scene.tables
    for room in ((0.3, 0.3), (0.005, 0.3)):
        ode = ContactODE(
            scene,
            Candidate(0, 1),
            abrasion=True,
            use_force_limit=False,
            mass_change=True,
            size_change=True,
            attrition=(0.0, 0.0),
            room=room,
        )
        y = ode.state(Flight(scene), Candidate(0, 1))
        y[-1] = 0.01
        _, delta, vn, fn, _, _, _ = ode.eval(y)
        a = np.minimum(0.01, room)
        r = np.array([0.005, 0.004]) * (1 - a) ** (1 / 3)
        m = np.array([analytic.sphere_mass(d, RHO) for d in (0.01, 0.008)]) * (1 - a)
        assert delta == approx(r.sum() - 0.0089, rel=1e-9)
        args = (
            np.array([delta]),
            np.array([vn]),
            np.array([analytic.effective(*r)]),
            np.array([analytic.effective(*m)]),
            t.youngs_eff[0:1, 0],
        )
        if law == "hertz":
            want = hertz(*args, t.shear_eff[0:1, 0], t.beta_eff[0:1, 0])
        else:
            want = hooke(*args, t.restitution_log[0:1, 0], t.characteristic_velocity)
        assert fn == approx(float(want.fn[0]), rel=1e-12)
        assert vn != 0.0
        # the slip test's rate of c = mu|F_n|/kt, against central differences along dy/dt
        dy = np.array(ode.eval(y)[0])
        h = 1e-8
        c_plus, c_minus = ode.quantity(y + h * dy, 6), ode.quantity(y - h * dy, 6)
        cdot = float(np.linalg.norm(ode.vtr(y))) - ode.quantity(y, 5)  # s = 0: e along vtr
        assert cdot == approx((c_plus - c_minus) / (2 * h), rel=1e-6)
