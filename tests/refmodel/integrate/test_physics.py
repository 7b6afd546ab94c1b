"""The model against closed forms and conservation laws (refmodel.analytic, never the
model's own output). What a bundled case's run must give lives in its file's
``[[expect]]`` tables (tests/refmodel/study/test_expect.py); these tests vary cases or follow a run
through time."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import (
    approx,
    free_flight_contact,
    hertz_inputs,
    mechanical_energy,
    run_named,
    variant,
)

from refmodel import analytic
from refmodel.case.files import parse_case
from refmodel.case.model import Case
from refmodel.integrate.converged import converged
from refmodel.integrate.results import Result
from refmodel.integrate.runner import run_case

Y, NU, RHO, D = 5.0e6, 0.45, 2500.0, 0.01
EPS = float(np.finfo(float).eps)


def _two_spheres(
    v: float, restitution: float, steps_per_contact: int, wall: bool
) -> tuple[dict, float]:
    """A head-on impact at approach speed v, time step t_c / steps_per_contact."""
    m = analytic.sphere_mass(D, RHO)
    y_eff = analytic.youngs_eff(Y, NU, Y, NU)
    m_eff = m if wall else m / 2
    r_eff = D / 2 if wall else D / 4
    tc = analytic.hertz_contact_time(m_eff, r_eff, y_eff, v)
    dt = tc / steps_per_contact
    gap = 20 * v * dt  # a few steps of free flight first
    sphere = {"type": 1, "diameter": D, "density": RHO}
    if wall:
        particles = [{**sphere, "position": [0, 0, D / 2 + gap], "velocity": [0, 0, -v]}]
        walls = [{"type": 1, "plane": "zplane", "offset": 0.0}]
    else:
        particles = [
            {**sphere, "position": [-(D + gap) / 2, 0, 0], "velocity": [v / 2, 0, 0]},
            {**sphere, "position": [(D + gap) / 2, 0, 0], "velocity": [-v / 2, 0, 0]},
        ]
        walls = []
    data = {
        "name": "impact",
        # damping lengthens the contact: run well past the elastic duration
        "simulation": {"timestep": dt, "duration": 1.6 * tc, "output_every": 1000},
        "contact": {"normal": "hertz", "tangential": "history/attrition"},
        "materials": {"1": {"youngsModulus": Y, "poissonsRatio": NU}},
        "interactions": {
            "1-1": {
                "coefficientRestitution": restitution,
                "coefficientFriction": 0.3,
                "abrasiveWearSeverity": 0.0,
                "erosiveWearSeverity": 1.0e-7,
            }
        },
        "particles": particles,
        "walls": walls,
    }
    return data, tc


def _approach(result: Result, wall: bool) -> float:
    v = result.scene.particles.v
    return float(abs(v[0, 2])) if wall else float(abs(v[1, 0] - v[0, 0]))


@pytest.mark.parametrize("wall", [False, True], ids=["particle-particle", "particle-wall"])
def test_elastic_hertz_impact_matches_closed_form(wall: bool) -> None:
    v = 2.0
    data, tc = _two_spheres(v, restitution=1.0, steps_per_contact=2000, wall=wall)
    result = run_case(parse_case(data), diagnostics=True)
    m = analytic.sphere_mass(D, RHO)
    y_eff = analytic.youngs_eff(Y, NU, Y, NU)
    m_eff, r_eff = (m, D / 2) if wall else (m / 2, D / 4)
    touching = np.flatnonzero(result.contact_steps)
    assert len(touching) == 1
    k = touching[0]
    duration = result.contact_steps[k] * result.scene.dt
    assert duration == approx(tc, rel=1.0 / 2000)  # whole steps: one of 2000 (measured 0)
    delta_max = analytic.hertz_max_overlap(m_eff, r_eff, y_eff, v)
    # measured at t_c/2000: the largest sampled overlap 1.2e-7 off, the rebound 8.3e-12
    assert result.max_overlap[k] == approx(delta_max, rel=1e-6)
    assert _approach(result, wall) == approx(v, rel=5e-11)


@pytest.mark.parametrize("restitution", [0.3, 0.5, 0.9])
def test_damped_hertz_gives_the_restitution_asked_for(restitution: float) -> None:
    """LIGGGHTS' damping makes the binary restitution exactly e (physics-facts); a fixed
    step misses it by the time-step error only."""
    v = 2.0
    data, _ = _two_spheres(v, restitution, steps_per_contact=2000, wall=False)
    result = run_case(parse_case(data), diagnostics=True)
    assert result.contact_steps[0] < result.scene.steps - 20  # the spheres have parted
    assert _approach(result, wall=False) / v == pytest.approx(restitution, rel=2e-3)


@pytest.mark.rule("R1", "R2")
def test_erosion_of_a_normal_impact_is_ghadiri_zhang_for_the_speed_seen() -> None:
    """Two spheres of different size and density: each erodes by alpha_e u^2 rho d with
    its own density and diameter from the case file, and u the approach speed: nothing
    acts before the contact, so the half-step velocity the model sees (R1) is the
    initial relative velocity, 1.5 - (-1.0) m/s along the line of centres."""
    case = variant("headon_pp_damped")
    touch = free_flight_contact(case)
    assert touch.u == 2.5
    result = run_named("headon_pp_damped")
    (impact,) = result.impacts
    assert impact.u == approx(touch.u, rel=1e-15)
    severity = case.interactions["1-1"].erosive_wear_severity
    assert severity is not None
    for k, xi in ((impact.i, impact.xi_i), (impact.j, impact.xi_j)):
        body = case.bodies[k]
        expected = analytic.erosion_normal_impact(severity, touch.u, body.density, body.diameter)
        assert xi == approx(expected, rel=1e-12)
        assert result.erosive[k] == approx(expected, rel=1e-12)


@pytest.mark.rule("R1", "R2")
def test_erosion_of_an_oblique_pair_takes_the_normal_of_its_first_step_in_contact() -> None:
    """oblique_pp_30: u is the relative velocity's component along the line of centres at
    the first step in contact (R1), which free flight gives from the initial state: the
    step (116) and the normal there. Both spheres erode with it, once."""
    case = variant("oblique_pp_30")
    touch = free_flight_contact(case)
    result = run_named("oblique_pp_30")
    (impact,) = result.impacts
    assert impact.step == touch.step
    assert impact.u == approx(touch.u, rel=1e-12)
    # 2 m/s at 30 degrees from the initial line of centres, which has turned by 0.33
    # degrees when they touch (a sideways drift of 5.8e-5 m over 0.01 m)
    assert touch.u == approx(2.0 * math.cos(math.radians(30.33)), rel=1e-4)
    severity = case.interactions["1-1"].erosive_wear_severity
    assert severity is not None
    for k, body in enumerate(case.bodies):
        expected = analytic.erosion_normal_impact(severity, touch.u, body.density, body.diameter)
        assert result.erosive[k] == approx(expected, rel=1e-12)


@pytest.mark.rule("R1")
def test_erosion_happens_once_per_contact() -> None:
    result = run_named("normal_pw")
    assert len(result.impacts) == 1
    assert result.contact_steps[0] > 100  # a long contact, eroded on its first step only


@pytest.mark.rule("R3")
def test_sliding_into_rolling_abrasion_matches_closed_form() -> None:
    result = run_named("slide_to_roll")
    p = result.scene.particles
    v0, mu, severity = 0.5, 0.3, 1.0e-3
    expected = analytic.slide_to_roll_abrasion(severity, analytic.sphere_mass(0.01, 2500.0), v0, mu)
    assert result.abrasive[0] == pytest.approx(expected, rel=5e-3)
    assert result.erosive[0] == 0.0
    # it ends rolling at 5/7 v0: m v - I w / r is conserved by the contact
    assert p.v[0, 0] == pytest.approx(5 * v0 / 7, rel=2e-3)


@pytest.mark.rule("R3")
def test_both_spheres_of_a_pair_lose_the_same_abrasive_fraction() -> None:
    """oblique_pp_30 with a smaller, denser second sphere: both lose alpha_a |F_n| ds a
    step whatever their size (the seed's formula has none), bit for bit the same, and
    the sum over the contact is the converged mode's integral of alpha_a |F_n| |vtr| dt
    to the fixed step's first-order error (2e-4 measured at this dt, 1e-4 at dt / 2)."""
    smaller = {
        "particles[1].diameter": 0.008,
        "particles[1].density": 3000.0,
        "particles[1].position": [0.00405, 0.0, 0.0],
    }
    case = variant("oblique_pp_30", **smaller)
    result = run_case(case)
    assert result.abrasive[0] > 0.0 and result.abrasive[0] == result.abrasive[1]
    limit = converged(case).xi_abrasive
    np.testing.assert_allclose(result.abrasive, limit, rtol=5e-4, atol=0.0)


G = 9.81  # m/s^2, heating_sliding's gravity


def _resting_slider(**changes: object) -> Case:
    """heating_sliding without friction and without damping (mu = 0, e = 1), put down at
    its Hertz static overlap: it slides at 0.5 m/s with no spin, pressed by m g, as long
    as nothing changes its mass (wear severities and settings from ``changes``)."""
    base = variant("heating_sliding")
    m_eff, r_eff, y_eff = hertz_inputs(base)
    delta = analytic.hertz_static_overlap(m_eff * G, r_eff, y_eff)
    return variant(
        "heating_sliding",
        **{
            "interactions.1-1.coefficientFriction": 0.0,
            "interactions.1-1.coefficientRestitution": 1.0,
            "contact.settings.heating_tangential_history": None,
            "particles[0].position": [0.0, 0.0, 0.005 - delta],
            **changes,
        },
    )


@pytest.mark.rule("R9", "R3")
def test_no_wear_in_the_set_up_evaluation() -> None:
    """The force evaluation before step 1 counts no wear. A frictionless sphere resting
    on a wall and sliding at vx = 0.5 m/s is pressed by exactly m g (no damping, and the
    static overlap), so each of the N steps abrades alpha_a m g vx dt: N of them, where
    counting the set-up too would make N + 1 (1e-3 more here). A contact present at the
    start erodes at step 1, with u the initial normal speed: without damping the set-up
    force is m g, and the first half kick leaves v_z as it was."""
    steps, dt, severity = 1000, 1.0e-5, 1.0e-3
    m = analytic.sphere_mass(0.01, 2500.0)
    common = {
        "interactions.1-1.abrasiveWearSeverity": severity,
        "interactions.1-1.erosiveWearSeverity": 1.0e-7,
        "simulation.duration": steps * dt,
    }
    resting = run_case(_resting_slider(**common))
    assert resting.abrasive[0] == approx(steps * severity * m * G * 0.5 * dt, rel=1e-9)
    vz = -0.005  # slow enough to stay in contact: it oscillates about the static overlap
    moving = run_case(_resting_slider(**common, **{"particles[0].velocity": [0.5, 0.0, vz]}))
    (impact,) = moving.impacts
    assert impact.step == 1 and impact.u == approx(-vz, rel=1e-12)
    expected = analytic.erosion_normal_impact(1.0e-7, -vz, 2500.0, 0.01)
    assert moving.erosive[0] == approx(expected, rel=1e-12)


@pytest.mark.rule("R8")
def test_attrition_flux_is_the_step_loss_over_the_time_step() -> None:
    """attritionFlux is this step's loss over dt, zero on a step without wear. A normal
    impact on a wall erodes in one step, the first in contact, which free flight gives:
    there the flux is Ghadiri-Zhang at the approach speed over dt. The other steps in
    contact abrade by round-off only (a central contact's |vtr| <= 2 eps |vn|, docs/
    model.md), and the steps out of contact not at all. A frictionless sphere sliding
    at its static overlap abrades alpha_a m g vx a second."""
    case = variant(
        "normal_pw",
        **{"particles[0].position": [0.0, 0.0, 0.0052003], "simulation.output_every": 1},
    )
    touch = free_flight_contact(case)
    assert touch.step is not None
    result = run_case(case)
    s, dt = result.samples, case.simulation.timestep
    assert s.step == list(range(case.simulation.steps + 1))
    flux = np.asarray(s.flux)[:, 0]
    erosion = analytic.erosion_normal_impact(2.0e-7, touch.u, 2500.0, 0.01)
    assert flux[touch.step] == approx(erosion / dt, rel=1e-12)
    apart = np.asarray(s.x)[:, 0, 2] > 0.005  # the gap to the wall is open
    assert np.all(flux[apart] == 0.0) and apart[: touch.step].all() and apart[-1]
    m_eff, r_eff, y_eff = hertz_inputs(case)
    round_off = 4 * EPS * 1.0e-3 * touch.u * analytic.hertz_max_force(m_eff, r_eff, y_eff, touch.u)
    others = np.delete(flux, touch.step)
    assert np.all((others >= 0.0) & (others <= round_off))
    # the running total is the compensated sum of the steps' losses (docs/model.md)
    assert result.attrition[0] == approx(math.fsum(flux * dt), rel=4 * EPS)
    slider = run_case(
        _resting_slider(
            **{"interactions.1-1.abrasiveWearSeverity": 1.0e-3, "simulation.duration": 0.002}
        )
    )
    m = analytic.sphere_mass(0.01, 2500.0)
    np.testing.assert_allclose(
        np.asarray(slider.samples.flux)[1:, 0], 1.0e-3 * m * G * 0.5, rtol=1e-9, atol=0.0
    )


@pytest.mark.rule("R7", "R14", "R3")
def test_fractions_are_of_the_initial_volume() -> None:
    """Fractions of the initial volume add up (R7). The frictionless sphere sliding at
    vx on its static overlap, with changeParticleMass on: its weight falls with the
    attrition, m = m0 (1 - a) (R14), and each step loses alpha_a m g vx dt of the
    initial volume, so da/dt = k (1 - a), k = alpha_a m0 g vx, and a = 1 - exp(-k t):
    0.3935 at k t = 1/2. Were the fractions of the current volume, each step would
    remove (1 - a) of that, and a = 1 - 1 / (1 + k t) = 0.3333. The undamped contact
    follows the falling weight with a small oscillation (3e-4 measured)."""
    k, duration = 10.0, 0.05  # 1/s, s
    m0 = analytic.sphere_mass(0.01, 2500.0)
    case = _resting_slider(
        **{
            "interactions.1-1.abrasiveWearSeverity": k / (m0 * G * 0.5),
            "contact.settings.changeParticleMass": "on",
            "contact.settings.useAttritionLimit": "on",
            "materials.1.attritionLimit": 0.9,
            "simulation.duration": duration,
            "simulation.output_every": 1000,
        }
    )
    result = run_case(case)
    a = result.attrition[0]
    assert a == approx(1.0 - math.exp(-k * duration), rel=2e-3)
    assert result.scene.particles.mass[0] == approx(m0 * (1.0 - a), rel=1e-12)


def test_slip_lasts_as_long_as_the_closed_form() -> None:
    result = run_named("slide_to_roll")
    s = result.samples
    r = result.scene.particles.radius[0]
    slip = np.array([v[0, 0] - om[0, 1] * r for v, om in zip(s.v, s.omega, strict=True)])
    t = np.asarray(s.step) * result.scene.dt
    t_end = t[np.argmax(slip < 1e-3 * slip[0])]
    assert t_end == pytest.approx(analytic.slide_to_roll_time(0.5, 0.3, 9.81), rel=0.02)


DISSIPATIVE = [
    "headon_pp_damped",
    "oblique_pp_30",
    "normal_pw",
    "oblique_pw_45",
    "slide_to_roll",
    "pressed_sliding_pair",
    "velocity_limit_below",
]


@pytest.mark.parametrize("name", DISSIPATIVE)
def test_no_energy_gain_in_dissipative_cases(name: str) -> None:
    result = run_named(name)
    e0 = mechanical_energy(result, 0)
    energies = np.array([mechanical_energy(result, n) for n in range(len(result.samples.step))])
    assert np.all(energies <= e0 * (1 + 1e-9) + 1e-15), energies.max() - e0
    assert energies[-1] < e0
