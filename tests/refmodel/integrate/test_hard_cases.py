"""Hard cases: scenes at the edges of the model's ranges (issue 6).

Stiffness from below the smallest modulus LIGGGHTS accepts to 1e12 Pa, restitution and
friction at their bounds, grazing impacts, approach speeds from 1e-9 to 100 m/s,
particles from 1 um to 1 m, size and density ratios far from one, the limits hit
exactly, wear that exhausts a cap inside one step, contacts without shear, a sphere
resting on a wall for a million steps, overlapping starts and time steps far too
large for the contact.

Every scene goes through :func:`check_invariants`, which runs it twice and asserts:
every output finite (and no floating-point division by zero or invalid operation on
the way); no energy gain beyond the integrator's error where the model dissipates;
attrition monotone in time and within its cap; coating and species mass never
negative; momentum conserved without walls and gravity; the same output, bit for
bit, from the same input. Expectations come from the closed forms of
``refmodel.analytic`` and from physics, never from the model's own output.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from conftest import approx, initial_momentum, mechanical_energy
from hypothesis import given, settings
from hypothesis import strategies as st

from harness.engines.liggghts.limits import LIGGGHTS_3_8
from refmodel import analytic
from refmodel.case.errors import CaseError
from refmodel.case.fields import MAX_INITIAL_OVERLAP, sphere_mass
from refmodel.case.files import parse_case
from refmodel.case.model import Case
from refmodel.integrate.results import Result
from refmodel.integrate.runner import run_case

#: LIGGGHTS' own bounds (not the model's): the scenes below go past them on purpose
MIN_YOUNGS_MODULUS = LIGGGHTS_3_8.min_youngs_modulus
MIN_RESTITUTION = LIGGGHTS_3_8.restitution[0]

NU = 0.3
#: Steps per elastic Hertz contact time in the scenes built here.
STEPS_PER_CONTACT = 100
#: Velocity Verlet's energy error for a contact resolved by dt: (omega dt)^2 / 4 of
#: a linear spring, with omega dt = pi dt / t_c, times a safety factor of 4.
VERLET_ENERGY_TOL = (math.pi / STEPS_PER_CONTACT) ** 2
EPS = float(np.finfo(float).eps)


# -- scene builders ------------------------------------------------------------------


def material(youngs: float = 5e6, nu: float = NU, **extra: Any) -> dict[str, Any]:
    """A [materials] entry; ``youngs`` in Pa."""
    return {"youngsModulus": youngs, "poissonsRatio": nu, **extra}


def interaction(
    e: float = 0.9, mu: float = 0.3, abrasive: float = 0.0, erosive: float = 0.0, **extra: Any
) -> dict[str, Any]:
    """An [interactions] entry; severities in 1/(N m) and 1/(Pa m)."""
    return {
        "coefficientRestitution": e,
        "coefficientFriction": mu,
        "abrasiveWearSeverity": abrasive,
        "erosiveWearSeverity": erosive,
        **extra,
    }


@dataclass
class Impact:
    """A sphere (type 1, diameter ``d`` m, density ``rho`` kg/m^3) thrown at ``speed``
    m/s, ``angle`` degrees from the normal, onto a zplane wall (type 2) or onto a
    second sphere at rest (``d2``, ``rho2``, type 2) below it."""

    d: float = 0.01
    rho: float = 2500.0
    speed: float = 1.0
    angle: float = 0.0
    d2: float | None = None  # None: a wall
    rho2: float = 2500.0
    youngs: float = 5e6
    youngs2: float | None = None  # default: youngs
    e: float = 0.9
    mu: float = 0.3
    abrasive: float = 0.0
    erosive: float = 0.0
    settings: dict[str, str] | None = None
    extra: dict[str, Any] | None = None  # merged into every interaction
    extra_material: dict[str, Any] | None = None  # merged into every material
    gravity: float = 0.0  # m/s^2 along -z
    contacts: float = 2.5  # run length after the touch, in contact times
    steps_per_contact: int = STEPS_PER_CONTACT

    @property
    def normal_speed(self) -> float:
        return self.speed * math.cos(math.radians(self.angle))

    def hertz(self) -> tuple[float, float, float]:
        """(m*, R*, Y*) of the contact, analytic (a wall: the sphere's own m and R)."""
        y2 = self.youngs if self.youngs2 is None else self.youngs2
        y_eff = analytic.youngs_eff(self.youngs, NU, y2, NU)
        r1 = 0.5 * self.d
        m1 = analytic.sphere_mass(self.d, self.rho)
        if self.d2 is None:
            return m1, r1, y_eff
        r_eff = analytic.effective(r1, 0.5 * self.d2)
        m_eff = analytic.effective(m1, analytic.sphere_mass(self.d2, self.rho2))
        return m_eff, r_eff, y_eff

    def contact_time(self) -> float:
        """Elastic Hertz contact time (s) of the normal approach, analytic."""
        return analytic.hertz_contact_time(*self.hertz(), self.normal_speed)

    def case(self) -> dict[str, Any]:
        t_c = self.contact_time()
        dt = t_c / self.steps_per_contact
        vn = self.normal_speed
        gap = 1.5 * vn * dt  # touches in the second step
        r1 = 0.5 * self.d
        a = math.radians(self.angle)
        velocity = [self.speed * math.sin(a), 0.0, -vn]
        steps = 2 + math.ceil(self.contacts * self.steps_per_contact)
        y2 = self.youngs if self.youngs2 is None else self.youngs2
        extra_m = self.extra_material or {}

        def inter() -> dict[str, Any]:
            return interaction(self.e, self.mu, self.abrasive, self.erosive, **(self.extra or {}))

        data: dict[str, Any] = {
            "name": "hard_scene",
            "simulation": {
                "timestep": dt,
                "duration": steps * dt,
                "gravity": [0.0, 0.0, -self.gravity],
                "output_every": 1,
            },
            "contact": {"settings": dict(self.settings or {})},
            "materials": {"1": material(self.youngs, **extra_m), "2": material(y2, **extra_m)},
            "interactions": {"1-1": inter(), "1-2": inter(), "2-2": inter()},
            "particles": [],
        }
        first = {"type": 1, "diameter": self.d, "density": self.rho, "velocity": velocity}
        if self.d2 is None:
            first["position"] = [0.0, 0.0, r1 + gap]
            data["walls"] = [{"type": 2, "plane": "zplane", "offset": 0.0}]
            data["particles"] = [first]
        else:
            r2 = 0.5 * self.d2
            # above the partner's centre when it touches, whatever the tangential speed
            first["position"] = [-2.0 * dt * velocity[0], 0.0, r2 + r1 + gap]
            second = {"type": 2, "diameter": self.d2, "density": self.rho2, "position": [0.0] * 3}
            data["particles"] = [first, second]
        return data


# -- the invariants --------------------------------------------------------------------


SAMPLE_FIELDS = (
    "x",
    "v",
    "omega",
    "radius",
    "mass",
    "attrition",
    "flux",
    "erosive",
    "abrasive",
    "heating_power",
)


def _run_strict(case: Case, diagnostics: bool = False, allow_unresolved: bool = False) -> Result:
    """One run; ``diagnostics`` adds the contact diagnostics (steps in contact,
    largest overlap); ``allow_unresolved`` runs a tunnelling scene instead of refusing it."""
    # a division by zero or an invalid operation anywhere is a failure, not a NaN later
    with np.errstate(divide="raise", invalid="raise", over="raise"):
        return run_case(case, diagnostics=diagnostics, allow_unresolved=allow_unresolved)


def check_invariants(
    data: dict[str, Any] | Case,
    *,
    energy_tol: float | None = VERLET_ENERGY_TOL,
    dissipates: bool = False,
    momentum: bool | None = None,
    transient: bool = True,
    diagnostics: bool = False,
) -> Result:
    """Run a scene twice and assert the invariants of the module docstring.

    ``energy_tol``: relative energy gain allowed over the run (None: no energy check,
    for scenes that pump energy in, e.g. a shearing wall); ``dissipates``: the final
    energy must also be below the initial one; ``momentum``: check linear momentum
    (default: when there are no walls and no gravity); ``transient`` False checks the
    energy of the last sample only, for contacts that stick obliquely (the history
    model's spring can hold more energy than it was given while it sticks, see
    test_sticking_contact_can_briefly_hold_more_energy); ``diagnostics``: run with the
    contact diagnostics, so that the result returned has them."""
    case = data if isinstance(data, Case) else parse_case(data)
    first, second = _run_strict(case, diagnostics), _run_strict(case, diagnostics)
    s = first.samples
    for name in SAMPLE_FIELDS:
        values = np.asarray(getattr(s, name))
        assert np.all(np.isfinite(values)), f"non-finite {name}"
        assert np.array_equal(values, np.asarray(getattr(second.samples, name))), name
    for name in ("attrition", "heat", "coating", "species_mass"):
        a, b = getattr(first, name), getattr(second, name)
        assert np.all(np.isfinite(a)) and np.array_equal(a, b), name
    assert np.array_equal(first.impacts.u, second.impacts.u)
    p = first.scene.particles

    a = np.asarray(s.attrition)
    assert np.all(a >= 0.0)
    assert np.all(np.diff(a, axis=0) >= 0.0), "attrition decreased"
    cap = first.wear_state.cap if first.wear_state is not None else np.zeros(p.n)
    assert np.all(a <= cap), "attrition above its cap"
    assert np.all(cap <= 1.0)
    # coating = coating0 - attrition and the species' mass, unclamped, never below zero
    pipe = first.pipeline
    if pipe.active("coating"):
        assert np.all(p.coating0 - a >= 0.0), "coating went negative"
    if pipe.active("species"):
        # the cap is species0 / mass0, so species0 - cap mass0 may be off by an ulp
        assert np.all(p.species0 - a * p.mass0 >= -4 * EPS * p.species0), "species negative"
    assert np.all(first.coating >= 0.0) and np.all(first.species_mass >= 0.0)
    if first.heating_state is not None:
        assert np.all(np.asarray(s.heating_power) >= 0.0)
        assert np.all(first.heat >= 0.0)

    if energy_tol is not None:
        samples = range(len(s.step)) if transient else (0, len(s.step) - 1)
        e = np.array([mechanical_energy(first, n) for n in samples])
        e0 = e[0]
        assert np.all(e <= e0 + energy_tol * abs(e0)), f"energy gain {(e.max() - e0) / abs(e0)}"
        if dissipates:
            assert e[-1] < e0, "nothing dissipated"

    no_walls = not case.walls and not np.any(first.scene.gravity)
    no_walls = no_walls and not pipe.active("mass_change")  # lost mass carries momentum
    if momentum if momentum is not None else no_walls:
        initial, scale = initial_momentum(case)
        for m, v in zip(s.mass, s.v, strict=True):
            final = (m[:, None] * v).sum(axis=0)
            assert np.max(np.abs(final - initial)) <= 1e-12 * scale, "momentum not conserved"
    return first


def bounced(result: Result) -> bool:
    """The first body moves away from its partner at the end (the contact is over)."""
    v = result.scene.particles.v
    return bool(v[0, 2] - (v[1, 2] if len(v) > 1 else 0.0) > 0.0)


def elastic_outcome(imp: Impact) -> tuple[float, float]:
    """Normal velocities (m/s, +z up) of body 1 and body 2 after an elastic central
    impact of body 1 onto body 2 at rest: momentum and energy conservation."""
    m1 = analytic.sphere_mass(imp.d, imp.rho)
    m2 = math.inf if imp.d2 is None else analytic.sphere_mass(imp.d2, imp.rho2)
    v = -imp.normal_speed
    if math.isinf(m2):
        return -v, 0.0
    return (m1 - m2) / (m1 + m2) * v, 2.0 * m1 / (m1 + m2) * v


# -- 1. stiffness ---------------------------------------------------------------------


@pytest.mark.parametrize("youngs", [0.0, -1e6])
def test_youngs_modulus_must_be_positive(youngs: float) -> None:
    """Y <= 0 has no Hertz contact: refused, naming the field and the bound."""
    # Guards against a stiffness the model's equations cannot take (Y* would be <= 0): the case is
    # refused, naming the field.
    data = Impact().case()
    data["materials"]["1"]["youngsModulus"] = youngs
    with pytest.raises(CaseError, match=r"materials\.1\.youngsModulus: .*greater than 0"):
        parse_case(data)


@pytest.mark.parametrize(
    "youngs", [1e6, np.nextafter(MIN_YOUNGS_MODULUS, 0.0), MIN_YOUNGS_MODULUS, 1e8, 1e10, 1e12]
)
def test_youngs_modulus_over_six_decades(youngs: float) -> None:
    """1e6..1e12 Pa: invariants; Hertz overlap, contact time and elastic rebound. Below
    5e6 Pa LIGGGHTS refuses the scene; the reference computes it, and only the LIGGGHTS
    engines call it not runnable."""
    # Guards against stiffness-dependent round-off, and against an engine's limit becoming the
    # model's: an elastic impact from 1e6 Pa (below LIGGGHTS' floor) to 1e12 Pa keeps the
    # invariants and matches Hertz' overlap and contact time and the elastic rebound.
    imp = Impact(youngs=youngs, e=1.0, speed=0.5)
    res = check_invariants(imp.case(), diagnostics=True)
    y_eff = analytic.youngs_eff(youngs, NU, youngs, NU)
    m, r = analytic.sphere_mass(imp.d, imp.rho), 0.5 * imp.d
    # the largest sampled overlap: 9.1e-5 off Hertz' at 100 steps a contact (measured)
    assert res.max_overlap[0] == approx(analytic.hertz_max_overlap(m, r, y_eff, 0.5), 3e-4)
    t_c = analytic.hertz_contact_time(m, r, y_eff, 0.5)
    assert res.contact_steps[0] * res.scene.dt == approx(t_c, rel=2.0 / STEPS_PER_CONTACT)
    assert res.scene.particles.v[0, 2] == approx(0.5, rel=5e-7)  # measured 8.7e-8
    reason = LIGGGHTS_3_8.not_runnable(res.scene.case)
    if youngs < MIN_YOUNGS_MODULUS:
        assert reason is not None and reason.startswith("materials.1.youngsModulus")
    else:
        assert reason is None


@pytest.mark.parametrize("nu", [-0.5, 0.0, 0.5])
def test_poissons_ratio_over_the_isotropic_range(nu: float) -> None:
    """-1 < nu <= 0.5 (an isotropic elastic solid): the elastic impact lasts Hertz' time
    with Y* of that nu; LIGGGHTS (0 <= nu <= 0.5) calls nu < 0 not runnable."""
    # Guards against the Poisson range of one engine becoming the model's: auxetic (-0.5) and
    # incompressible (0.5) materials run, with the Hertz contact time of their Y*.
    imp = Impact(e=1.0, speed=0.5)
    data = imp.case()
    for mat in data["materials"].values():
        mat["poissonsRatio"] = nu
    res = check_invariants(data, diagnostics=True)
    m, r = analytic.sphere_mass(imp.d, imp.rho), 0.5 * imp.d
    t_c = analytic.hertz_contact_time(
        m, r, analytic.youngs_eff(imp.youngs, nu, imp.youngs, nu), 0.5
    )
    assert res.contact_steps[0] * res.scene.dt == approx(t_c, rel=3.0 / STEPS_PER_CONTACT)
    reason = LIGGGHTS_3_8.not_runnable(res.scene.case)
    assert (reason is not None and "poissonsRatio" in reason) == (nu < 0.0)


@pytest.mark.parametrize("nu", [-1.0, 0.5 + 1e-12, 0.7])
def test_poissons_ratio_outside_the_isotropic_range_is_refused(nu: float) -> None:
    """nu <= -1 or > 0.5: no isotropic elastic solid (shear or bulk modulus <= 0)."""
    # Guards against materials the model's elasticity does not describe: refused by field.
    data = Impact().case()
    data["materials"]["2"]["poissonsRatio"] = nu
    with pytest.raises(CaseError, match=r"materials\.2\.poissonsRatio"):
        parse_case(data)


# -- 2. restitution -------------------------------------------------------------------


@pytest.mark.parametrize("e", [0.0, -0.5, 1.0 + 1e-12])
def test_restitution_outside_the_model_range_is_refused(e: float) -> None:
    """e <= 0 (ln e is taken) or above 1 (energy from nothing): refused by field."""
    # Guards against a damping the model cannot compute (beta needs ln e) or that would add energy:
    # refused with the field's name.
    data = Impact().case()
    data["interactions"]["1-2"]["coefficientRestitution"] = e
    with pytest.raises(CaseError, match=r'interactions\."1-2"\.coefficientRestitution'):
        parse_case(data)


@pytest.mark.parametrize("e", [0.01, MIN_RESTITUTION])
def test_restitution_at_or_below_the_liggghts_bound_runs_in_the_reference(e: float) -> None:
    """e = 0.01 and 0.05 (LIGGGHTS needs e > 0.05): the reference computes the impact, it
    dissipates; the LIGGGHTS engines call it not runnable, naming the field."""
    # Guards against LIGGGHTS' restitution bound being taken for the model's: the impact runs,
    # keeps the invariants and dissipates; only LIGGGHTS' limits refuse it.
    imp = Impact(e=e, contacts=4.0)
    res = check_invariants(imp.case(), dissipates=True)
    assert res.scene.particles.v[0, 2] < 0.2 * imp.speed
    reason = LIGGGHTS_3_8.not_runnable(res.scene.case)
    assert reason is not None and "coefficientRestitution" in reason


def test_smallest_restitution_liggghts_allows_dissipates_without_sticking() -> None:
    """Smallest e LIGGGHTS allows: invariants, dissipates, leaves the wall slower than it came."""
    # Guards against overdamping artefacts at the smallest e LIGGGHTS allows (just above 0.05):
    # finite, dissipative, the sphere leaves the wall slower than it came.
    imp = Impact(e=float(np.nextafter(MIN_RESTITUTION, 1.0)), contacts=4.0)
    res = check_invariants(imp.case(), dissipates=True)
    vz = res.scene.particles.v[0, 2]
    assert 0.0 <= vz < 0.2 * imp.speed


@pytest.mark.parametrize("d2", [None, 0.01])
def test_restitution_one_is_elastic(d2: float | None) -> None:
    """e = 1 hides no dissipation: energy kept to Verlet's error, the elastic rebound."""
    # Guards against hidden dissipation at e = 1: energy is conserved to the integrator's error and
    # the rebound is the elastic one (wall and equal sphere).
    imp = Impact(e=1.0, d2=d2)
    res = check_invariants(imp.case())
    e = [mechanical_energy(res, n) for n in (0, len(res.samples.step) - 1)]
    # energy after the contact: 1.7e-7 off (measured; a hidden e = 0.9996 loses 8e-4)
    assert e[1] == approx(e[0], rel=1e-6)
    v1, v2 = elastic_outcome(imp)
    v = res.scene.particles.v
    # the rebound: 8.7e-8 (body 1), 4.3e-8 (body 2) of the speed off the elastic one (measured)
    assert v[0, 2] == approx(v1, abs=5e-7 * imp.speed)
    if d2 is not None:
        assert v[1, 2] == approx(v2, abs=5e-7 * imp.speed)


# -- 3. friction and grazing impacts --------------------------------------------------


@pytest.mark.rule("R3", "R1")
def test_frictionless_grazing_impact_keeps_the_tangential_velocity() -> None:
    """mu = 0 at 89.9 degrees: vt kept bit for bit, no spin, Archard from the impulse."""
    # Guards against a tangential force without friction (mu = 0, 89.9 degrees from the normal): the
    # tangential velocity stays bit for bit, nothing spins, and Archard abrasion (which has no mu in
    # it) is alpha_a vt times the normal impulse m dvz.
    imp = Impact(angle=89.9, mu=0.0, abrasive=1e-3, erosive=1e-7, speed=2.0)
    res = check_invariants(imp.case(), dissipates=True)
    s = res.samples
    vx0 = imp.speed * math.sin(math.radians(89.9))
    assert all(v[0, 0] == vx0 for v in s.v)
    assert all(not np.any(w) for w in s.omega)
    assert bounced(res)
    m = analytic.sphere_mass(imp.d, imp.rho)
    impulse = m * (s.v[-1][0, 2] - s.v[0][0, 2])  # sum of F_n dt over the contact
    archard = imp.abrasive * vx0 * impulse
    # |F_n| >= F_n: the damped contact's attractive end only adds
    assert archard * (1 - 1e-12) <= res.abrasive[0] == approx(archard, rel=1e-2)
    assert res.erosive[0] == approx(
        analytic.erosion_normal_impact(imp.erosive, imp.normal_speed, imp.rho, imp.d), rel=1e-12
    )


@pytest.mark.rule("R1")
def test_grazing_pair_touching_for_a_single_step() -> None:
    """A pair so grazing it touches one step: invariants, momentum, eroded once."""
    # Guards against a sphere-sphere contact so grazing (89.9 degrees) that it lasts one step:
    # finite, momentum conserved, eroded once.
    imp = Impact(angle=89.9, mu=0.5, d2=0.01, abrasive=1e-3, erosive=1e-7, speed=2.0)
    res = check_invariants(imp.case())
    assert len(res.impacts) == 1


@pytest.mark.parametrize("d2", [None, 0.01])
def test_grazing_impact_with_friction_ten(d2: float | None) -> None:
    """mu = 10 at 89.9 degrees: invariants, vt never grows, it spins and abrades."""
    # Guards against friction far above one (mu = 10) on a grazing impact: no energy gain, the
    # tangential speed never grows, it spins the sphere and abrades.
    imp = Impact(angle=89.9, mu=10.0, d2=d2, abrasive=1e-3, speed=2.0)
    res = check_invariants(imp.case(), dissipates=True)
    vx0 = imp.speed * math.sin(math.radians(89.9))
    vx = np.array([v[0, 0] for v in res.samples.v])
    assert np.all(np.abs(vx) <= vx0)
    assert np.any(res.scene.particles.omega[0] != 0.0)
    assert res.abrasive[0] > 0.0


@pytest.mark.rule("R3")
def test_head_on_pair_with_friction_ten_has_no_tangential_effect() -> None:
    """mu = 10 head on: nothing sideways, abrasion at the normal's round-off only."""
    # Guards against friction acting without tangential motion: mu = 10 on a central impact moves
    # and spins nothing sideways, and abrasion stays at the round-off of the normal's normalisation
    # (|vtr| <= 2 eps |vn|, LIGGGHTS' arithmetic).
    imp = Impact(mu=10.0, d2=0.01, abrasive=1.0)
    res = check_invariants(imp.case(), dissipates=True)
    p = res.scene.particles
    assert not np.any(p.v[:, :2]) and not np.any(p.omega)
    impulse = p.mass[1] * p.v[1, 2]  # sum of F_n dt
    assert np.all(res.attrition <= 4 * EPS * imp.abrasive * imp.speed * abs(impulse) * 1.01)


# -- 4. approach speeds and sizes ------------------------------------------------------


def _elastic_impact_matches_hertz(imp: Impact) -> Result:
    """Invariants, then the closed forms of an elastic impact: largest overlap, rebound
    velocities, and the erosion of the speed the model saw."""
    res = check_invariants(imp.case(), diagnostics=True)
    m_eff, r_eff, y_eff = imp.hertz()
    delta = analytic.hertz_max_overlap(m_eff, r_eff, y_eff, imp.normal_speed)
    # measured over the callers' scenes: overlap 9.3e-5 off Hertz' (the largest sampled
    # one, 100 steps a contact), rebound 2.0e-6 (body 1) and 8.7e-8 (body 2) of the speed
    assert res.max_overlap[0] == approx(delta, rel=3e-4)
    v1, v2 = elastic_outcome(imp)
    v = res.scene.particles.v
    assert v[0, 2] == approx(v1, abs=1e-5 * imp.speed)
    if imp.d2 is not None:
        assert v[1, 2] == approx(v2, abs=5e-7 * imp.speed)
    assert len(res.impacts) == 1
    u = res.impacts.u[0]
    assert u == approx(imp.normal_speed, rel=4 * EPS)  # no gravity: the thrown speed
    expected = analytic.erosion_normal_impact(imp.erosive, imp.normal_speed, imp.rho, imp.d)
    assert res.erosive[0] == approx(expected, rel=1e-12)
    return res


@pytest.mark.parametrize("speed", [1e-9, 1e-6, 1e-3, 1.0, 100.0])
def test_approach_speed_over_eleven_decades(speed: float) -> None:
    """1e-9..100 m/s: invariants; Hertz overlap, elastic rebound, Ghadiri-Zhang erosion."""
    # Guards against speed-dependent breakdown (1e-9 to 100 m/s, 1e11 Pa so that the overlap stays
    # small): Hertz overlap, elastic rebound and Ghadiri-Zhang erosion.
    imp = Impact(
        speed=speed, youngs=1e11, e=1.0, erosive=1e-7, settings={"outputAttritionSeparate": "on"}
    )
    _elastic_impact_matches_hertz(imp)


@pytest.mark.parametrize("d", [1e-6, 1e-3, 1.0])
def test_particle_size_from_a_micrometre_to_a_metre(d: float) -> None:
    """1 um..1 m spheres: invariants; Hertz overlap, elastic rebound, erosion."""
    # Guards against size-dependent breakdown (1 um to 1 m spheres on a wall): Hertz overlap,
    # elastic rebound and erosion.
    imp = Impact(d=d, e=1.0, erosive=1e-7, settings={"outputAttritionSeparate": "on"})
    _elastic_impact_matches_hertz(imp)


@pytest.mark.rule("R2")
@pytest.mark.parametrize("big_moves", [True, False])
def test_size_ratio_one_thousand(big_moves: bool) -> None:
    """Size ratio 1000 (mass 1e9): momentum, elastic outcome, each erodes with its size."""
    # Guards against losing the small body next to a 1000 times larger one (mass ratio 1e9):
    # momentum, the elastic outcome of both bodies and their erosion.
    big, small = 0.01, 1e-5
    d, d2 = (big, small) if big_moves else (small, big)
    imp = Impact(d=d, d2=d2, e=1.0, erosive=1e-7, settings={"outputAttritionSeparate": "on"})
    res = _elastic_impact_matches_hertz(imp)
    expected = analytic.erosion_normal_impact(imp.erosive, imp.normal_speed, imp.rho2, d2)
    assert res.erosive[1] == approx(expected, rel=1e-12)  # each with its own size


@pytest.mark.rule("R2")
@pytest.mark.parametrize("dense_moves", [True, False])
def test_density_ratio_ten_thousand(dense_moves: bool) -> None:
    """Density ratio 1e4: momentum, elastic outcome, each erodes with its density."""
    # Guards against a density contrast of 1e4 between two equal spheres: momentum, the elastic
    # outcome and each sphere's erosion with its own density.
    dense, light = 2500.0, 0.25
    rho, rho2 = (dense, light) if dense_moves else (light, dense)
    imp = Impact(
        d2=0.01, rho=rho, rho2=rho2, e=1.0, erosive=1e-7, settings={"outputAttritionSeparate": "on"}
    )
    res = _elastic_impact_matches_hertz(imp)
    expected = analytic.erosion_normal_impact(imp.erosive, imp.normal_speed, rho2, 0.01)
    assert res.erosive[1] == approx(expected, rel=1e-12)


# -- 5. the limits hit exactly ---------------------------------------------------------


@pytest.mark.rule("R4")
def test_impact_speed_exactly_at_the_velocity_limit() -> None:
    """u = u_0 does not erode (R4, strict); the float below u_0 erodes by Ghadiri-Zhang."""
    # Guards against a non-strict velocity limit (R4): u = u_0 does not erode, the next float below
    # u_0 does, by Ghadiri-Zhang.
    base = Impact(erosive=1e-7, settings={"useVelocityLimit": "on"}, contacts=1.2)
    free = run_case(parse_case(replace_extra(base, velocityLimit=0.0).case()))
    u = free.impacts.u[0]
    assert u == approx(base.speed, rel=4 * EPS)
    at_limit = check_invariants(replace_extra(base, velocityLimit=u).case())
    assert at_limit.impacts.u[0] == u and at_limit.attrition[0] == 0.0
    below = check_invariants(replace_extra(base, velocityLimit=float(np.nextafter(u, 0))).case())
    expected = analytic.erosion_normal_impact(base.erosive, base.speed, base.rho, base.d)
    assert below.attrition[0] == approx(expected, rel=1e-12)


def replace_extra(imp: Impact, **extra: Any) -> Impact:
    """``imp`` with ``extra`` merged into every interaction."""
    return Impact(**{**imp.__dict__, "extra": {**(imp.extra or {}), **extra}})


@pytest.mark.rule("R5")
def test_normal_force_exactly_at_the_force_limit() -> None:
    """|F_n| = F_n,min abrades (R5, non-strict); one float above it nothing does."""
    # Guards against a strict force limit (R5): with F_n,min equal to the largest normal force of an
    # elastic frictionless oblique impact, exactly that step abrades (alpha_a F vt dt); one float
    # above it, nothing does.
    base = Impact(
        e=1.0, mu=0.0, angle=45.0, abrasive=1e-3, settings={"useForceLimit": "on"}, contacts=1.2
    )
    free = _run_strict(parse_case(replace_extra(base, forceLimit=0.0).case()), diagnostics=True)
    delta = float(free.max_overlap[0])
    y_eff = analytic.youngs_eff(base.youngs, NU, base.youngs, NU)
    # the largest Hertz force, kn delta with kn = 4/3 Y* sqrt(R delta), in that order;
    # e = 1 makes the damping exactly zero
    f_max = 4.0 / 3.0 * y_eff * math.sqrt(0.5 * base.d * delta) * delta
    # which is the elastic impact's at the normal approach speed, to the step's sampling
    assert f_max == approx(analytic.hertz_max_force(*base.hertz(), base.normal_speed), rel=1e-3)
    at_limit = check_invariants(replace_extra(base, forceLimit=f_max).case())
    vt = base.speed * math.sin(math.radians(45.0))  # mu = 0 keeps it
    dt = at_limit.scene.dt
    assert at_limit.attrition[0] == approx(base.abrasive * f_max * vt * dt, rel=1e-12)
    above = check_invariants(
        replace_extra(base, forceLimit=float(np.nextafter(f_max, math.inf))).case()
    )
    assert above.attrition[0] == 0.0


@pytest.mark.rule("R6")
def test_attrition_limit_reached_inside_one_step() -> None:
    """A request far past the limit in one step lands exactly on it and stays."""
    # Guards against overshooting the attrition limit when one step's request (impact plus abrasion)
    # is many times the room left: the total lands exactly on the limit in the impact step, both
    # parts scaled alike, and stays there.
    limit = 1e-6
    imp = Impact(
        erosive=1e-3,
        abrasive=1e3,
        angle=30.0,
        extra_material={"attritionLimit": limit},
        settings={"useAttritionLimit": "on", "outputAttritionSeparate": "on"},
    )
    res = check_invariants(imp.case(), dissipates=True)
    a = np.asarray(res.samples.attrition)[:, 0]
    first = int(res.impacts.step[0])
    assert a[first - 1] == 0.0 and np.all(a[first:] == limit)
    e, ab = res.erosive[0], res.abrasive[0]
    assert e > 0.0 and ab > 0.0 and e + ab == approx(limit, rel=4 * EPS)
    # the erosive part is the impact's request scaled by the same factor as abrasion
    requested = analytic.erosion_normal_impact(imp.erosive, imp.normal_speed, imp.rho, imp.d)
    assert e < requested and res.flux[0] == 0.0


@pytest.mark.rule("R10", "R13", "R14")
@pytest.mark.parametrize("mechanism", ["coating", "species"])
def test_coating_exhausted_inside_one_step(mechanism: str) -> None:
    """Coating or species exhausted in one step: exactly zero left, never negative."""
    # Guards against a coating or species going negative when one impact asks for ten times what is
    # left: exhausted exactly in the impact step, mass and size following.
    d, rho, coat = 0.01, 2500.0, 1e-4
    requested = 10 * coat
    settings_ = {"changeParticleMass": "on", "changeParticleSize": "on"}
    if mechanism == "coating":
        settings_["coatingAttrition"] = "on"
    else:
        settings_["coatingSpeciesName"] = "binder"
    moisture = {"maxMoisture": 0.0} if mechanism == "coating" else None
    imp = Impact(
        d=d,
        rho=rho,
        erosive=requested / (1.0 * rho * d),
        settings=settings_,
        extra_material=moisture,
    )
    data = imp.case()
    m0 = sphere_mass(d, rho)
    if mechanism == "coating":
        data["particles"][0]["coating"] = coat
    else:
        data["particles"][0]["species_mass"] = {"binder": coat * m0}
    res = check_invariants(data, dissipates=True)
    a = np.asarray(res.samples.attrition)[:, 0]
    first = int(res.impacts.step[0])
    cap = coat if mechanism == "coating" else (coat * m0) / m0
    assert a[first - 1] == 0.0 and np.all(a[first:] == cap)
    if mechanism == "coating":
        assert res.coating[0] == 0.0
    else:
        assert res.species_mass[0] <= 4 * EPS * coat * m0
    mass, radius = np.asarray(res.samples.mass)[:, 0], np.asarray(res.samples.radius)[:, 0]
    assert np.all(mass[first:] == approx(m0 * (1 - cap), rel=4 * EPS))
    assert np.all(radius[first:] == approx(0.5 * d * (1 - cap) ** (1 / 3), rel=4 * EPS))


# -- 6. contacts without shear ---------------------------------------------------------


@pytest.mark.rule("R15")
def test_pure_normal_impact_has_no_shear() -> None:
    """A central impact (zero shear): no division by zero, no spin, heat at round-off."""
    # Guards against division by zero where the shear is zero (a central impact on a wall, heating
    # on): nothing spins, the tangential spring stays at round-off, no heat beyond it, erosion by
    # Ghadiri-Zhang.
    both = {"heating_tangential_history": "on", "outputAttritionSeparate": "on"}
    imp = Impact(abrasive=1.0, erosive=1e-7, mu=0.5, settings=both)
    res = check_invariants(imp.case(), dissipates=True)
    p = res.scene.particles
    assert not np.any(p.v[0, :2]) and not np.any(p.omega)
    assert res.erosive[0] == approx(
        analytic.erosion_normal_impact(imp.erosive, imp.speed, imp.rho, imp.d), rel=1e-12
    )
    impulse = p.mass[0] * (p.v[0, 2] + imp.speed)  # sum of F_n dt
    # |vtr| is at most 2 eps |vn|: the round-off of the normal's normalisation
    assert res.abrasive[0] <= 4 * EPS * imp.abrasive * imp.speed * impulse * 1.01
    # the tangential damping's power is gammat |vtr|^2, (2 eps)^2 of the normal damping's
    # (gammat and gamman differ by sqrt(kt / Sn), about one)
    lost = mechanical_energy(res, 0) - mechanical_energy(res, len(res.samples.step) - 1)
    assert 0.0 <= res.heat[0] <= 64 * EPS**2 * lost


@pytest.mark.parametrize("tangential", ["history/attrition", "history", "no_history"])
@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_contact_with_exactly_zero_tangential_velocity(tangential: str, mu: float) -> None:
    """vtr exactly 0 (pressed pair at rest): no 0/0 in any tangential model."""
    # Guards against 0/0 in the friction cap (no_history: mu |Fn| / |vtr|) and in the shear
    # rescaling when the relative velocity is exactly zero: two spheres pressed together at rest
    # (the set-up evaluation sees vtr = 0) separate along their line of centres, finite, with
    # momentum conserved and nothing spinning.
    r = 0.005
    overlap = 0.5 * MAX_INITIAL_OVERLAP * r
    data = Impact(d2=0.01, mu=mu).case()
    data["contact"] = {"tangential": tangential}
    if tangential != "history/attrition":
        for inter in data["interactions"].values():
            del inter["abrasiveWearSeverity"], inter["erosiveWearSeverity"]
    data["particles"][0]["position"] = [0.0, 0.0, 2 * r - overlap]
    data["particles"][0]["velocity"] = [0.0, 0.0, 0.0]
    res = check_invariants(data)
    p = res.scene.particles
    assert not np.any(p.omega) and not np.any(p.v[:, :2])
    assert p.v[0, 2] > 0.0 > p.v[1, 2]  # pushed apart


def test_tangential_kernels_with_zero_velocity_and_zero_shear() -> None:
    """Tangential laws at zero shear and zero vtr: zero force and power, no FP error."""
    # Guards against NaN from 0/0 in the tangential force laws themselves: zero shear, zero
    # tangential velocity, with and without friction, give a zero force and zero dissipated power,
    # and raise no floating-point error.
    from refmodel.contact.history import history
    from refmodel.contact.no_history import no_history

    zeros = np.zeros((3, 2))
    fn, kt, gammat = np.array([1.0, 0.0]), np.array([1e3, 1e3]), np.array([0.5, 0.5])
    for mu in (np.zeros(2), np.full(2, 0.5)):
        with np.errstate(divide="raise", invalid="raise"):
            h = history(
                zeros.copy(),
                zeros,
                np.array([[0, 0], [0, 0], [1.0, 1.0]]),
                fn,
                kt,
                gammat,
                mu,
                1e-6,
                True,
            )
            n = no_history(zeros, fn, gammat, mu)
        for out in (h, n):
            assert np.array_equal(out.ft, zeros) and np.array_equal(out.p_diss, np.zeros(2))


# -- 7. at rest for a million steps ---------------------------------------------------


def _resting_case(steps: int) -> dict[str, Any]:
    """A 10 mm sphere put on a wall at its Hertz static overlap under gravity, at rest,
    every wear stage and heating on."""
    d, rho, youngs, g = 0.01, 2500.0, 5e6, 9.81
    m = analytic.sphere_mass(d, rho)
    delta = analytic.hertz_static_overlap(
        m * g, 0.5 * d, analytic.youngs_eff(youngs, NU, youngs, NU)
    )
    dt = 1e-5
    return {
        "name": "resting",
        "simulation": {
            "timestep": dt,
            "duration": steps * dt,
            "gravity": [0.0, 0.0, -g],
            "output_every": steps,
        },
        "contact": {
            "settings": {"heating_tangential_history": "on", "outputAttritionSeparate": "on"}
        },
        "materials": {"1": material(youngs), "2": material(youngs)},
        "interactions": {k: interaction(0.9, 0.3, 1e-3, 1e-7) for k in ("1-1", "1-2", "2-2")},
        "particles": [
            {"type": 1, "diameter": d, "density": rho, "position": [0.0, 0.0, 0.5 * d - delta]}
        ],
        "walls": [{"type": 2, "plane": "zplane", "offset": 0.0}],
    }


def _state(stepper: Any) -> tuple[bytes, ...]:
    """Everything a step reads or writes, as bytes."""
    p, w, h = stepper.scene.particles, stepper.wear, stepper.heating
    arrays = [
        p.x,
        p.v,
        p.omega,
        p.radius,
        p.mass,
        w.attrition,
        w.flux,
        w.erosive,
        w.abrasive,
        w.carry,
        h.power,
        h.heat,
        h.carry,
        stepper.f,
        stepper.torque,
    ]
    arrays += [
        np.asarray(v) for c in (stepper.pairs, stepper.wall_candidates) for v in c.history.values()
    ]
    return tuple(a.tobytes() for a in arrays)


MILLION = 1_000_000


@pytest.mark.rule("R9")
def test_a_million_steps_at_rest_on_a_wall() -> None:
    """At rest on a wall for 1e6 steps: no drift, no creeping wear, exact sums."""
    # Guards against drift and creeping wear of a sphere resting on a wall for a million steps. A
    # million steps of the stepper take four minutes, so the test runs the equivalent: it steps
    # until the whole state (positions, velocities, forces, contact history, wear and heat totals)
    # maps onto itself bit for bit. From there on every step repeats it (the stepper is
    # deterministic, checked below), so step 10^6 is that state. At it: the sphere sits at Hertz'
    # static overlap, has not moved sideways, and its wear is the one impact of its first step plus
    # nothing; the totals are the compensated sums of the per-step increments.
    from refmodel.case.pipeline import compile_pipeline
    from refmodel.case.scene import build_scene
    from refmodel.integrate.stepper import Stepper

    check_invariants(_resting_case(5000))  # through the fixed point, below
    case = parse_case(_resting_case(MILLION))
    assert case.simulation.steps == MILLION
    scene = build_scene(case)
    stepper = Stepper(scene, compile_pipeline(case))
    stepper.setup()
    dt = scene.dt
    inc_a, inc_h = [], []
    previous = _state(stepper)
    fixed_at = None
    for step in range(1, 20_001):
        stepper.advance()
        inc_a.append(float(stepper.wear.flux[0]) * dt)
        inc_h.append(float(stepper.heating.power[0]) * dt)
        state = _state(stepper)
        if state == previous:
            fixed_at = step
            break
        previous = state
    assert fixed_at is not None, "no fixed point within 20000 steps"
    for _ in range(3):  # and it stays
        stepper.advance()
        assert _state(stepper) == previous
    p = scene.particles
    m, g = p.mass[0], 9.81
    y_eff = analytic.youngs_eff(5e6, NU, 5e6, NU)
    delta = analytic.hertz_static_overlap(m * g, p.radius[0], y_eff)
    assert p.radius[0] - p.x[0, 2] == approx(delta, rel=1e-9)
    assert not np.any(p.x[0, :2]) and not np.any(p.omega)
    assert abs(p.v[0, 2]) < 1e-12  # the rounding noise of the half kicks, not a drift
    w = stepper.wear
    impacts = stepper.impacts.impacts()
    assert len(impacts) == 1 and impacts.step[0] == 1  # one contact, eroded once
    # placed in balance: the first half kick, dt/2 (F_n / m - g), is round-off of g dt
    u_max = 1e-9 * g * dt
    assert impacts.u[0] <= u_max
    assert 0.0 <= w.erosive[0] <= analytic.erosion_normal_impact(1e-7, u_max, 2500.0, 0.01)
    # nothing slides (the normal is exactly the wall's), so nothing abrades or heats
    assert w.abrasive[0] == 0.0 and stepper.heating.heat[0] == 0.0
    assert w.attrition[0] == approx(math.fsum(inc_a), rel=4 * EPS)
    assert stepper.heating.heat[0] == approx(math.fsum(inc_h), rel=4 * EPS)


def test_a_million_steps_of_heat_sum_to_the_compensated_sum() -> None:
    """Heat summed over 1e6 steps stays within two roundings of math.fsum."""
    # Guards against the running heat total drifting from the sum of its increments over a million
    # steps (a plain running sum is off by about 1e-11 there): the accumulator's total is within two
    # roundings of math.fsum of the increments.
    from refmodel.wear.accounting import HeatingState

    power = np.array([1.234567e-3, 0.1, 7.77e-9])  # W, steady sliding contacts
    dt = 1e-5
    state = HeatingState(power=np.zeros(3), heat=np.zeros(3))
    for _ in range(MILLION):
        state.apply(power, dt)
    exact = np.array([math.fsum([q * dt] * MILLION) for q in power])
    np.testing.assert_allclose(state.heat, exact, rtol=2 * EPS, atol=0.0)


@pytest.mark.rule("R6")
def test_wear_totals_sum_to_the_compensated_sum_up_to_the_cap() -> None:
    """Wear totals over 5e4 steps equal math.fsum; a capped total sits on its cap."""
    # Guards against the running attrition total drifting from its increments over 5e4 steps (a
    # plain running sum is off by about 1e-12 there), and against the compensation carrying past a
    # cap: totals within two roundings of math.fsum, a capped particle exactly on its cap.
    from refmodel.wear.accounting import WearState

    n_steps = 50_000
    e, a = np.array([3e-9, 1e-8, 1e-13]), np.array([1e-10, 2e-9, 3e-16])
    cap = np.array([1.0, 5e-4, 1.0])  # the second reaches its cap after ~42000 steps
    state = WearState(
        attrition=np.zeros(3),
        flux=np.zeros(3),
        cap=cap,
        allowed=None,
        erosive=np.zeros(3),
        abrasive=np.zeros(3),
    )
    for _ in range(n_steps):
        state.apply(e, a, 1e-5)
    for k in (0, 2):
        assert state.attrition[k] == approx(math.fsum([e[k] + a[k]] * n_steps), rel=2 * EPS)
        assert state.erosive[k] == approx(math.fsum([e[k]] * n_steps), rel=2 * EPS)
        assert state.abrasive[k] == approx(math.fsum([a[k]] * n_steps), rel=2 * EPS)
    assert state.attrition[1] == cap[1]
    assert state.erosive[1] + state.abrasive[1] == approx(cap[1], rel=4 * EPS)


@pytest.mark.rule("R8")
def test_sliding_totals_in_the_stepper_are_the_compensated_sums() -> None:
    """A sliding sphere's attrition and heat equal math.fsum of their increments."""
    # Guards against the stepper's totals parting from the per-step increments: a sphere sliding
    # into rolling (abrasion and heating every step) ends with attrition and heat within a few
    # roundings of math.fsum of each step's flux dt and power dt.
    from refmodel.case.pipeline import compile_pipeline
    from refmodel.case.scene import build_scene
    from refmodel.integrate.stepper import Stepper

    data = _resting_case(6000)
    data["particles"][0]["velocity"] = [0.5, 0.0, 0.0]
    check_invariants(data, dissipates=True)
    case = parse_case(data)
    scene = build_scene(case)
    stepper = Stepper(scene, compile_pipeline(case))
    stepper.setup()
    inc_a, inc_h = [], []
    for _ in range(scene.steps):
        stepper.advance()
        inc_a.append(float(stepper.wear.flux[0]) * scene.dt)
        inc_h.append(float(stepper.heating.power[0]) * scene.dt)
    assert np.count_nonzero(inc_h) > 4000  # slid for most of the run
    # flux dt and power dt carry one rounding each: the sums agree to a few
    assert stepper.wear.attrition[0] == approx(math.fsum(inc_a), rel=4 * EPS)
    assert stepper.heating.heat[0] == approx(math.fsum(inc_h), rel=4 * EPS)


# -- 8. overlapping starts -------------------------------------------------------------


@pytest.mark.parametrize("partner", ["particle", "wall"])
def test_initial_overlap_beyond_the_bound_is_refused(partner: str) -> None:
    """Starting deeper than MAX_INITIAL_OVERLAP: refused, naming both bodies."""
    # Guards against starting inside another body (the Hertz force of a deep overlap would blow the
    # bodies apart): refused, naming both bodies and the bound.
    r = 0.005
    data = Impact(d2=0.01 if partner == "particle" else None).case()
    depth = 2.0 * MAX_INITIAL_OVERLAP * r
    z = (2 * r if partner == "particle" else r) - depth
    data["particles"][0]["position"] = [0.0, 0.0, z]
    other = r"particles\[1\]" if partner == "particle" else r"walls\[0\]"
    with pytest.raises(CaseError, match=rf"particles\[0\].*{other}|{other}.*particles\[0\]"):
        parse_case(data)


@pytest.mark.parametrize("partner", ["particle", "wall"])
def test_initial_overlap_within_the_bound_pushes_apart(partner: str) -> None:
    """An allowed initial overlap: no NaN, no energy beyond what it stored."""
    # Guards against NaN or an energy gain from an allowed initial overlap (just inside
    # MAX_INITIAL_OVERLAP): the stored elastic energy is released, never exceeded; a pair conserves
    # momentum.
    r = 0.005
    data = Impact(d2=0.01 if partner == "particle" else None, contacts=3.0).case()
    depth = 0.99 * MAX_INITIAL_OVERLAP * r
    data["particles"][0]["position"] = [0.0, 0.0, (2 * r if partner == "particle" else r) - depth]
    data["particles"][0]["velocity"] = [0.0, 0.0, 0.0]
    res = check_invariants(data, dissipates=True)
    assert res.scene.particles.v[0, 2] > 0.0
    assert mechanical_energy(res, 0) > 0.0  # the start held elastic energy only


# -- 9. a time step too large for the contact -------------------------------------------


@pytest.mark.parametrize("contacts_per_step", [1.0, 5.0, 20.0])
@pytest.mark.parametrize("d2", [None, 0.01])
def test_time_step_too_large_for_the_contact_warns(
    contacts_per_step: float, d2: float | None
) -> None:
    """dt of 1..20 contact times: finite, and an UnresolvedContactWarning says so."""
    # Guards against silent garbage when dt is one to twenty contact times (energy gain, tunnelling
    # through the wall or the partner): the run stays finite and says so with an
    # UnresolvedContactWarning naming the particle and the time step.
    from refmodel.integrate.resolution import UnresolvedContactWarning

    imp = Impact(d2=d2, steps_per_contact=1, contacts=5.0)
    data = imp.case()
    dt = contacts_per_step * imp.contact_time()
    data["simulation"].update(timestep=dt, duration=10 * dt)
    # such a step tunnels: refused by default (tests/refmodel/integrate/test_refusal.py),
    # run here with the opt-out to show what it does
    with pytest.warns(UnresolvedContactWarning) as record:
        res = _run_strict(parse_case(data), allow_unresolved=True)
    messages = [str(w.message) for w in record]
    assert any(re.search(r"particles\[[01]\] .*timestep", m) for m in messages), messages
    # the records travel with the result, one a kind, the Python warnings' twins
    assert [w.message for w in res.warnings] == messages
    assert {w.code for w in res.warnings} <= {"contact_too_stiff", "tunnelling", "small_strain"}
    for name in SAMPLE_FIELDS:
        assert np.all(np.isfinite(np.asarray(getattr(res.samples, name)))), name


@pytest.mark.parametrize("steps_per_contact", [5, 10, 100])
def test_resolved_contacts_do_not_warn(steps_per_contact: int) -> None:
    """Five or more steps per contact: no warning, no energy gain at all."""
    # Guards against crying wolf: five or more steps per contact time run silently and dissipate (no
    # energy gain).
    imp = Impact(steps_per_contact=steps_per_contact, d2=0.01, angle=30.0, contacts=3.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_invariants(imp.case(), energy_tol=0.0, dissipates=True)


# -- 10. Hooke at its edges ------------------------------------------------------------


@pytest.mark.parametrize("vc", [0.0, -1.0])
def test_characteristic_velocity_must_be_positive(vc: float) -> None:
    """characteristicVelocity <= 0 gives no Hooke stiffness: refused naming the field."""
    # Guards against a Hooke stiffness the model cannot compute (kn ~ vc^(2/5)): refused naming
    # the field.
    data = Impact().case()
    data["contact"]["normal"] = "hooke"
    data["globals"] = {"characteristicVelocity": vc}
    with pytest.raises(CaseError, match=r"globals\.characteristicVelocity"):
        parse_case(data)


@pytest.mark.parametrize(
    ("youngs", "vc", "speed"), [(1e6, 1e-3, 1e-9), (5e6, 0.01, 1e-9), (1e12, 100.0, 100.0)]
)
def test_hooke_at_its_stiffness_edges(youngs: float, vc: float, speed: float) -> None:
    """Hooke at its edges: elastic, lasts pi sqrt(m / kn), rebounds at its speed."""
    # Guards against the linear model breaking at its edges (softest modulus with the smallest
    # characteristic velocity, 1e12 Pa with 100 m/s): elastic, its contact lasts pi sqrt(m / kn)
    # whatever the speed, and the sphere rebounds at its speed.
    imp = Impact(youngs=youngs, e=1.0, speed=speed)
    m, r = analytic.sphere_mass(imp.d, imp.rho), 0.5 * imp.d
    kn = float(analytic.hooke_stiffness(m, r, analytic.youngs_eff(youngs, NU, youngs, NU), vc))
    t_c = analytic.hooke_contact_time(m, kn)
    data = imp.case()
    dt = t_c / STEPS_PER_CONTACT
    gap = 1.5 * speed * dt
    data["contact"]["normal"] = "hooke"
    data["globals"] = {"characteristicVelocity": vc}
    data["particles"][0]["position"] = [0.0, 0.0, r + gap]
    data["simulation"].update(timestep=dt, duration=(2 + 2 * STEPS_PER_CONTACT) * dt)
    res = check_invariants(data, diagnostics=True)
    assert res.contact_steps[0] * dt == approx(t_c, rel=2.0 / STEPS_PER_CONTACT)
    # measured: the largest sampled overlap 1.2e-4 off, the rebound 6.2e-7
    assert res.max_overlap[0] == approx(speed * math.sqrt(m / kn), rel=5e-4)
    assert res.scene.particles.v[0, 2] == approx(speed, rel=3e-6)


# -- 11. random hard scenes ------------------------------------------------------------


def _log(lo: float, hi: float) -> st.SearchStrategy[float]:
    # clipped: 10^log10(lo) may round below lo
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda x: min(hi, max(lo, 10.0**x)))


#: Hertz is a small-strain theory: the random scenes keep the largest overlap below
#: this fraction of the effective radius (deeper impacts are their own case below).
MAX_STRAIN = 0.05


@st.composite
def hard_impacts(draw: st.DrawFn) -> Impact:
    """An impact anywhere in the hard ranges: 1e-9..100 m/s, 1 um..1 m, size ratio up
    to 1000, densities 1..1e4 kg/m^3, 5e6..1e12 Pa, 0.05 < e <= 1, mu 0..10, 0..89.9
    degrees, wear severities from nothing to cap-exhausting, limits on or off."""
    d = draw(_log(1e-6, 1.0))
    pair = draw(st.booleans())
    d2 = min(1.0, max(1e-6, d * draw(_log(1e-3, 1e3)))) if pair else None
    imp = Impact(
        d=d,
        d2=d2,
        rho=draw(_log(1.0, 1e4)),
        rho2=draw(_log(1.0, 1e4)),
        speed=draw(_log(1e-9, 100.0)),
        angle=draw(st.floats(0.0, 89.9)),
        youngs=draw(_log(MIN_YOUNGS_MODULUS, 1e12)),
        youngs2=draw(_log(MIN_YOUNGS_MODULUS, 1e12)),
        e=draw(st.one_of(st.just(1.0), st.floats(0.051, 1.0))),
        mu=draw(st.one_of(st.just(0.0), st.floats(0.0, 10.0))),
        abrasive=draw(st.one_of(st.just(0.0), _log(1e-6, 1e6))),
        erosive=draw(st.one_of(st.just(0.0), _log(1e-12, 1e3))),
        contacts=2.0,
    )
    settings_ = {"outputAttritionSeparate": "on"}
    if draw(st.booleans()):
        settings_["heating_tangential_history"] = "on"
    if draw(st.booleans()):
        settings_["useAttritionLimit"] = "on"
        imp.extra_material = {"attritionLimit": draw(st.floats(0.0, 1.0))}
    imp.settings = settings_
    # stiffen (up to 1e12 Pa), then slow down, until the overlap is small-strain
    assert imp.youngs2 is not None
    m_eff, r_eff, y_eff = imp.hertz()
    strain = analytic.hertz_max_overlap(m_eff, r_eff, y_eff, imp.normal_speed) / r_eff
    if strain > MAX_STRAIN:  # the overlap goes as Y*^(-2/5)
        factor = min((strain / MAX_STRAIN) ** 2.5, 1e12 / max(imp.youngs, imp.youngs2))
        imp.youngs, imp.youngs2 = imp.youngs * factor, imp.youngs2 * factor
        strain /= factor**0.4
    if strain > MAX_STRAIN:  # and as v^(4/5)
        imp.speed *= (MAX_STRAIN / strain) ** 1.25 * 0.99
    return imp


# derandomize and no example database: the same 30 examples on every machine
@pytest.mark.rule("R1", "R6")
@settings(max_examples=30, deadline=None, derandomize=True, database=None)
@given(hard_impacts())
def test_random_hard_impacts_keep_the_invariants(imp: Impact) -> None:
    """Random impacts over all the hard ranges: every invariant, erosion once."""
    # Guards against any corner of the hard ranges the named cases miss: random impacts (fixed seed)
    # keep every invariant and erode by Ghadiri-Zhang once.
    sticks = imp.mu > 0.0 and imp.angle > 0.0  # see the test below
    res = check_invariants(imp.case(), transient=not sticks)
    if imp.erosive > 0.0 and not res.scene.case.contact.settings.on("use_attrition_limit"):
        assert len(res.impacts) == 1
        u = res.impacts.u[0]
        assert u == approx(imp.normal_speed, rel=4 * EPS)
        expected = analytic.erosion_normal_impact(imp.erosive, imp.normal_speed, imp.rho, imp.d)
        if res.attrition[0] < 1.0:  # the whole-particle cap never acted
            assert res.erosive[0] == approx(expected, rel=1e-12)


@pytest.mark.parametrize(("angle", "d2"), [(10.0, None), (60.0, 0.01)])
def test_sticking_contact_can_briefly_hold_more_energy(angle: float, d2: float | None) -> None:
    """Sticking oblique contacts may hold extra energy (the model's), never after."""
    # Guards the reading of a property of LIGGGHTS' history model (docs/model.md, "Energy"): an
    # undamped (e = 1) oblique contact that sticks (mu = 10) shows, while it lasts, more kinetic +
    # rotational + normal elastic energy than it came with, because the tangential spring's
    # stiffness follows the overlap and its stretch is turned with the contact plane, neither of
    # which does work. It is the model, not the integrator: the excess does not shrink with the time
    # step. Once the contact is over the energy is below the initial one, and e = 0.5 damps it away.
    gains = []
    for steps in (100, 300):
        res = run_case(
            parse_case(Impact(e=1.0, mu=10.0, angle=angle, d2=d2, steps_per_contact=steps).case())
        )
        e = np.array([mechanical_energy(res, n) for n in range(len(res.samples.step))])
        gains.append((e.max() - e[0]) / e[0])
        assert e[-1] < e[0] and bounced(res)
    assert gains[0] > 4 * VERLET_ENERGY_TOL  # well above the integration error
    assert gains[1] > 0.5 * gains[0]  # and not converging away with dt
    check_invariants(Impact(e=0.5, mu=10.0, angle=angle, d2=d2).case(), energy_tol=0.0)


def test_soft_sphere_at_100_m_per_s_warns_of_the_deep_overlap() -> None:
    """5e6 Pa at 100 m/s (overlap past the radius): warned, finite."""
    # Guards against silent garbage when the material is too soft for the speed (5e6 Pa at 100 m/s:
    # the Hertz overlap would exceed the radius, and the sphere would cross the wall with a well-
    # resolved step): an UnresolvedContactWarning names the overlap, and the run stays finite.
    from refmodel.integrate.resolution import UnresolvedContactWarning

    imp = Impact(speed=100.0, youngs=MIN_YOUNGS_MODULUS)
    r = 0.5 * imp.d
    m = analytic.sphere_mass(imp.d, imp.rho)
    y_eff = analytic.youngs_eff(imp.youngs, NU, imp.youngs, NU)
    assert analytic.hertz_max_overlap(m, r, y_eff, imp.speed) > r  # it would pass through
    with pytest.warns(UnresolvedContactWarning) as record:
        res = _run_strict(parse_case(imp.case()))
    assert any("overlaps by" in str(w.message) for w in record)
    for name in SAMPLE_FIELDS:
        assert np.all(np.isfinite(np.asarray(getattr(res.samples, name)))), name
