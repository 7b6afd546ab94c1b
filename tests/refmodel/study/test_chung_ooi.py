"""Chung & Ooi (2011), "Benchmark tests for verifying discrete element modelling codes
at particle impact level", tests 1 to 4, on the bundled cases ``chung_ooi_*``.

The cases' own expected values (Hertz overlap, duration, force and rebound, erosion,
restitution) are their ``[[expect]]`` tables (tests/refmodel/study/test_expect.py). Here: sweeps
that vary the cases, against closed forms (refmodel.analytic) and, for the
restitution, a converged solution of the damped Hertz equation computed with SciPy.
Tolerances are what the cases' time steps (t_c / 300 ... t_c / 400) allow; each test
says where its error comes from.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import approx, case_dict, hertz_inputs, run_named, variant
from scipy.integrate import solve_ivp

from refmodel import analytic
from refmodel.integrate.results import Result
from refmodel.integrate.runner import run_case

# Test 4's sphere and contact (alumina on a rigid plane)
V4, D4, MU4, E4 = 3.9, 0.005, 0.092, 0.98


def _hertz_inputs(name: str) -> tuple[float, float, float, float, float]:
    """m* (kg), R* (m), Y* (Pa), approach speed (m/s) and the first sphere's mass (kg)
    of a one-sphere-on-a-wall or two-sphere case, from its file."""
    case = variant(name)
    p = case.bodies[0]
    if case.walls:
        v = abs(p.velocity[2])
    else:
        v = abs(p.velocity[0] - case.bodies[1].velocity[0])
    return (*hertz_inputs(case), v, analytic.sphere_mass(p.diameter, p.density))


ELASTIC = ["chung_ooi_1_glass_headon", "chung_ooi_2_al_plane"]


@pytest.mark.parametrize("name", ELASTIC)
def test_elastic_cases_resolve_their_one_contact(name: str) -> None:
    """Tests 1 and 2: the overlap, duration, largest force and rebound are the cases'
    ``[[expect]]`` entries (Hertz closed forms). Their tolerances hold because the time
    step is t_c/300 ... t_c/500, and there is one contact."""
    m_eff, r_eff, y_eff, v, _ = _hertz_inputs(name)
    result = run_named(name)
    tc = analytic.hertz_contact_time(m_eff, r_eff, y_eff, v)
    assert 300 <= tc / result.scene.dt <= 500
    assert len(np.flatnonzero(result.contact_steps)) == 1


@pytest.mark.rule("R1", "R2")
@pytest.mark.parametrize("name", [*ELASTIC, "chung_ooi_3_alumina_e"])
def test_normal_impact_erodes_once_at_the_approach_speed(name: str) -> None:
    """No force acts before the first contact, so the speed the model sees is the
    approach speed, exactly up to round-off."""
    _, _, _, v, _ = _hertz_inputs(name)
    result = run_named(name)
    p = case_dict(name)["particles"][0]
    severity = case_dict(name)["interactions"]["1-1" if "headon" in name else "1-2"]
    expected = analytic.erosion_normal_impact(
        severity["erosiveWearSeverity"], v, p["density"], p["diameter"]
    )
    assert len(result.impacts) == 1
    assert result.impacts[0].u == approx(v, rel=1e-12)
    assert result.erosive[0] == approx(expected, rel=1e-12)


def _converged_restitution(e: float) -> float:
    """The restitution of LIGGGHTS' damped Hertz contact (limitForce off) by a converged
    solution, independent of the model: in units where m* = 1, 4/3 Y* sqrt(R*) = 1 and
    the approach speed is 1, the stiffness is 3/2 x^(1/2) and the damping coefficient
    2 sqrt(5/6) |beta| sqrt(3/2 x^(1/2)) = sqrt(5) |beta| x^(1/4)."""
    log_e = math.log(e)
    beta = abs(log_e / math.sqrt(log_e**2 + math.pi**2))

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        x = max(y[0], 0.0)
        return [y[1], -(x**1.5) - math.sqrt(5.0) * beta * x**0.25 * y[1]]

    def parted(_t: float, y: np.ndarray) -> float:
        return float(y[0])

    parted.terminal = True  # type: ignore[attr-defined]
    parted.direction = -1  # type: ignore[attr-defined]
    sol = solve_ivp(
        rhs, (0.0, 50.0), [0.0, 1.0], method="DOP853", events=parted, rtol=1e-12, atol=1e-14
    )
    return float(-sol.y_events[0][0][1])


RESTITUTIONS = [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]


def test_damped_hertz_restitution_is_exactly_e_when_converged() -> None:
    """Test 3's reference. LIGGGHTS' damping (gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*),
    beta from e) is a linear spring-dashpot's rule applied to the Hertz tangent
    stiffness, so exactness is not obvious; scaling shows the restitution depends on
    beta alone, and the converged solution gives e itself to 1e-9 for every e."""
    got = np.array([_converged_restitution(e) for e in RESTITUTIONS])
    np.testing.assert_allclose(got, RESTITUTIONS, rtol=1e-9)


def _sweep_restitution(dt: float) -> np.ndarray:
    out = []
    for e in RESTITUTIONS:
        case = variant(
            "chung_ooi_3_alumina_e",
            **{"interactions.1-2.coefficientRestitution": e, "simulation.timestep": dt},
        )
        result = run_case(case, diagnostics=True)
        assert result.contact_steps[0] < result.scene.steps - 50  # it has left the plane
        out.append(result.scene.particles.v[0, 2] / 3.9)
    return np.array(out)


def test_restitution_sweep_gives_e_within_the_time_step_error() -> None:
    """Test 3: e from 0.2 to 1 at 3.9 m/s. The fixed step misses e by at most 3.4e-3
    (measured, at e = 0.2) at the case's t_c/305: the damping ~ delta^(1/4) is not
    smooth where the contact starts and ends, so the error is about first order in dt
    and largest for strong damping. Bounded by 5e-3; halving dt must shrink the worst."""
    dt = variant("chung_ooi_3_alumina_e").simulation.timestep
    coarse = _sweep_restitution(dt)
    deviation = np.abs(coarse / RESTITUTIONS - 1.0)
    assert deviation.max() <= 5e-3, deviation
    assert deviation[-1] <= 1e-6  # e = 1: no damping, only Verlet's energy error
    fine = _sweep_restitution(dt / 2)
    assert np.abs(fine / RESTITUTIONS - 1.0).max() < 0.75 * deviation.max()


ANGLES = np.arange(5.0, 86.0, 5.0)


@pytest.fixture(scope="module")
def oblique() -> tuple[np.ndarray, Result]:
    """Test 4's sweep in one run: one sphere an incidence, 3 diameters apart along y so
    that they never meet, each 5 steps above the plane."""
    base = case_dict("chung_ooi_4_alumina_oblique")
    dt = base["simulation"]["timestep"]
    theta = np.radians(ANGLES)
    sphere = base["particles"][0]
    spheres = [
        {
            **sphere,
            "position": [0.0, 3 * D4 * k, D4 / 2 + 5 * dt * V4 * math.cos(t)],
            "velocity": [V4 * math.sin(t), 0.0, -V4 * math.cos(t)],
        }
        for k, t in enumerate(theta)
    ]
    # the slowest normal approach (85 degrees) has the longest contact, about 500 steps
    case = variant(
        "chung_ooi_4_alumina_oblique", particles=spheres, **{"simulation.duration": 800 * dt}
    )
    result = run_case(case, diagnostics=True)
    assert np.all(result.contact_steps[-len(spheres) :] < 790)  # every one has left
    return theta, result


def _measured(theta: np.ndarray, result: Result) -> dict[str, np.ndarray]:
    p = result.scene.particles
    v_n, v_t = V4 * np.cos(theta), V4 * np.sin(theta)
    spin_speed = p.omega[:, 1] * D4 / 2  # omega r: the sphere moves +x over the plane z = 0
    return {
        "normal_restitution": p.v[:, 2] / v_n,
        "tangential_restitution": p.v[:, 0] / v_t,
        "contact_tangential_restitution": (p.v[:, 0] - spin_speed) / v_t,
        "spin": spin_speed / v_n,
        "rebound_tan": p.v[:, 0] / p.v[:, 2],
    }


def test_oblique_normal_restitution_is_unchanged_by_friction(
    oblique: tuple[np.ndarray, Result],
) -> None:
    """On a plane the normal and tangential motions decouple: e at every incidence,
    within test 3's time-step error."""
    got = _measured(*oblique)["normal_restitution"]
    np.testing.assert_allclose(got, E4, rtol=1e-3)


def test_oblique_gross_sliding_matches_rigid_body_theory(
    oblique: tuple[np.ndarray, Result],
) -> None:
    """Test 4, gross sliding (tan(theta) / (mu (1 + e)) >= 7/2): the full Coulomb impulse
    mu (1 + e) m v_n acts and the rigid-body closed forms hold. The centre's tangential
    restitution and the rebound angle agree to 1e-4 (measured 3e-5). The spin is lower
    by the lever arm R - delta/2 that LIGGGHTS uses for the torque (delta_max / 2R is
    1.4e-3 here; measured 1e-3): 2e-3, and so is the contact point's restitution."""
    theta, result = oblique
    chi = analytic.normalised_incidence(np.tan(theta), MU4, E4)
    sliding = chi >= analytic.OBLIQUE_SLIDING_FROM
    assert sliding.sum() >= 10  # 35 ... 85 degrees
    got = _measured(theta, result)
    want = analytic.oblique_rigid_rebound(np.tan(theta[sliding]), MU4, E4)
    np.testing.assert_allclose(
        got["tangential_restitution"][sliding], want.tangential_restitution, rtol=1e-4
    )
    # the normal restitution's own small error enters the angle: 1e-3 at 85 degrees
    np.testing.assert_allclose(
        got["rebound_tan"][sliding] * got["normal_restitution"][sliding] / E4,
        want.rebound_tan,
        rtol=1e-4,
    )
    np.testing.assert_allclose(got["spin"][sliding], want.spin, rtol=2e-3)
    np.testing.assert_allclose(
        got["contact_tangential_restitution"][sliding],
        want.contact_tangential_restitution,
        atol=2e-3,
    )


def test_oblique_sticking_regime_is_bounded_and_monotonic(
    oblique: tuple[np.ndarray, Result],
) -> None:
    """Below 7/2 the elastic contact's tangential compliance decides (Maw et al.; down to
    chi = 3.09 it still slides throughout, below it sticks: docs/model.md, "Fidelity"):
    no closed form, but bounds. Coulomb caps the tangential impulse at mu (1 + e) m v_n, so
    the spin stays below its sliding value and v_t' / v_t above 1 - 1/chi (LIGGGHTS'
    sticking damping may exceed the cap for a moment: 1e-3 of slack). The contact
    point's tangential velocity reverses at most fully, so that restitution lies in
    [-1, 1]. The rebound spin and angle grow with the incidence over the whole sweep."""
    theta, result = oblique
    got = _measured(theta, result)
    chi = analytic.normalised_incidence(np.tan(theta), MU4, E4)
    sticking = chi < analytic.OBLIQUE_SLIDING_FROM
    assert sticking.sum() >= 5  # 5 ... 30 degrees
    cap = analytic.SPHERE_SPIN_FACTOR * MU4 * (1 + E4)
    assert np.all(got["spin"][sticking] <= cap * (1 + 1e-3))
    assert np.all(got["tangential_restitution"][sticking] >= 1 - (1 + 1e-3) / chi[sticking])
    ec = got["contact_tangential_restitution"][sticking]
    assert np.all((ec >= -1.0) & (ec <= 1.0))
    assert ec.min() < 0.0  # the reversal that rigid-body theory cannot give
    assert np.all(np.diff(got["spin"]) > -1e-4 * cap)
    assert np.all(np.diff(got["rebound_tan"]) > 0.0)


@pytest.mark.rule("R3")
def test_oblique_sliding_abrasion_matches_closed_form(
    oblique: tuple[np.ndarray, Result],
) -> None:
    """Archard abrasion of a sliding impact: alpha_a times the integral of |F_n| times
    the slip. The sum the model takes, |F_n| |v_tr| dt a step, pairs the force at the
    step with the slip of the half step before (velocity Verlet's half-step velocities,
    as in LIGGGHTS). The slip falls at 7/2 mu F_n / m, so the sum overshoots by about
    dt/2 7/2 mu / m times the integral of F_n^2: first order in dt, 5e-3 measured at
    the edge of sliding (chi = 3.8) down to 2e-4 at 85 degrees, 3e-3 at the edge with
    dt halved. Bounded by 6e-3, and never below the closed form."""
    theta, result = oblique
    sliding = analytic.normalised_incidence(np.tan(theta), MU4, E4) >= analytic.OBLIQUE_SLIDING_FROM
    severity = case_dict("chung_ooi_4_alumina_oblique")["interactions"]["1-2"]
    m = analytic.sphere_mass(D4, 4000.0)
    want = [
        analytic.oblique_sliding_abrasion(
            severity["abrasiveWearSeverity"], m, V4 * math.cos(t), V4 * math.sin(t), MU4, E4
        )
        for t in theta[sliding]
    ]
    np.testing.assert_allclose(result.abrasive[sliding], want, rtol=6e-3)
    assert np.all(result.abrasive[sliding] >= want)
