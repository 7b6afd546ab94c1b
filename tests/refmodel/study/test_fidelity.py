"""Where the model departs from the rigid closed forms, and by how much (docs/model.md,
"Fidelity"): each gap explained, and held to its explained size against the converged
mode (the continuous model, solved to 1e-12: the fixed step's error kept out).

- ``slide_to_roll``: the lever arm R - delta/2, the damped spring's start and its
  ringing after the slip (analytic.slide_to_roll_compliant);
- the oblique band below gross sliding: Chung & Ooi's test 4 between the spring
  contact's edge of sliding and the rigid one (chi 3.1 to 7/2), where the sphere still
  slides throughout (the bundled sweep chung_ooi_4_chi holds every member to the
  converged mode: tests/refmodel/study/test_sweep_expect.py runs it).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import variant

from refmodel import analytic
from refmodel.integrate.converged import converged
from refmodel.integrate.outcome import ContactOutcome
from refmodel.integrate.runner import run_case
from refmodel.study.sweep.files import SWEEPS_DIR, load_sweep_file

# slide_to_roll's sphere: 10 mm, 2500 kg/m^3, put down at 0.5 m/s on its own material
R, RHO, V0, G, NU, E = 0.005, 2500.0, 0.5, 9.81, 0.45, 0.9
MASS = analytic.sphere_mass(2 * R, RHO)


def _compliant(y: float, mu: float) -> tuple[analytic.CompliantRoll, float]:
    """The explained shift of the sphere on material y (Pa), and its static overlap (m):
    LIGGGHTS' Hertz kt = 8 G* sqrt(R delta) and gammat = 2 sqrt(5/6) |beta| sqrt(kt m)
    (normal_model_hertz.h), beta = ln e / sqrt(ln^2 e + pi^2)."""
    delta = analytic.hertz_static_overlap(MASS * G, R, analytic.youngs_eff(y, NU, y, NU))
    kt = 8.0 * analytic.shear_eff(y, NU, y, NU) * math.sqrt(R * delta)
    beta = abs(math.log(E)) / math.hypot(math.log(E), math.pi)
    gammat = 2.0 * math.sqrt(5.0 / 6.0) * beta * math.sqrt(kt * MASS)
    return analytic.slide_to_roll_compliant(MASS, R, G, mu, V0, delta, kt, gammat), delta


def _sphere(y: float, mu: float, duration: float, dt: float = 1e-5) -> tuple[object, float]:
    delta = _compliant(y, mu)[1]
    case = variant(
        "slide_to_roll",
        **{
            "materials.1.youngsModulus": y,
            "interactions.1-1.coefficientFriction": mu,
            "simulation.duration": duration,
            "simulation.timestep": dt,
            "particles[0].position": [0.0, 0.0, R - delta],  # resting on the wall under m g
        },
    )
    return case, delta


def _gaps(out: ContactOutcome, mu: float) -> tuple[float, float, float]:
    """The abrasion, rolling speed and spin over the rigid closed forms', less 1."""
    rigid = analytic.slide_to_roll_abrasion(1e-3, MASS, V0, mu)
    v = analytic.slide_to_roll_speed(V0)
    return out.xi_abrasive[0] / rigid - 1, out.velocity[0, 0] / v - 1, out.omega[0, 1] * R / v - 1


@pytest.mark.parametrize("y", [5e6, 5e7, 5e8])
@pytest.mark.parametrize("mu", [0.15, 0.3, 0.4])
def test_slide_to_roll_gap_is_the_lever_arm_the_spring_start_and_its_ringing(
    y: float, mu: float
) -> None:
    """The gap to rigid Coulomb is three effects of different sign and power of Y:
    the lever arm (+5/7 delta/R, ~Y^(-2/3)), the damped spring's start (-, ~mu
    Y^(-1/3)), the ringing after the slip (+, ~mu^2 Y^(-2/3)); so it changes sign
    between 5e6 and 5e7 Pa and shrinks only as Y^(-1/3) beyond. Run until the ringing
    has died away (0.15 s after the slip: 13 of its decay times at 5e6 Pa), the
    converged mode's abrasion is the sum to 3.5e-6 (measured; second order in the
    causes, each up to 6e-3): 1e-5. The speed and spin follow the lever arm alone, to
    2e-9 (measured 4e-10). Without any one of the three terms the abrasion misses by
    3.7e-5 or more (the smallest: the ringing at 5e8 Pa, mu 0.15), 3.7 times the
    tolerance; a lever arm R - delta/4 fails every member."""
    explained, _ = _compliant(y, mu)
    case, _ = _sphere(y, mu, analytic.slide_to_roll_time(V0, mu, G) + 0.15)
    abrasion, speed, spin = _gaps(converged(case), mu)
    assert abrasion == pytest.approx(explained.abrasion - 1, abs=1e-5)
    assert speed == pytest.approx(explained.speed - 1, abs=2e-9)
    assert spin == pytest.approx(explained.spin - 1, abs=2e-9)


def test_the_slide_to_roll_case_gap_at_its_end_is_the_ringing_caught_mid_swing() -> None:
    """At the case's own end (0.06 s, 11.5 ms after the slip) the spring still rings:
    decay time 1 / (zeta omega) = 10 ms at 5e6 Pa. The speed and spin then swing about
    the lever arm's values, m v c + I omega kept: the centre's speed swings by -2/5 R/c
    of the spin's surface speed (to 1e-3), within the swing's envelope: the amplitude
    mu g / omega over 5/7 v0 (4.8e-3) at the end of the slip, times exp(-zeta omega t)
    (1.6e-3 at the end; 1.1e-3 measured, so the swing is caught at more than half of
    it)."""
    y, mu = 5e6, 0.3
    explained, delta = _compliant(y, mu)
    case, _ = _sphere(y, mu, 0.06)
    _, speed, spin = _gaps(converged(case), mu)
    c = R - delta / 2
    kappa = 1 + 2.5 * (c / R) ** 2
    # the swing about the lever arm's rolling state keeps m v c + I omega
    swing_v = speed - (explained.speed - 1)
    swing_w = spin - (explained.spin - 1)
    assert swing_v == pytest.approx(-0.4 * (R / c) * swing_w, rel=1e-3)
    kt = 8.0 * analytic.shear_eff(y, NU, y, NU) * math.sqrt(R * delta)
    omega_n = math.sqrt(kappa * kt / MASS)
    beta = abs(math.log(E)) / math.hypot(math.log(E), math.pi)
    zeta = math.sqrt(5.0 / 6.0) * beta * math.sqrt(kappa)
    t_after = 0.06 - analytic.slide_to_roll_time(V0, mu, G) * 3.5 / kappa
    envelope = (
        mu * G / omega_n / analytic.slide_to_roll_speed(V0) * math.exp(-zeta * omega_n * t_after)
    )
    assert 0.5 * envelope < abs(swing_v) <= envelope / math.sqrt(1 - zeta * zeta)


@pytest.mark.parametrize(("y", "dt"), [(5e6, 1e-5), (5e8, 1e-5), (5e8, 5e-6)])
def test_slide_to_roll_fixed_step_error_is_the_set_up_damping_kick(y: float, dt: float) -> None:
    """The fixed step's own error (against the converged mode) is the start's: LIGGGHTS
    evaluates the forces once before the first step with the spring still empty, so
    the contact sticks there and the damping gammat v0, uncapped by Coulomb, acts for
    the first half step: an impulse gammat v0 dt / 2 where the continuous contact has
    gammat s* (s* = mu F_n / kt, the spring's Coulomb length). The slip is then
    kappa / m times the difference lower, and the abrasion 2 kappa gammat (v0 dt / 2 -
    s*) / (m v0) lower: +7.7e-4 at 5e6 Pa (s* is longer than v0 dt / 2 there), -8.6e-3
    at 5e8 Pa, -4.0e-3 at dt / 2 (gammat grows as Y^(1/3), s* falls as Y^(-2/3): the
    gap of a stiff sphere at a fixed dt is this). The kick is the error to 2.2e-4 at
    dt = 1e-5 s and 9.8e-5 at 5e-6 (measured, the rest of the first-order error): 3e-4.
    The speed and spin do not feel it (a force at the contact point)."""
    mu = 0.3
    delta = _compliant(y, mu)[1]
    case, _ = _sphere(y, mu, 0.06)
    exact = converged(case).xi_abrasive[0]
    fixed, _ = _sphere(y, mu, 0.06, dt)
    error = run_case(fixed).abrasive[0] / exact - 1
    kt = 8.0 * analytic.shear_eff(y, NU, y, NU) * math.sqrt(R * delta)
    beta = abs(math.log(E)) / math.hypot(math.log(E), math.pi)
    gammat = 2.0 * math.sqrt(5.0 / 6.0) * beta * math.sqrt(kt * MASS)
    kappa = 1 + 2.5 * ((R - delta / 2) / R) ** 2
    kick = gammat * (V0 * dt / 2 - mu * MASS * G / kt)
    assert error == pytest.approx(-2 * kappa * kick / (MASS * V0), abs=3e-4)


# -- the oblique band below gross sliding ------------------------------------------------

MU4, E4, V4 = 0.092, 0.98, 3.9


def _band() -> list[tuple[float, ContactOutcome]]:
    """chung_ooi_4_chi's members from chi 3 to 3.5, each solved by the converged mode:
    (chi, outcome)."""
    sweep = load_sweep_file(SWEEPS_DIR / "chung_ooi_4_chi.toml")
    out = []
    for member, case in sweep.cases():
        chi = float(
            analytic.normalised_incidence(math.tan(math.radians(member.values[0])), MU4, E4)
        )
        if 2.99 < chi < 3.51:
            out.append((chi, converged(case)))
    return out


def test_the_spring_contact_slides_throughout_down_to_chi_3_1() -> None:
    """Between the spring contact's edge (chi = 3.09 to 3.10, 29.4 degrees) and the rigid
    one (7/2, 32.5 degrees), the contact slides throughout: the tangential impulse is
    mu times the normal one (to 1.0e-4 measured, the damped contact's floor: its net
    normal force turns attractive in the last instants; 2e-4 allowed), and the sliding
    formulas continued below 7/2 hold: the contact point's tangential restitution is
    1 - 7 / (2 chi) to 9e-4 (measured, the lever arm R - delta/2; 2e-3 allowed). Below
    the edge the contact sticks at its end and the impulse falls short (2.5e-3 at
    chi 3.05, 5.7e-3 at 3; more than 1e-3 asserted). The elastic estimate of the edge,
    chi_c = 7/2 - 2e / (3 kappa (1 + e)) with kappa = 2 (1 - nu) / (2 - nu) (notebook
    04), is 3.121, just above it: the damping lengthens the Coulomb spring."""
    band = _band()
    assert len(band) == 8
    for chi, out in band:
        v_t, v_n = (
            V4 * math.sin(math.atan(chi * MU4 * (1 + E4))),
            V4 * math.cos(math.atan(chi * MU4 * (1 + E4))),
        )
        ratio = (v_t - out.velocity[0, 0]) / (MU4 * (v_n + out.velocity[0, 2]))
        if chi >= 3.09:
            assert ratio == pytest.approx(1.0, abs=2e-4), chi
            assert out.tangential_restitution == pytest.approx(1 - 3.5 / chi, abs=2e-3), chi
        else:
            assert ratio < 1.0 - 1e-3, chi
    kappa = 2 * (1 - 0.23) / (2 - 0.23)
    chi_c = 3.5 - 2 * E4 / (3 * kappa * (1 + E4))
    assert 3.10 < chi_c < 3.15
    assert np.isclose(math.degrees(math.atan(3.5 * MU4 * (1 + E4))), 32.52, atol=5e-3)
