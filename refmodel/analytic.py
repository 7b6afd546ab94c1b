"""Closed forms the tests hold the model against. They use nothing of the model.

- Elastic Hertz impact of two spheres (or a sphere and a plane, R_j = m_j = inf):
  delta_max = (15 m* v^2 / (16 Y* sqrt(R*)))^(2/5) and t_c = 2 I delta_max / v with
  I = int_0^1 dx / sqrt(1 - x^(5/2)) = (2/5) B(2/5, 1/2).
- LIGGGHTS' Hooke stiffness from the characteristic velocity vc, kn = 16/15 sqrt(R*) Y*
  (15 m* vc^2 / (16 sqrt(R*) Y*))^(1/5), and its undamped contact time pi sqrt(m* / kn).
- Erosion of one normal impact: alpha_e u^2 rho d.
- A sphere put down on a plane with speed v0 and no spin, under gravity g, with a
  rigid Coulomb contact of friction mu: it slides for 2 v0 / (7 mu g) over
  v0^2 / (7 mu g), ends rolling at 5 v0 / 7, and Archard abrasion with F_n = m g is
  alpha_a m v0^2 / (7 mu).
- The largest force of an elastic Hertz impact, 4/3 Y* sqrt(R*) delta_max^(3/2).
- The rigid-body (impulse) theory of a sphere's oblique impact on a plane with Coulomb
  friction, the reference of Chung & Ooi's (2011) test 4 in its gross-sliding regime.
- LIGGGHTS' damped Hooke impact, a linear spring-dashpot whose damping restitutes e:
  duration sqrt(m* / kn) sqrt(pi^2 + ln^2 e) and its largest overlap.
- The rebound of a central impact of rigid bodies with restitution e.
- The frictional heat LIGGGHTS reports for a sphere sliding into rolling.
- That sphere with LIGGGHTS' compliant contact: the lever arm R - delta/2, the damped
  spring's start and its ringing after the slip (docs/model.md, "Fidelity").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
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


def hooke_stiffness(m_eff: Any, r_eff: Any, y_eff: Any, vc: float) -> Any:
    """LIGGGHTS' Hooke stiffness kn (N/m) from the characteristic velocity vc (m/s):
    the one whose elastic overlap at vc equals Hertz' (16/15 sqrt(R*) Y* (15 m* vc^2 /
    (16 sqrt(R*) Y*))^(1/5)). Element-wise on arrays."""
    return (
        16
        / 15
        * np.sqrt(r_eff)
        * y_eff
        * (15 * m_eff * vc**2 / (16 * np.sqrt(r_eff) * y_eff)) ** 0.2
    )


def hooke_contact_time(m_eff: float, kn: float) -> float:
    """Duration (s) of an undamped Hooke impact: half a period, pi sqrt(m* / kn)."""
    return math.pi * math.sqrt(m_eff / kn)


def hooke_damping_ratio(e: float) -> float:
    """zeta (-) of LIGGGHTS' Hooke damping, gamma_n = 2 zeta sqrt(m* kn) with
    zeta = -ln e / sqrt(pi^2 + ln^2 e): the linear spring-dashpot that restitutes e."""
    log_e = math.log(e)
    return -log_e / math.sqrt(math.pi * math.pi + log_e * log_e)


def hooke_damped_contact_time(m_eff: float, kn: float, e: float) -> float:
    """Duration (s) of a Hooke impact with LIGGGHTS' damping for restitution e: half a
    damped period, pi / (w0 sqrt(1 - zeta^2)) = sqrt(m* / kn) sqrt(pi^2 + ln^2 e)."""
    log_e = math.log(e)
    return math.sqrt(m_eff / kn) * math.sqrt(math.pi * math.pi + log_e * log_e)


def hooke_damped_max_overlap(m_eff: float, kn: float, e: float, v: float) -> float:
    """Largest overlap (m) of that impact at approach speed v (m/s). The overlap is
    (v / wd) exp(-zeta w0 t) sin(wd t); it peaks where tan(wd t) = sqrt(1 - zeta^2) / zeta,
    at (v / w0) exp(-zeta / sqrt(1 - zeta^2) atan2(sqrt(1 - zeta^2), zeta))."""
    zeta = hooke_damping_ratio(e)
    root = math.sqrt(1.0 - zeta * zeta)
    w0 = math.sqrt(kn / m_eff)
    return v / w0 * math.exp(-zeta / root * math.atan2(root, zeta))


def central_rebound(
    m_i: float, m_j: float, v_i: ArrayLike, v_j: ArrayLike, normal: ArrayLike, e: float
) -> FloatArray:
    """Velocity (m/s) of body i after a central impact of rigid bodies with restitution
    e: the normal relative velocity reverses, scaled by e, and momentum is kept.
    ``normal`` is the unit vector from j to i; m_j = inf for a fixed wall (v_j = 0)."""
    vi, vj, n = (np.asarray(a, dtype=np.float64) for a in (v_i, v_j, normal))
    share = 1.0 if math.isinf(m_j) else m_j / (m_i + m_j)
    return vi - (1.0 + e) * share * float((vi - vj) @ n) * n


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


def slide_to_roll_speed(v0: float) -> float:
    """Speed (m/s) at which a sphere put down sliding at v0 without spin ends rolling:
    friction keeps m v - I omega / r, so v = v0 / (1 + 2/5) = 5 v0 / 7."""
    return 5.0 * v0 / 7.0


@dataclass(frozen=True)
class CompliantRoll:
    """How LIGGGHTS' compliant history contact shifts the rigid slide into rolling
    (:func:`slide_to_roll_compliant`): relative changes, dimensionless."""

    #: the abrasion's share of each cause: the lever arm R - delta/2, the damped
    #: spring's start, the spring's ringing after the slip (fully decayed)
    lever: float
    start: float
    ringing: float
    #: the abrasion over the rigid closed form's, and the rolling speed's and spin's
    abrasion: float
    speed: float
    spin: float


def slide_to_roll_compliant(
    mass: float,
    radius: float,
    g: float,
    mu: float,
    v0: float,
    delta: float,
    kt: float,
    gammat: float,
) -> CompliantRoll:
    """The slide into rolling (:func:`slide_to_roll_abrasion`) on LIGGGHTS' history
    contact at rest on a plane with static overlap delta (m), tangential stiffness kt
    (N/m) and damping gammat (N s/m), to first order in each cause (kg, m, m/s^2, m/s).

    - Lever arm: the contact point and the torque are at c = R - delta/2, so the slip
      falls at mu g kappa, kappa = 1 + 5/2 (c/R)^2 instead of 7/2; the abrasion scales
      as 7/2 / kappa, the rolling speed is v0 / (1 + 2/5 (R/c)^2) and the spin v / c.
    - Start: the spring starts empty and the contact sticks until kt |s| reaches
      mu F_n, s* = mu F_n / kt; meanwhile the damping gammat v_tr, uncapped by Coulomb,
      adds gammat s* to the impulse and the spring lacks about mu F_n s* / (2 v0). The
      slip is kappa J / m lower thereafter: the abrasion falls by 2 kappa J / (m v0).
    - Ringing: when the slip ends the spring still holds mu F_n, which rolling does not
      need; it rings at sqrt(kappa kt / m), damped at zeta = gammat sqrt(kappa) /
      (2 sqrt(kt m)), and the contact point moves while it rings: a path of
      s* (1 + q) / (1 - q), q = exp(-pi zeta / sqrt(1 - zeta^2)), abraded as well.

    The speed and spin keep m v c + I omega (any force at the contact point does),
    so only the lever arm moves them, once the ringing has died away."""
    fn = mass * g
    c = radius - 0.5 * delta
    kappa0 = OBLIQUE_SLIDING_FROM
    kappa = 1.0 + SPHERE_SPIN_FACTOR * (c / radius) ** 2
    s_star = mu * fn / kt
    impulse = s_star * (gammat - mu * fn / (2.0 * v0))
    zeta = gammat * math.sqrt(kappa) / (2.0 * math.sqrt(kt * mass))
    q = math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))
    lever = kappa0 / kappa - 1.0
    start = -2.0 * kappa * impulse / (mass * v0)
    ringing = s_star * (1.0 + q) / (1.0 - q) / slide_to_roll_distance(v0, mu, g)
    speed = (1.0 - 1.0 / kappa) / slide_to_roll_speed(1.0)
    return CompliantRoll(
        lever=lever,
        start=start,
        ringing=ringing,
        abrasion=(1.0 + lever) * (1.0 + start) + ringing,
        speed=speed,
        spin=speed * radius / c,
    )


def shear_eff(y_i: float, nu_i: float, y_j: float, nu_j: float) -> float:
    """G* (Pa) of LIGGGHTS' Hertz tangential stiffness kt = 8 G* sqrt(R* delta):
    1 / (2 (2 - nu_i)(1 + nu_i) / Y_i + 2 (2 - nu_j)(1 + nu_j) / Y_j)."""
    return 1.0 / (2.0 * (2.0 - nu_i) * (1.0 + nu_i) / y_i + 2.0 * (2.0 - nu_j) * (1.0 + nu_j) / y_j)


def slide_to_roll_heat(mass: float, v0: float, mu: float, g: float, kt: float, dt: float) -> float:
    """Frictional heat (J) that LIGGGHTS' history model reports for a sphere over its
    slip into rolling, with time step dt (s) and tangential stiffness kt (N/m).

    While the contact slides LIGGGHTS reports the power (Fs^2 - Ff^2) / (dt kt), Fs the
    trial shear force and Ff the Coulomb force mu F_n: with the shear along the slip
    speed s that is 2 mu F_n s + kt s^2 dt, and each surface takes half. The slip falls
    linearly from v0 to 0 over t_s = 2 v0 / (7 mu g), so the sphere's share integrates
    to mu m g v0 t_s / 2 + kt dt v0^2 t_s / 6: the energy friction dissipates, m v0^2 / 7,
    plus a term of first order in dt."""
    t_s = slide_to_roll_time(v0, mu, g)
    return mass * v0 * v0 / 7.0 + kt * dt * v0 * v0 * t_s / 6.0


def sphere_mass(diameter: float, density: float) -> float:
    """kg."""
    return density * math.pi * diameter**3 / 6.0


def hertz_max_force(m_eff: float, r_eff: float, y_eff: float, v: float) -> float:
    """Largest normal force (N) of an elastic Hertz impact at approach speed v (m/s):
    the Hertz law 4/3 Y* sqrt(R*) delta^(3/2) at the deepest overlap (the speed is zero
    there, so no damping term, and energy gives delta_max)."""
    delta = hertz_max_overlap(m_eff, r_eff, y_eff, v)
    return 4.0 / 3.0 * y_eff * math.sqrt(r_eff) * delta**1.5


#: A solid sphere's m r^2 / I: the factor by which a tangential impulse at its surface
#: changes the surface speed of spin (omega r) more than the centre's speed.
SPHERE_SPIN_FACTOR = 2.5
#: Normalised incidence tan(theta) / (mu (1 + e)) from which a rigid sphere slides
#: through the whole impact: the slip v_t - omega r falls by (1 + 5/2) per unit of the
#: tangential impulse over m, so it lasts while v_t >= 7/2 mu (1 + e) v_n.
OBLIQUE_SLIDING_FROM = 1.0 + SPHERE_SPIN_FACTOR

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ObliqueRebound:
    """Rebound of a sphere (no spin before) from an oblique impact on a fixed plane;
    every field an array over the incidences asked for, dimensionless."""

    #: v_t' / v_t of the centre
    tangential_restitution: FloatArray
    #: (v_t' - omega' r) / v_t, the contact point's tangential restitution
    contact_tangential_restitution: FloatArray
    #: omega' r / v_n, the rebound spin's surface speed over the normal approach speed
    spin: FloatArray
    #: tan of the rebound angle of the centre's velocity from the normal, v_t' / v_n'
    rebound_tan: FloatArray


def normalised_incidence(tan_theta: ArrayLike, mu: float, e: float) -> FloatArray:
    """tan(theta) / (mu (1 + e)) (-): theta the incidence from the normal, mu the
    friction coefficient, e the normal restitution."""
    return np.asarray(tan_theta, dtype=np.float64) / (mu * (1.0 + e))


def oblique_rigid_rebound(tan_theta: ArrayLike, mu: float, e: float) -> ObliqueRebound:
    """Rigid-body impulse theory of a solid sphere hitting a fixed plane at incidence
    theta (from the normal) with normal restitution e and Coulomb friction mu.

    The normal impulse is (1 + e) m v_n. The tangential impulse is at most
    mu (1 + e) m v_n; it takes v_t down by its value over m and omega r up by 5/2 of
    that. If the slip v_t - omega r outlasts the impact (normalised incidence
    chi = tan(theta) / (mu (1 + e)) >= 7/2, gross sliding) the full Coulomb impulse acts:

    - v_t' / v_t = 1 - 1 / chi,
    - (v_t' - omega' r) / v_t = 1 - 7 / (2 chi),
    - omega' r / v_n = 5/2 mu (1 + e),
    - tan(theta') = v_t' / (e v_n) = (tan(theta) - mu (1 + e)) / e.

    Below 7/2 the slip stops during the impact and the sphere leaves rolling:
    v_t' = omega' r = 5/7 v_t. That branch ignores the tangential compliance of real
    (and DEM) contacts, which reverses the slip; only the sliding branch is a closed
    form for them.
    """
    t = np.asarray(tan_theta, dtype=np.float64)
    chi = normalised_incidence(t, mu, e)
    sliding = chi >= OBLIQUE_SLIDING_FROM
    rolling = 1.0 / (1.0 + 1.0 / SPHERE_SPIN_FACTOR)  # 5/7
    with np.errstate(divide="ignore", invalid="ignore"):
        et = np.where(sliding, 1.0 - 1.0 / chi, rolling)
        ec = np.where(sliding, 1.0 - OBLIQUE_SLIDING_FROM / chi, 0.0)
    spin = np.where(sliding, SPHERE_SPIN_FACTOR * mu * (1.0 + e), rolling * t)
    return ObliqueRebound(
        tangential_restitution=et,
        contact_tangential_restitution=ec,
        spin=spin,
        rebound_tan=et * t / e,
    )


def oblique_sliding_abrasion(
    severity: float, mass: float, v_n: float, v_t: float, mu: float, e: float
) -> float:
    """Archard abrasion (volume fraction) of an impact that slides throughout, by
    rigid-body theory: alpha_a times the integral of |F_n| times the slip speed.

    With J(t) the normal impulse so far, the slip is v_t - 7/2 mu J / m, so the integral
    over dJ from 0 to J_end = (1 + e) m v_n is v_t J_end - 7/4 mu J_end^2 / m (N m).
    Speeds in m/s, mass in kg, severity in 1/(N m)."""
    j_end = (1.0 + e) * mass * v_n
    return severity * (v_t * j_end - 0.5 * OBLIQUE_SLIDING_FROM * mu * j_end * j_end / mass)
