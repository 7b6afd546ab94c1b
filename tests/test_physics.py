"""The model against closed forms and conservation laws (refmodel.analytic, never the
model's own output). What a bundled case's run must give lives in its file's
``[[expect]]`` tables (tests/test_expect.py); these tests vary cases or follow a run
through time."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import mechanical_energy, run_named

from refmodel import analytic
from refmodel.case import parse_case
from refmodel.integrate import Result, run_case

Y, NU, RHO, D = 5.0e6, 0.45, 2500.0, 0.01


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
    assert duration == pytest.approx(tc, rel=1e-3)
    delta_max = analytic.hertz_max_overlap(m_eff, r_eff, y_eff, v)
    assert result.max_overlap[k] == pytest.approx(delta_max, rel=1e-3)
    assert _approach(result, wall) == pytest.approx(v, rel=1e-6)


@pytest.mark.parametrize("restitution", [0.3, 0.5, 0.9])
def test_damped_hertz_gives_the_restitution_asked_for(restitution: float) -> None:
    """LIGGGHTS' damping makes the binary restitution exactly e (physics-facts); a fixed
    step misses it by the time-step error only."""
    v = 2.0
    data, _ = _two_spheres(v, restitution, steps_per_contact=2000, wall=False)
    result = run_case(parse_case(data), diagnostics=True)
    assert result.contact_steps[0] < result.scene.steps - 20  # the spheres have parted
    assert _approach(result, wall=False) / v == pytest.approx(restitution, rel=2e-3)


def test_erosion_happens_once_per_contact() -> None:
    result = run_named("normal_pw")
    assert len(result.impacts) == 1
    assert result.contact_steps[0] > 100  # a long contact, eroded on its first step only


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
