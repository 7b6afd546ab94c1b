"""Closed forms the tests hold the model against. They use nothing of the model.

- Elastic Hertz impact of two spheres (or a sphere and a plane, R_j = m_j = inf):
  delta_max = (15 m* v^2 / (16 Y* sqrt(R*)))^(2/5) and t_c = 2 I delta_max / v with
  I = int_0^1 dx / sqrt(1 - x^(5/2)) = (2/5) B(2/5, 1/2).
- Erosion of one normal impact: alpha_e u^2 rho d.
- A sphere put down on a plane with speed v0 and no spin, under gravity g, with a
  rigid Coulomb contact of friction mu: it slides for 2 v0 / (7 mu g) over
  v0^2 / (7 mu g), ends rolling at 5 v0 / 7, and Archard abrasion with F_n = m g is
  alpha_a m v0^2 / (7 mu).
"""

from __future__ import annotations

import math

from scipy.special import beta as beta_function


def effective(a: float, b: float) -> float:
    """a b / (a + b), with b = inf giving a (a wall's radius or mass)."""
    return a if math.isinf(b) else a * b / (a + b)


def youngs_eff(y_i: float, nu_i: float, y_j: float, nu_j: float) -> float:
    """Y* of two elastic bodies, Pa."""
    return 1.0 / ((1.0 - nu_i * nu_i) / y_i + (1.0 - nu_j * nu_j) / y_j)


HERTZ_DURATION_INTEGRAL = 0.4 * float(beta_function(0.4, 0.5))


def hertz_max_overlap(m_eff: float, r_eff: float, y_eff: float, v: float) -> float:
    """Maximum overlap (m) of an elastic Hertz impact at normal approach speed v (m/s)."""
    return (15.0 * m_eff * v * v / (16.0 * y_eff * math.sqrt(r_eff))) ** 0.4


def hertz_contact_time(m_eff: float, r_eff: float, y_eff: float, v: float) -> float:
    """Duration (s) of an elastic Hertz impact at normal approach speed v (m/s)."""
    return 2.0 * HERTZ_DURATION_INTEGRAL * hertz_max_overlap(m_eff, r_eff, y_eff, v) / v


def hertz_static_overlap(force: float, r_eff: float, y_eff: float) -> float:
    """Overlap (m) at which the Hertz force 4/3 Y* sqrt(R*) delta^(3/2) equals ``force`` (N)."""
    return (3.0 * force / (4.0 * y_eff * math.sqrt(r_eff))) ** (2.0 / 3.0)


def erosion_normal_impact(severity: float, u: float, density: float, diameter: float) -> float:
    """Ghadiri & Zhang erosive volume fraction of one impact."""
    return severity * u * u * density * diameter


def slide_to_roll_distance(v0: float, mu: float, g: float) -> float:
    """Slip distance (m) of a sphere sliding into rolling on a plane."""
    return v0 * v0 / (7.0 * mu * g)


def slide_to_roll_time(v0: float, mu: float, g: float) -> float:
    """Slip duration (s) of a sphere sliding into rolling on a plane."""
    return 2.0 * v0 / (7.0 * mu * g)


def slide_to_roll_abrasion(severity: float, mass: float, v0: float, mu: float) -> float:
    """Archard abrasion (volume fraction) over the slip, with F_n = m g."""
    return severity * mass * v0 * v0 / (7.0 * mu)


def sphere_mass(diameter: float, density: float) -> float:
    """kg."""
    return density * math.pi * diameter**3 / 6.0
