"""Property-based tests (hypothesis) of ``tangential history/attrition``.

Two levels:

- the batch kernel ``refmodel.wear`` (erosion, abrasion, clamp, wear_batch), many
  examples of arbitrary finite non-negative inputs;
- the time stepper, on small random two-body scenes built as case dicts and run
  with ``refmodel.integrate.runner.run_case``.

Every assertion is an invariant of the model (docs of ``refmodel.wear`` and the
seed ``tangential-history-attrition``), never a number copied from the code's output.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from refmodel.case.errors import CaseError
from refmodel.case.fields import sphere_mass
from refmodel.case.files import parse_case
from refmodel.integrate.results import Result
from refmodel.integrate.runner import run_case
from refmodel.wear.laws import abrasion, clamp, erosion, wear_batch

REL = 1e-12

# ---------------------------------------------------------------------------------
# kernel level
# ---------------------------------------------------------------------------------


def _floats(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, allow_subnormal=False)


# zero, or well inside the normal range: products of five never reach subnormals
POS = _floats(1e-6, 1e6)
NONNEG = st.one_of(st.just(0.0), POS)
SIGNED = st.one_of(POS, POS.map(lambda x: -x))
UNIT = st.one_of(st.sampled_from([0.0, 1.0]), _floats(1e-6, 1.0))

N_CONTACTS = st.shared(st.integers(1, 16), key="n")


def _arrays(elements: st.SearchStrategy[float]) -> st.SearchStrategy[np.ndarray]:
    return N_CONTACTS.flatmap(lambda n: hnp.arrays(np.float64, n, elements=elements))


@st.composite
def batches(draw: st.DrawFn) -> dict[str, Any]:
    """Keyword arguments of wear_batch: N contacts, optional limits, so_far in [0, limit]."""
    kw: dict[str, Any] = {
        "normal_force": draw(_arrays(NONNEG)),
        "sliding_distance": draw(_arrays(NONNEG)),
        "impact_speed": draw(_arrays(NONNEG)),
        "density": draw(_arrays(NONNEG)),
        "diameter": draw(_arrays(NONNEG)),
        "abrasive_severity": draw(_arrays(NONNEG)),
        "erosive_severity": draw(_arrays(NONNEG)),
    }
    if draw(st.booleans()):
        kw["velocity_limit"] = draw(_arrays(NONNEG))
    if draw(st.booleans()):
        kw["force_limit"] = draw(_arrays(NONNEG))
    limit = None
    if draw(st.booleans()):
        limit = draw(_arrays(UNIT))  # attritionLimit is a fraction, 0 <= V_max <= 1
        kw["attrition_limit"] = limit
    frac = draw(_arrays(UNIT))
    if limit is not None:
        kw["attrition_so_far"] = frac * limit  # fl(f L) <= L for f <= 1
    else:
        kw["attrition_so_far"] = frac * draw(st.sampled_from([1.0, 1e-3]))
    return kw


def _requests(kw: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The unclamped erosive and abrasive requests of a wear_batch call."""
    e = erosion(
        kw["impact_speed"],
        kw["density"],
        kw["diameter"],
        kw["erosive_severity"],
        kw.get("velocity_limit"),
    )
    a = abrasion(
        kw["normal_force"],
        kw["sliding_distance"],
        kw["abrasive_severity"],
        kw.get("force_limit"),
    )
    return e, a


@pytest.mark.rule("R6")
@settings(max_examples=400)
@given(batches())
def test_wear_batch_invariants(kw: dict[str, Any]) -> None:
    out = wear_batch(**kw)
    so_far = kw["attrition_so_far"]
    for arr in (out.xi_erosive, out.xi_abrasive, out.attrition):
        assert np.all(np.isfinite(arr))
    assert np.all(out.xi_erosive >= 0.0)
    assert np.all(out.xi_abrasive >= 0.0)
    assert np.all(out.attrition >= so_far), "total decreased"
    # erosive + abrasive increments are the change of the total
    inc = out.xi_erosive + out.xi_abrasive
    scale = np.maximum(out.attrition, inc)
    assert np.all(np.abs(inc - (out.attrition - so_far)) <= REL * scale)
    req_e, req_a = _requests(kw)
    # a request is never exceeded, and both parts are scaled alike
    assert np.all(out.xi_erosive <= req_e)
    assert np.all(out.xi_abrasive <= req_a)
    assert np.all(
        np.abs(out.xi_erosive * req_a - out.xi_abrasive * req_e)
        <= REL * np.maximum(out.xi_erosive * req_a, out.xi_abrasive * req_e)
    )
    # with or without a limit, no particle loses more than its whole volume
    given_limit = kw.get("attrition_limit")
    limit = 1.0 if given_limit is None else np.minimum(given_limit, 1.0)
    assert np.all(out.attrition <= limit), "total above the attrition limit"
    granted_whole = (out.xi_erosive == req_e) & (out.xi_abrasive == req_a)
    on_the_cap = out.attrition == limit
    assert np.all(granted_whole | on_the_cap)
    overflow = req_e + req_a > (limit - so_far) * (1.0 + 4 * np.finfo(float).eps)
    assert np.all(on_the_cap[overflow]), "an overflowing request must land on the limit"
    assert np.all(out.attrition_limited[overflow])


@pytest.mark.rule("R4")
@settings(max_examples=300)
@given(st.one_of(st.just(0.0), SIGNED), POS, POS, POS, NONNEG)
def test_velocity_limit_is_strict(u: float, rho: float, d: float, a_e: float, u0: float) -> None:
    xi = float(erosion(u, rho, d, a_e, u0))
    assert (xi == 0.0) == (abs(u) <= u0)
    assert float(erosion(u, rho, d, a_e, abs(u))) == 0.0  # |u| == u0 does not erode
    if u != 0.0:
        assert float(erosion(u, rho, d, a_e, np.nextafter(abs(u), 0.0))) > 0.0
    out = wear_batch(
        normal_force=0.0,
        sliding_distance=0.0,
        impact_speed=u,
        density=rho,
        diameter=d,
        abrasive_severity=0.0,
        erosive_severity=a_e,
        velocity_limit=u0,
    )
    assert bool(out.velocity_limited) == (abs(u) <= u0)
    assert (float(out.xi_erosive) == 0.0) == (abs(u) <= u0)


@pytest.mark.rule("R5")
@settings(max_examples=300)
@given(SIGNED, POS, POS, NONNEG)
def test_force_limit_is_strict(fn: float, ds: float, a_a: float, fmin: float) -> None:
    xi = float(abrasion(fn, ds, a_a, fmin))
    assert (xi == 0.0) == (abs(fn) < fmin)
    assert float(abrasion(fn, ds, a_a, abs(fn))) > 0.0  # |F| == Fmin abrades
    assert float(abrasion(fn, ds, a_a, np.nextafter(abs(fn), np.inf))) == 0.0
    out = wear_batch(
        normal_force=fn,
        sliding_distance=ds,
        impact_speed=0.0,
        density=0.0,
        diameter=0.0,
        abrasive_severity=a_a,
        erosive_severity=0.0,
        force_limit=fmin,
    )
    assert bool(out.force_limited) == (abs(fn) < fmin)
    assert (float(out.xi_abrasive) == 0.0) == (abs(fn) < fmin)


@settings(max_examples=300)
@given(_arrays(NONNEG), _arrays(NONNEG), _arrays(NONNEG), _arrays(NONNEG))
def test_erosion_scales_as_u_squared(
    u: np.ndarray, rho: np.ndarray, d: np.ndarray, a_e: np.ndarray
) -> None:
    xi = erosion(u, rho, d, a_e)
    assert np.all(np.isfinite(xi)) and np.all(xi >= 0.0)
    np.testing.assert_allclose(erosion(2.0 * u, rho, d, a_e), 4.0 * xi, rtol=REL, atol=0.0)
    np.testing.assert_allclose(erosion(-u, rho, d, a_e), xi, rtol=0.0, atol=0.0)
    # linear in density, diameter and severity
    np.testing.assert_allclose(erosion(u, 3.0 * rho, d, a_e), 3.0 * xi, rtol=REL, atol=0.0)
    np.testing.assert_allclose(erosion(u, rho, 3.0 * d, a_e), 3.0 * xi, rtol=REL, atol=0.0)
    np.testing.assert_allclose(erosion(u, rho, d, 3.0 * a_e), 3.0 * xi, rtol=REL, atol=0.0)


@settings(max_examples=300)
@given(_arrays(NONNEG), _arrays(NONNEG), _arrays(NONNEG), _arrays(NONNEG), _floats(1e-3, 1e3))
def test_abrasion_linear_in_force_and_distance(
    fn: np.ndarray, ds: np.ndarray, ds2: np.ndarray, a_a: np.ndarray, k: float
) -> None:
    xi = abrasion(fn, ds, a_a)
    assert np.all(np.isfinite(xi)) and np.all(xi >= 0.0)
    np.testing.assert_allclose(abrasion(k * fn, ds, a_a), k * xi, rtol=REL, atol=0.0)
    np.testing.assert_allclose(abrasion(fn, k * ds, a_a), k * xi, rtol=REL, atol=0.0)
    np.testing.assert_allclose(abrasion(-fn, ds, a_a), xi, rtol=0.0, atol=0.0)
    np.testing.assert_allclose(
        abrasion(fn, ds + ds2, a_a), xi + abrasion(fn, ds2, a_a), rtol=REL, atol=0.0
    )


@pytest.mark.rule("R6")
@settings(max_examples=300)
@given(_arrays(NONNEG), _arrays(NONNEG), _arrays(NONNEG))
def test_clamp_without_cap_grants_everything(
    e: np.ndarray, a: np.ndarray, so_far: np.ndarray
) -> None:
    c = clamp(e, a, so_far, np.inf)
    assert np.array_equal(c.erosive, e)
    assert np.array_equal(c.abrasive, a)
    assert np.array_equal(c.total, so_far + (e + a))
    assert not np.any(c.limited)


@pytest.mark.rule("R6")
@settings(max_examples=300)
@given(_arrays(NONNEG), _arrays(NONNEG), _arrays(UNIT), _arrays(st.one_of(UNIT, NONNEG)))
def test_clamp_lands_on_cap(
    e: np.ndarray, a: np.ndarray, frac: np.ndarray, cap: np.ndarray
) -> None:
    so_far = frac * cap
    c = clamp(e, a, so_far, cap)
    assert np.all(c.erosive >= 0.0) and np.all(c.abrasive >= 0.0)
    assert np.all(c.erosive <= e) and np.all(c.abrasive <= a)
    assert np.all((c.total >= so_far) & (c.total <= cap))
    assert np.all(c.total[c.limited] == cap[c.limited])
    assert np.array_equal(c.erosive[~c.limited], e[~c.limited])
    assert np.array_equal(c.abrasive[~c.limited], a[~c.limited])


# ---------------------------------------------------------------------------------
# stepper level
# ---------------------------------------------------------------------------------

DT = 1e-6
MAX_STEPS = 1500
EPS = float(np.finfo(float).eps)


def _unit(draw: st.DrawFn, min_along: float, axis: np.ndarray) -> np.ndarray:
    """A random unit vector with a component >= min_along along unit vector ``axis``."""
    v = np.array([draw(_floats(-1.0, 1.0)) for _ in range(3)])
    norm = float(np.linalg.norm(v))
    v = v / norm if norm > 1e-3 else axis.copy()
    along = float(v @ axis)
    if along < min_along:  # tilt towards axis until the component is large enough
        perp = v - along * axis
        pn = float(np.linalg.norm(perp))
        perp = perp / pn if pn > 1e-12 else np.zeros(3)
        v = min_along * axis + math.sqrt(1.0 - min_along**2) * perp
        v = v / np.linalg.norm(v)
    return v


def _log_uniform(lo_exp: float, hi_exp: float) -> st.SearchStrategy[float]:
    return _floats(lo_exp, hi_exp).map(lambda x: float(10.0**x))


def _sometimes_zero(values: st.SearchStrategy[float]) -> st.SearchStrategy[float]:
    """Zero in about a quarter of the draws, else from ``values``."""
    return st.integers(0, 3).flatmap(lambda k: st.just(0.0) if k == 0 else values)


def _on_off(flag: bool) -> str:
    return "on" if flag else "off"


def _case(
    settings_: dict[str, Any],
    materials: dict[str, Any],
    interactions: dict[str, Any],
    globals_: dict[str, Any],
    particles: list[dict[str, Any]],
    wall: dict[str, Any] | None,
    steps: int,
    gravity: list[float],
    output_every: int,
) -> dict[str, Any]:
    case: dict[str, Any] = {
        "name": "property_scene",
        "simulation": {
            "timestep": DT,
            "duration": steps * DT,
            "gravity": gravity,
            "output_every": output_every,
        },
        "contact": {"normal": "hertz", "tangential": "history/attrition", "settings": settings_},
        "materials": materials,
        "interactions": interactions,
        "globals": globals_,
        "particles": particles,
    }
    if wall is not None:
        case["walls"] = [wall]
    return case


@st.composite
def scenes(draw: st.DrawFn) -> dict[str, Any]:
    """A short scene as a case dict: one or two spheres approaching, optional zplane wall."""
    n_particles = draw(st.integers(1, 2))
    has_wall = True if n_particles == 1 else draw(st.booleans())
    n_types = draw(st.integers(1, 2))
    types = [draw(st.integers(1, n_types)) for _ in range(n_particles)]
    diameters = [draw(_floats(0.005, 0.02)) for _ in range(n_particles)]
    densities = [draw(_floats(1000.0, 4000.0)) for _ in range(n_particles)]

    mechanism = draw(st.sampled_from(["none", "coating", "species"]))
    change_mass, change_size = draw(st.booleans()), draw(st.booleans())
    use_attrition_limit = draw(st.booleans())
    # A particle that changes mass or size must have a cap below 1 (the validator
    # refuses the others, see test_whole_particle_loss_is_refused).
    shrinking = change_mass or change_size
    if shrinking and mechanism == "none":
        use_attrition_limit = True
    switches = {
        "useAttritionLimit": use_attrition_limit,
        "useVelocityLimit": draw(st.booleans()),
        "useForceLimit": draw(st.booleans()),
        "changeParticleMass": change_mass,
        "changeParticleSize": change_size,
        "outputAttritionSeparate": draw(st.booleans()),
        "coatingAttrition": mechanism == "coating",
    }
    settings_: dict[str, Any] = {k: _on_off(v) for k, v in switches.items()}
    if mechanism == "species":
        settings_["coatingSpeciesName"] = "coat"

    below_one = st.one_of(st.just(0.0), _floats(1e-6, 0.99))
    up_to_one = st.one_of(st.sampled_from([0.0, 1.0]), _floats(1e-6, 1.0))
    materials = {}
    for t in range(1, n_types + 1):
        mat: dict[str, Any] = {
            "youngsModulus": draw(_floats(5e6, 5e7)),
            "poissonsRatio": draw(_floats(0.2, 0.45)),
        }
        if use_attrition_limit:
            limit = draw(below_one if shrinking else up_to_one)
            mat["attritionLimit"] = draw(st.sampled_from([limit, limit * 1e-3]))
        if mechanism == "coating":
            mat["maxMoisture"] = draw(st.one_of(st.just(0.0), _floats(0.01, 0.5)))
        materials[str(t)] = mat

    interactions = {}
    for i in range(1, n_types + 1):
        for j in range(i, n_types + 1):
            inter: dict[str, Any] = {
                "coefficientRestitution": draw(_floats(0.3, 1.0)),
                "coefficientFriction": draw(_floats(0.0, 1.0)),
                # up to values that exhaust any cap in one contact
                "abrasiveWearSeverity": draw(_sometimes_zero(_log_uniform(-4, 3))),
                "erosiveWearSeverity": draw(_sometimes_zero(_log_uniform(-9, -1))),
            }
            if switches["useVelocityLimit"]:
                inter["velocityLimit"] = draw(_floats(0.0, 3.0))
            if switches["useForceLimit"]:
                inter["forceLimit"] = draw(st.one_of(st.just(0.0), _log_uniform(-3, 2)))
            interactions[f"{i}-{j}"] = inter

    globals_: dict[str, Any] = {}
    if mechanism == "coating":
        globals_["coatingInit"] = draw(_floats(0.0, 0.05))

    # particle 0 above the wall (if any) moving towards it; particle 1 off particle 0
    # along n, moving towards it
    z_axis = np.array([0.0, 0.0, 1.0])
    r = [0.5 * d for d in diameters]
    x0, v0 = np.zeros(3), np.zeros(3)
    wall = None
    first_touch = math.inf  # s, if nothing else moved
    if has_wall:
        offset = draw(_floats(-0.01, 0.01))
        gap = draw(_floats(5e-5, 2e-4))
        x0 = np.array([0.0, 0.0, offset + r[0] + gap])
        v0 = draw(_floats(0.1, 3.0)) * _unit(draw, 0.3, -z_axis)
        wall = {"type": draw(st.integers(1, n_types)), "plane": "zplane", "offset": offset}
        first_touch = gap / -float(v0[2])
    positions, velocities = [x0], [v0]
    if n_particles == 2:
        n = _unit(draw, 0.7, z_axis) if has_wall else _unit(draw, -1.0, z_axis)
        gap = draw(_floats(5e-5, 2e-4))
        v1 = draw(_floats(0.1, 3.0)) * _unit(draw, 0.3, -n)
        if not has_wall and draw(st.booleans()):
            v0 = draw(_floats(0.1, 3.0)) * _unit(draw, 0.3, n)
        if float((v0 - v1) @ n) <= 0.0:
            v0 = np.zeros(3)  # particle 0 would outrun particle 1: start it at rest
        approach = float((v0 - v1) @ n)
        assert approach > 0.0
        positions = [x0, x0 + (r[0] + r[1] + gap) * n]
        velocities = [v0, v1]
        first_touch = min(first_touch, gap / approach)

    particles = []
    for k in range(n_particles):
        p: dict[str, Any] = {
            "type": types[k],
            "diameter": diameters[k],
            "density": densities[k],
            "position": [float(c) for c in positions[k]],
            "velocity": [float(c) for c in velocities[k]],
        }
        if draw(st.booleans()):
            p["omega"] = [draw(_floats(-100.0, 100.0)) for _ in range(3)]
        if mechanism == "coating":
            p["surfaceLiquidContent"] = draw(st.one_of(st.just(0.0), _floats(0.0, 1.0)))
            if draw(st.booleans()):
                p["coating"] = draw(_floats(0.0, 0.05))
        if mechanism == "species":
            share = draw(below_one if shrinking else st.one_of(st.just(1.0), _floats(0.0, 1.0)))
            mass = sphere_mass(diameters[k], densities[k])
            p["species_mass"] = {"coat": mass if share == 1.0 else share * mass}
        particles.append(p)

    # long enough to reach the first contact where possible, never above MAX_STEPS
    steps = draw(st.integers(200, MAX_STEPS))
    if math.isfinite(first_touch):
        steps = max(
            steps, min(MAX_STEPS, math.ceil(first_touch / DT) + draw(st.integers(100, 800)))
        )
    gravity = draw(st.sampled_from([[0.0, 0.0, 0.0], [0.0, 0.0, -9.81]]))
    output_every = draw(st.sampled_from([1, 7, 50]))
    return _case(
        settings_, materials, interactions, globals_, particles, wall, steps, gravity, output_every
    )


def _run(case_dict: dict[str, Any]) -> Result:
    case = parse_case(case_dict)
    assert case.simulation.steps <= MAX_STEPS
    return run_case(case)


def _check_scene(case_dict: dict[str, Any]) -> Result:
    """Run a scene and assert every invariant over its recorded samples."""
    res = _run(case_dict)
    s = res.samples
    cset = case_dict["contact"]["settings"]

    def on(keyword: str) -> bool:
        return bool(cset.get(keyword, "off") == "on")

    p = res.scene.particles
    a = np.array(s.attrition)  # (samples, particles)

    for name in (f.name for f in dataclasses.fields(s) if f.name != "step"):
        assert np.all(np.isfinite(np.array(getattr(s, name)))), f"non-finite {name}"
    assert np.array_equal(a[-1], res.attrition)

    assert np.all(a >= 0.0)
    assert np.all(np.diff(a, axis=0) >= 0.0), "attrition decreased"

    mats = [case_dict["materials"][str(q["type"])] for q in case_dict["particles"]]
    coating0 = np.array(p.coating0)
    if on("useAttritionLimit"):
        limit = np.array([m["attritionLimit"] for m in mats])
        bound = limit * coating0 if on("coatingAttrition") else limit
        assert np.all(a <= bound), "attrition above attritionLimit"
    if on("coatingAttrition"):
        assert np.all(coating0 - a >= 0.0), "coating went negative"
        assert np.all(res.coating >= 0.0)
        for k, q in enumerate(case_dict["particles"]):
            max_moisture = mats[k]["maxMoisture"]
            if max_moisture > 0.0 and q["surfaceLiquidContent"] >= max_moisture:
                assert np.all(a[:, k] == 0.0), f"wet particle {k} lost coating"
    if "coatingSpeciesName" in cset:
        species0 = np.array(p.species0)
        # the cap is species0 / mass0, so species0 - cap * mass0 may be off by an ulp
        assert np.all(species0 - a * p.mass0 >= -2.0 * EPS * species0), "species mass < 0"
        assert np.all(res.species_mass >= 0.0)

    ero, abr = np.array(s.erosive), np.array(s.abrasive)
    assert np.all(ero >= 0.0) and np.all(abr >= 0.0)
    if on("outputAttritionSeparate"):
        np.testing.assert_allclose(ero + abr, a, rtol=REL, atol=1e-18)

    mass, radius = np.array(s.mass), np.array(s.radius)
    for values, switch, initial in (
        (mass, "changeParticleMass", p.mass0),
        (radius, "changeParticleSize", p.radius0),
    ):
        if on(switch):
            assert np.all(values > 0.0), f"{switch}: not positive"
            assert np.all(np.diff(values, axis=0) <= 0.0), f"{switch}: grew"
            assert np.all(values <= initial)
        else:
            assert np.all(values == initial), f"{switch} off but changed"
    return res


@pytest.mark.rule("R6", "R10", "R11", "R12", "R13", "R14")
@settings(max_examples=25, deadline=None)
@given(scenes())
def test_stepper_invariants(case_dict: dict[str, Any]) -> None:
    _check_scene(case_dict)


# -- a particle that may lose its whole volume ----------------------------------------


def _whole_loss_case(
    variant: str,
    diameter: float = 0.01,
    density: float = 2500.0,
    speed: float = 1.0,
    requested: float = 1.25,
    change_mass: bool = True,
    change_size: bool = False,
) -> dict[str, Any]:
    """One sphere dropped on a zplane whose first impact asks for ``requested`` (> 1) of
    its volume: erosion only, nothing capping it below 1.

    variant: "unlimited" (no limit), "limit_one" (attritionLimit = 1, allowed by the
    schema), "species_whole" (species_mass = the particle mass, allowed by the schema)."""
    gap = 1e-4
    settings_ = {
        "changeParticleMass": _on_off(change_mass),
        "changeParticleSize": _on_off(change_size),
    }
    material: dict[str, Any] = {"youngsModulus": 5e6, "poissonsRatio": 0.3}
    particle: dict[str, Any] = {
        "type": 1,
        "diameter": diameter,
        "density": density,
        "position": [0.0, 0.0, 0.5 * diameter + gap],
        "velocity": [0.0, 0.0, -speed],
    }
    if variant == "limit_one":
        settings_["useAttritionLimit"] = "on"
        material["attritionLimit"] = 1.0
    elif variant == "species_whole":
        settings_["coatingSpeciesName"] = "coat"
        particle["species_mass"] = {"coat": sphere_mass(diameter, density)}
    inter = {
        "coefficientRestitution": 0.9,
        "coefficientFriction": 0.3,
        "abrasiveWearSeverity": 0.0,
        "erosiveWearSeverity": requested / (speed**2 * density * diameter),
    }
    steps = min(MAX_STEPS, math.ceil(gap / speed / DT) + 300)
    return _case(
        settings_,
        {"1": material},
        {"1-1": inter},
        {},
        [particle],
        {"type": 1, "plane": "zplane", "offset": 0.0},
        steps,
        [0.0, 0.0, 0.0],
        1,
    )


@st.composite
def whole_loss_scenes(draw: st.DrawFn, variant: str) -> dict[str, Any]:
    change_mass = draw(st.booleans())
    return _whole_loss_case(
        variant,
        diameter=draw(_floats(0.005, 0.02)),
        density=draw(_floats(1000.0, 4000.0)),
        speed=draw(_floats(0.5, 3.0)),
        requested=draw(_floats(1.1, 10.0)),
        change_mass=change_mass,
        change_size=True if not change_mass else draw(st.booleans()),
    )


@pytest.mark.rule("R14")
@pytest.mark.parametrize("variant", ["unlimited", "limit_one", "species_whole"])
@settings(max_examples=10, deadline=None)
@given(data=st.data())
def test_whole_particle_loss_is_refused(variant: str, data: st.DataObject) -> None:
    """A scene where changeParticleMass/Size could wear a particle away whole (no cap
    below 1) is refused before it runs, naming the particle and the reason."""
    case_dict = data.draw(whole_loss_scenes(variant))
    with pytest.raises(CaseError, match=r"particles\[0\]: .* bounded below 1"):
        parse_case(case_dict)


@pytest.mark.rule("R6")
@settings(max_examples=25, deadline=None)
@given(whole_loss_scenes("unlimited"))
def test_attrition_never_exceeds_the_whole_particle(case_dict: dict[str, Any]) -> None:
    """Without mass or size change, an overflowing request still stops at 1: the first
    impact asks for 1.1 to 10 of the volume, the cap scales it to land exactly on 1
    (R6), and nothing is added after."""
    settings_ = case_dict["contact"]["settings"]
    settings_["changeParticleMass"] = settings_["changeParticleSize"] = "off"
    result = run_case(parse_case(case_dict))
    attrition = np.asarray(result.samples.attrition)[:, 0]
    assert attrition[0] == 0.0 and np.all(attrition <= 1.0)
    assert attrition[-1] == 1.0  # exactly the cap: a model that never erodes, or caps below, fails
    assert np.all(np.isfinite(np.asarray(result.samples.x)))
