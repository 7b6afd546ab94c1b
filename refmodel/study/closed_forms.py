"""Named closed forms of a case, the ``closed_form:NAME`` sources of ``[[expect]]``.

Each one computes, from the case's inputs alone and through refmodel.analytic, what one
quantity of its run should be. They use nothing of the model (no scene, no stepper):
the free flight to the first contact is solved here, from the case's positions,
velocities and gravity. A closed form that does not apply to a case (a damped contact
for an elastic formula, gravity where it assumes none ...) raises NotApplicable, which
says why. Units: SI.

``particle`` below is the 0-based index of a body in ``Case.bodies``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from refmodel import analytic
from refmodel.case.expectations import CLOSED_FORM_QUANTITIES
from refmodel.case.fields import Effect
from refmodel.case.model import Case
from refmodel.case.tables import Interaction
from refmodel.contact import hertz, hooke

Vector = NDArray[np.float64]
_V = ("vx", "vy", "vz")


class NotApplicable(ValueError):
    """The closed form does not describe this case; the message says why."""


@dataclass(frozen=True)
class ClosedForm:
    """A named closed form: the quantities it gives, what its value is (the closed-form
    table of cases/README.md, refmodel.study.expect_tables.closed_form_table) and how it is computed
    (``compute(case, quantity, particle)``, particle None for quantities of the contact
    or the scene)."""

    name: str
    quantities: frozenset[str]
    summary: str
    compute: Callable[[Case, str, int | None], float]


# -- free flight to the first contact ---------------------------------------------------


@dataclass(frozen=True)
class Touch:
    """A contact of particle i (touches' argument) that free flight from the start leads to."""

    time: float  # s from the start (0 for bodies touching at the start)
    j: int | None  # the partner particle, or None for a wall
    wall: int | None  # the wall's index
    normal: Vector  # unit, from the partner to particle i
    speed: float  # normal approach speed (m/s), >= 0 when approaching
    m_eff: float  # kg
    r_eff: float  # m
    y_eff: float  # Pa
    g_eff: float  # Pa, G* of the tangential stiffness
    interaction: Interaction


def _first_root(a: float, b: float, c: float) -> float | None:
    """The smallest t >= 0 with a t^2 + b t + c = 0 (c > 0: not touching at 0), or None."""
    if a == 0.0:
        return -c / b if b < 0.0 else None
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return None
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))  # no cancellation
    roots = sorted(r for r in (q / a, c / q if q != 0.0 else math.inf) if r >= 0.0)
    return roots[0] if roots and math.isfinite(roots[0]) else None


def touches(case: Case, i: int) -> list[Touch]:
    """Every contact of particle i that free flight from the start reaches."""
    bodies, g = case.bodies, np.array(case.simulation.gravity)
    p = bodies[i]
    mat_i = case.material(p.type)
    m_i = case_mass(case, i)
    x_i, v_i = np.array(p.position), np.array(p.velocity)
    out = []

    def touch(
        t: float,
        j: int | None,
        wall: int | None,
        normal: Vector,
        speed: float,
        m_eff: float,
        r_eff: float,
        t_j: int,
    ) -> Touch:
        mat_j = case.material(t_j)
        args = (
            mat_i.youngs_modulus,
            mat_i.poissons_ratio,
            mat_j.youngs_modulus,
            mat_j.poissons_ratio,
        )
        return Touch(
            t,
            j,
            wall,
            normal,
            speed,
            m_eff,
            r_eff,
            analytic.youngs_eff(*args),
            analytic.shear_eff(*args),
            case.interaction(p.type, t_j),
        )

    for j, q in enumerate(bodies):
        if j == i:
            continue
        d0 = x_i - np.array(q.position)  # gravity moves both alike: d is linear in t
        dv = v_i - np.array(q.velocity)
        reach = p.radius + q.radius
        c = float(d0 @ d0) - reach * reach
        t = 0.0 if c <= 0.0 else _first_root(float(dv @ dv), 2.0 * float(d0 @ dv), c)
        if t is None:
            continue
        d = d0 + dv * t
        n = d / np.linalg.norm(d)
        m_j = case_mass(case, j)
        out.append(
            touch(
                t,
                j,
                None,
                n,
                -float(dv @ n),
                analytic.effective(m_i, m_j),
                analytic.effective(p.radius, q.radius),
                q.type,
            )
        )
    for k, w in enumerate(case.walls):
        a = w.axis
        side = 1.0 if x_i[a] >= w.offset else -1.0
        h0 = side * (x_i[a] - w.offset) - p.radius
        t = 0.0 if h0 <= 0.0 else _first_root(0.5 * side * g[a], side * v_i[a], h0)
        if t is None:
            continue
        n = np.zeros(3)
        n[a] = side
        speed = -side * (v_i[a] + g[a] * t)
        out.append(touch(t, None, k, n, speed, m_i, p.radius, w.type))
    return out


def first_touch(case: Case, particle: int | None = None) -> Touch:
    """The first contact of ``particle`` (or of the scene) in free flight from the start."""
    n = len(case.bodies)
    found = [c for i in (range(n) if particle is None else [particle]) for c in touches(case, i)]
    if not found:
        raise NotApplicable("free flight from the start reaches no contact")
    return min(found, key=lambda c: c.time)


def case_mass(case: Case, i: int) -> float:
    """kg, of body i at the start."""
    p = case.bodies[i]
    return analytic.sphere_mass(p.diameter, p.density)


def _elastic_hertz(case: Case, touch: Touch, name: str) -> None:
    # the closed forms describe one law each: the case's model must be that one
    if case.contact.normal_model is not hertz.MODEL:
        raise NotApplicable(
            f"{name} is the Hertz law's; the case's normal model is {case.contact.normal}"
        )
    e = touch.interaction.coefficient_restitution
    if e != 1.0:
        raise NotApplicable(f"{name} is elastic; the contact's coefficientRestitution is {e:g}")
    if touch.speed <= 0.0:
        raise NotApplicable(f"{name} needs an impact; the first contact starts at rest")


def _hooke(case: Case, touch: Touch, name: str) -> float:
    """kn (N/m) of a Hooke impact."""
    vc = case.globals.characteristic_velocity
    if case.contact.normal_model is not hooke.MODEL or vc is None:
        raise NotApplicable(f"{name} is the Hooke law's; the case's is {case.contact.normal}")
    if touch.speed <= 0.0:
        raise NotApplicable(f"{name} needs an impact; the first contact starts at rest")
    return float(analytic.hooke_stiffness(touch.m_eff, touch.r_eff, touch.y_eff, vc))


def _no_gravity(case: Case, name: str) -> None:
    if any(case.simulation.gravity):
        raise NotApplicable(
            f"{name} assumes no gravity; the case has {list(case.simulation.gravity)} m/s^2"
        )


def _wears(case: Case, effect: Effect) -> bool:
    return case.contact.tangential_model.wears and case.effect_allowed(effect)


# -- the closed forms -------------------------------------------------------------------


def _hertz_contact_time(case: Case, _q: str, _p: int | None) -> float:
    c = first_touch(case)
    _elastic_hertz(case, c, "hertz_contact_time")
    return analytic.hertz_contact_time(c.m_eff, c.r_eff, c.y_eff, c.speed)


def _hertz_max_overlap(case: Case, _q: str, _p: int | None) -> float:
    c = first_touch(case)
    _elastic_hertz(case, c, "hertz_max_overlap")
    return analytic.hertz_max_overlap(c.m_eff, c.r_eff, c.y_eff, c.speed)


def _hertz_max_force(case: Case, _q: str, particle: int | None) -> float:
    assert particle is not None
    c = first_touch(case, particle)
    _elastic_hertz(case, c, "hertz_max_force")
    _no_gravity(case, "hertz_max_force")
    return analytic.hertz_max_force(c.m_eff, c.r_eff, c.y_eff, c.speed)


def _hooke_contact_time(case: Case, _q: str, _p: int | None) -> float:
    c = first_touch(case)
    kn = _hooke(case, c, "hooke_contact_time")
    return analytic.hooke_damped_contact_time(c.m_eff, kn, c.interaction.coefficient_restitution)


def _hooke_max_overlap(case: Case, _q: str, _p: int | None) -> float:
    c = first_touch(case)
    kn = _hooke(case, c, "hooke_max_overlap")
    e = c.interaction.coefficient_restitution
    return analytic.hooke_damped_max_overlap(c.m_eff, kn, e, c.speed)


def _coefficient_restitution(case: Case, _q: str, _p: int | None) -> float:
    c = first_touch(case)
    if c.speed <= 0.0:
        raise NotApplicable(
            "coefficient_restitution needs an impact; the first contact starts at rest"
        )
    return c.interaction.coefficient_restitution


_COMPONENT = {"vx": 0, "vy": 1, "vz": 2, "omegax": 0, "omegay": 1, "omegaz": 2}


def _central_rebound(case: Case, quantity: str, particle: int | None) -> float:
    assert particle is not None
    _no_gravity(case, "central_rebound")
    c = first_touch(case, particle)
    bodies = case.bodies
    v_i = np.array(bodies[particle].velocity)
    v_j = np.zeros(3) if c.j is None else np.array(bodies[c.j].velocity)
    v_rel = v_i - v_j
    tangential = v_rel - float(v_rel @ c.normal) * c.normal
    if np.linalg.norm(tangential) > 1e-12 * np.linalg.norm(v_rel) or c.speed <= 0.0:
        raise NotApplicable(
            "central_rebound needs a central impact (no tangential relative velocity)"
        )
    m_j = math.inf if c.j is None else case_mass(case, c.j)
    e = c.interaction.coefficient_restitution
    after = analytic.central_rebound(case_mass(case, particle), m_j, v_i, v_j, c.normal, e)
    return float(after[_COMPONENT[quantity]])


@dataclass(frozen=True)
class _Slide:
    v0: Vector  # m/s, in the wall's plane
    normal: Vector  # unit, from the wall to the sphere
    mass: float
    radius: float
    g: float  # m/s^2, along -normal
    touch: Touch


def _slide(case: Case, particle: int | None, name: str) -> _Slide:
    """A sphere put down on a plane wall, sliding without spin, under gravity normal to it."""
    assert particle is not None
    p = case.bodies[particle]
    c = first_touch(case, particle)
    gravity = np.array(case.simulation.gravity)
    g = float(-gravity @ c.normal)
    v0 = np.array(p.velocity)
    if c.wall is None or c.time != 0.0:
        raise NotApplicable(f"{name}: the particle must rest on a wall at the start")
    if g <= 0.0 or np.linalg.norm(gravity + g * c.normal) > 1e-12 * g:
        raise NotApplicable(f"{name}: gravity must press the particle onto the wall, normally")
    if abs(float(v0 @ c.normal)) > 1e-12 * np.linalg.norm(v0) or any(p.omega):
        raise NotApplicable(f"{name}: the particle must slide along the wall without spin")
    return _Slide(v0, c.normal, case_mass(case, particle), p.radius, g, c)


def _slide_to_roll_speed(case: Case, quantity: str, particle: int | None) -> float:
    s = _slide(case, particle, "slide_to_roll_speed")
    v = s.v0 * (analytic.slide_to_roll_speed(1.0))
    # rolling: the contact point at -r n is at rest, v = r omega x n
    state = v if quantity.startswith("v") else np.cross(s.normal, v) / s.radius
    return float(state[_COMPONENT[quantity]])


def _slide_to_roll_abrasion(case: Case, _q: str, particle: int | None) -> float:
    s = _slide(case, particle, "slide_to_roll_abrasion")
    inter = s.touch.interaction
    severity = inter.abrasive_wear_severity or 0.0
    if not _wears(case, "abrasion"):
        return 0.0
    weight = s.mass * s.g
    if case.contact.settings.on("use_force_limit"):
        limit = inter.force_limit or 0.0
        if abs(limit - weight) < 0.01 * weight:
            raise NotApplicable(
                "slide_to_roll_abrasion: forceLimit is within 1 % of the "
                "weight, which the normal force only approximates"
            )
        if weight < limit:
            return 0.0
    mu = inter.coefficient_friction
    return analytic.slide_to_roll_abrasion(severity, s.mass, float(np.linalg.norm(s.v0)), mu)


def _slide_to_roll_heat(case: Case, _q: str, particle: int | None) -> float:
    s = _slide(case, particle, "slide_to_roll_heat")
    if not case.contact.settings.on("heating_tangential_history") or not case.effect_allowed(
        "heating"
    ):
        raise NotApplicable("slide_to_roll_heat needs heating_tangential_history on")
    c = s.touch
    delta = analytic.hertz_static_overlap(s.mass * s.g, c.r_eff, c.y_eff)
    kt = 8.0 * c.g_eff * math.sqrt(c.r_eff * delta)  # LIGGGHTS' Hertz kt at rest
    mu = c.interaction.coefficient_friction
    return analytic.slide_to_roll_heat(
        s.mass, float(np.linalg.norm(s.v0)), mu, s.g, kt, case.simulation.timestep
    )


def _erosion_normal_impact(case: Case, _q: str, particle: int | None) -> float:
    assert particle is not None
    c = first_touch(case, particle)
    if not _wears(case, "erosion"):
        return 0.0
    u = max(c.speed, 0.0)
    if case.contact.settings.on("use_velocity_limit"):
        limit = c.interaction.velocity_limit or 0.0
        if abs(u - limit) < 1e-6 * limit:
            raise NotApplicable(
                "erosion_normal_impact: the approach speed is the "
                "velocityLimit to 1e-6; the run's rounding decides"
            )
        if u <= limit:
            return 0.0
    p = case.bodies[particle]
    severity = c.interaction.erosive_wear_severity or 0.0
    return analytic.erosion_normal_impact(severity, u, p.density, p.diameter)


def _oblique_gross_sliding(case: Case, quantity: str, particle: int | None) -> float:
    """analytic.oblique_rigid_rebound's sliding branch, as the vectors and spin of the
    case's sphere: one sphere without spin, a resting wall, no gravity."""
    name = "oblique_gross_sliding"
    _no_gravity(case, name)
    i = 0 if particle is None else particle
    c = first_touch(case, i)
    body = case.bodies[i]
    if len(case.bodies) != 1 or c.wall is None:
        raise NotApplicable(f"{name} is of one sphere and a wall")
    if any(case.walls[c.wall].velocity) or any(body.omega):
        raise NotApplicable(f"{name} needs a wall at rest and a sphere without spin")
    e, mu = c.interaction.coefficient_restitution, c.interaction.coefficient_friction or 0.0
    n = np.asarray(c.normal, dtype=float)
    v = np.asarray(body.velocity, dtype=float)
    v_t = v - float(v @ n) * n
    slip = float(np.linalg.norm(v_t))
    if c.speed <= 0.0 or mu <= 0.0:
        raise NotApplicable(f"{name} needs an impact with friction")
    tan_theta = slip / c.speed
    if analytic.normalised_incidence(tan_theta, mu, e) < analytic.OBLIQUE_SLIDING_FROM:
        raise NotApplicable(f"{name}: tan(angle) / (mu (1 + e)) is below 7/2, the contact sticks")
    rebound = analytic.oblique_rigid_rebound(tan_theta, mu, e)
    if quantity == "tangential_restitution":  # of the contact point, as outcome.measure
        return float(rebound.contact_tangential_restitution)
    t = v_t / slip
    if quantity in _V:
        after = float(rebound.tangential_restitution) * v_t + e * c.speed * n
        return float(after[_COMPONENT[quantity]])
    # the spin turns about n x t, the sense the sphere rolls in along t
    spin = float(rebound.spin) * c.speed / body.radius
    return float(spin * np.cross(n, t)[_COMPONENT[quantity]])


def _attrition_cap(case: Case, quantity: str, particle: int | None) -> float:
    """The bound the particle's attrition reaches, and its coating, species, mass and
    radius there."""
    assert particle is not None
    p, s = case.bodies[particle], case.contact.settings
    mat = case.material(p.type)
    m0 = case_mass(case, particle)
    coating0 = case.initial_coating(particle)
    bounds = case.attrition_bounds(particle, m0)
    if s.on("coating_attrition") and case.effect_allowed("coating"):
        liquid, most = p.surface_liquid_content or 0.0, mat.max_moisture or 0.0
        if most > 0.0 and liquid >= most:  # a wet coating does not wear
            bounds.append(0.0)
    species = s.coating_species_name
    if not bounds:
        raise NotApplicable("attrition_cap: the particle's attrition has no bound")
    a = min(bounds)
    if quantity == "attrition":
        return a
    if quantity == "coating":
        return coating0 - a
    if quantity == "species_mass":
        if species is None:
            raise NotApplicable("attrition_cap: species_mass needs coatingSpeciesName")
        return p.species_mass[species] - a * m0
    if quantity == "mass":
        shrinks = s.on("change_particle_mass") and case.effect_allowed("mass_change")
        return m0 * (1.0 - a) if shrinks else m0
    shrinks = s.on("change_particle_size") and case.effect_allowed("size_change")
    return p.radius * (1.0 - a) ** (1.0 / 3.0) if shrinks else p.radius


def _initial_momentum(case: Case, quantity: str, _p: int | None) -> float:
    _no_gravity(case, "initial_momentum")
    if case.walls:
        raise NotApplicable("initial_momentum: walls take momentum; the case has walls")
    axis = "xyz".index(quantity[-1])
    return math.fsum(case_mass(case, i) * b.velocity[axis] for i, b in enumerate(case.bodies))


def _initial_kinetic_energy(case: Case, _q: str, _p: int | None) -> float:
    _no_gravity(case, "initial_kinetic_energy")
    terms = []
    for i, b in enumerate(case.bodies):
        m = case_mass(case, i)
        terms.append(0.5 * m * float(np.dot(b.velocity, b.velocity)))
        terms.append(0.2 * m * b.radius * b.radius * float(np.dot(b.omega, b.omega)))
    return math.fsum(terms)


def _form(name: str, summary: str, compute: Callable[[Case, str, int | None], float]) -> ClosedForm:
    """The closed form ``name`` of the case format's vocabulary, with the quantities the
    vocabulary says it gives (refmodel.case.expectations.CLOSED_FORM_QUANTITIES)."""
    return ClosedForm(name, CLOSED_FORM_QUANTITIES[name], summary, compute)


def _registry(*forms: ClosedForm) -> dict[str, ClosedForm]:
    found = {f.name: f for f in forms}
    if set(found) != set(CLOSED_FORM_QUANTITIES):  # every name of the vocabulary, once
        raise RuntimeError(
            f"closed forms {sorted(found)} are not those the case format names, "
            f"{sorted(CLOSED_FORM_QUANTITIES)}"
        )
    return found


#: Every closed form an ``[[expect]]`` entry may name, by name.
CLOSED_FORMS: dict[str, ClosedForm] = _registry(
    _form(
        "hertz_contact_time",
        "elastic Hertz impact: 2 I δ_max / v, I = (2/5) B(2/5, 1/2), at the first contact's "
        "approach speed v",
        _hertz_contact_time,
    ),
    _form(
        "hertz_max_overlap",
        "(15 m* v² / (16 Y* √R*))^(2/5)",
        _hertz_max_overlap,
    ),
    _form(
        "hertz_max_force",
        "4/3 Y* √R* δ_max^(3/2) (no gravity)",
        _hertz_max_force,
    ),
    _form(
        "hooke_contact_time",
        "LIGGGHTS' damped Hooke: √(m*/k_n) √(π² + ln² e)",
        _hooke_contact_time,
    ),
    _form(
        "hooke_max_overlap",
        "its largest overlap, (v/ω₀) exp(−ζ/√(1−ζ²) atan2(√(1−ζ²), ζ))",
        _hooke_max_overlap,
    ),
    _form(
        "coefficient_restitution",
        "the contact's `coefficientRestitution`: LIGGGHTS' damping restitutes e exactly "
        "(Hertz and Hooke)",
        _coefficient_restitution,
    ),
    _form(
        "central_rebound",
        "a rigid central impact with restitution e: momentum kept, the normal relative "
        "velocity reversed and scaled by e (no gravity, no tangential relative velocity)",
        _central_rebound,
    ),
    _form(
        "slide_to_roll_speed",
        "a sphere put down sliding on a plane wall without spin, under gravity normal to it, "
        "ends rolling at 5/7 v0 with ω = n × v / r",
        _slide_to_roll_speed,
    ),
    _form(
        "slide_to_roll_abrasion",
        "Archard over that slip, α_a m v0² / (7 μ); 0 if `useForceLimit` and the weight is "
        "below `forceLimit`",
        _slide_to_roll_abrasion,
    ),
    _form(
        "slide_to_roll_heat",
        "the heat LIGGGHTS reports over that slip, m v0² / 7 + k_t Δt v0² t_s / 6 "
        "(docs/model.md, R15)",
        _slide_to_roll_heat,
    ),
    _form(
        "erosion_normal_impact",
        "Ghadiri & Zhang α_e u² ρ d with the particle's own ρ and d, u the normal approach "
        "speed of its first contact; 0 at or below `velocityLimit`",
        _erosion_normal_impact,
    ),
    _form(
        "oblique_gross_sliding",
        "a sphere without spin hits a resting wall at angle θ from the normal and slides "
        "throughout (tan θ ≥ 7/2 μ (1 + e)): v_t' = v_t − μ (1 + e) v_n, v_n' = e v_n, "
        "ω' = 5 μ (1 + e) v_n / (2 R) about n × t, contact-point e_t = 1 − 7 μ (1 + e) / "
        "(2 tan θ) (no gravity)",
        _oblique_gross_sliding,
    ),
    _form(
        "attrition_cap",
        "the bound the particle's attrition reaches (the least of `attritionLimit`, times the "
        "coating with `coatingAttrition`; the coating; the species over m0; 0 for a coating "
        "held by `maxMoisture`), and the coating, species, mass m0 (1 − a) and radius "
        "r0 (1 − a)^(1/3) left there",
        _attrition_cap,
    ),
    _form(
        "initial_momentum",
        "the momentum at the start: kept without walls and gravity",
        _initial_momentum,
    ),
    _form(
        "initial_kinetic_energy",
        "the energy at the start: kept by elastic contacts without friction work, without gravity",
        _initial_kinetic_energy,
    ),
)


def evaluate(name: str, case: Case, quantity: str, particle: int | None) -> float:
    """Closed form ``name`` of ``quantity`` (of body index ``particle``) for ``case``."""
    form = CLOSED_FORMS[name]
    if quantity not in form.quantities:
        raise NotApplicable(f"{name} gives {', '.join(sorted(form.quantities))}, not {quantity}")
    return form.compute(case, quantity, particle)
