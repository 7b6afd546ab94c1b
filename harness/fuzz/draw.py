"""Drawing random scenes (``attrition fuzz``): valid two-body scenes in families across the
keyword space, and small assemblies; every draw from one NumPy generator seeded with the
run's seed, in a fixed order, so that the same seed gives the same scenes everywhere."""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from harness.engines.protocol import ProductionEngine
from refmodel import analytic
from refmodel.case.files import parse_case
from refmodel.case.materials import build_tables
from refmodel.case.model import Case
from refmodel.case.tables import Globals
from refmodel.contact import registry
from refmodel.study import advisor, closed_forms

#: the range (log-uniform) each global a normal model needs is drawn from, SI
GLOBAL_RANGES = {"characteristic_velocity": (0.05, 3.0)}


#: the largest elastic peak overlap a scene reaches, over the smaller radius (the
#: reference warns beyond 0.25: outside the small-strain contact law); and the draws of
#: a member's bodies made at most to stay below it (the last is kept regardless)
MAX_STRAIN = 0.1


MAX_REDRAWS = 20


#: scenes of one family (:func:`random_family`): one ensemble, in one engine process
FAMILY = 8


#: the on/off keywords of contact.settings a scene draws (each on with this chance)
SWITCHES = {
    "useVelocityLimit": 0.4,
    "useForceLimit": 0.4,
    "useAttritionLimit": 0.3,
    "outputAttritionSeparate": 0.5,
    "heating_tangential_history": 0.3,
    "changeParticleMass": 0.25,
    "changeParticleSize": 0.25,
}


G = 9.81  # m/s^2


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(10.0 ** rng.uniform(math.log10(lo), math.log10(hi)))


def _material(rng: np.random.Generator, youngs: float) -> dict[str, Any]:
    """A material near Young's modulus ``youngs`` (Pa), never below LIGGGHTS' 5e6 Pa."""
    return {
        "youngsModulus": max(5e6, youngs * _log_uniform(rng, 0.5, 2.0)),
        "poissonsRatio": float(rng.uniform(0.05, 0.49)),
    }


def _interaction(rng: np.random.Generator) -> dict[str, Any]:
    """Restitution above LIGGGHTS' 0.05 (elastic at times), friction from none to 1,
    each wear severity off at times."""
    return {
        "coefficientRestitution": 1.0 if rng.random() < 0.15 else float(rng.uniform(0.1, 1.0)),
        "coefficientFriction": 0.0 if rng.random() < 0.1 else float(rng.uniform(0.05, 1.0)),
        "abrasiveWearSeverity": 0.0 if rng.random() < 0.15 else _log_uniform(rng, 1e-5, 1e-2),
        "erosiveWearSeverity": 0.0 if rng.random() < 0.15 else _log_uniform(rng, 1e-9, 1e-6),
    }


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return np.asarray(v / np.linalg.norm(v))


@dataclass(frozen=True)
class Family:
    """What the members of one ensemble share (refmodel.integrate.ensemble.ensemble_key): the
    normal model, the settings and globals, gravity, the kind of scene; a sphere-wall
    family shares its materials too (LIGGGHTS runs the members of one process against
    the same walls); and the scales the members' sizes, stiffnesses and speeds scatter
    about (a factor 2, 2 and 3), so that one time step suits them all."""

    kind: str  # "pp" or "pw"
    contact: dict[str, Any]
    globals: dict[str, Any]
    gravity: list[float] | None
    diameter: float  # m
    youngs: float  # Pa
    density: float  # kg/m^3
    speed: float  # m/s
    two_types: bool
    materials: dict[str, Any] | None  # shared (pw) or None (pp: each member its own)


def _family(rng: np.random.Generator) -> Family:
    """A normal model of the registry (with the globals it needs); every on/off keyword
    of history/attrition on or off; at times a coating (coatingAttrition) or a species
    the wear consumes (coatingSpeciesName)."""
    names = sorted(registry.NORMAL)
    normal = names[int(rng.integers(len(names)))]
    settings = {k: "on" for k, p in SWITCHES.items() if rng.random() < p}
    globals_: dict[str, Any] = {}
    for name in registry.NORMAL[normal].global_coefficients:
        globals_[Globals.model_fields[name].alias or name] = _log_uniform(rng, *GLOBAL_RANGES[name])
    coating = rng.random()
    if coating < 0.15:
        settings["coatingAttrition"] = "on"
        globals_["coatingInit"] = _log_uniform(rng, 1e-6, 1e-2)
    elif coating < 0.3:
        settings["coatingSpeciesName"] = "coat"
    if any(settings.get(k) == "on" for k in ("changeParticleMass", "changeParticleSize")):
        settings["useAttritionLimit"] = "on"  # a shrinking particle must stop somewhere
    kind = "pw" if rng.random() < 0.4 else "pp"
    hard = rng.random() < 0.1
    family = Family(
        kind=kind,
        contact={"normal": normal, "tangential": "history/attrition", "settings": settings},
        globals=globals_,
        gravity=[0.0, 0.0, -G] if kind == "pw" and rng.random() < 0.4 else None,
        diameter=_log_uniform(rng, 3e-3, 1.5e-2),
        youngs=_log_uniform(rng, 2e9, 5e10) if hard else _log_uniform(rng, 1e7, 5e8),
        density=_log_uniform(rng, 1200.0, 7000.0),
        speed=_log_uniform(rng, 0.1, 3.0),
        two_types=rng.random() < 0.4,
        materials=None,
    )
    if kind == "pw":
        return replace(family, materials=_materials(rng, family))
    return family


def _materials(rng: np.random.Generator, family: Family) -> dict[str, Any]:
    """Materials and interactions of one or two types: maxMoisture with a coating,
    attritionLimit where the settings read it."""
    settings = family.contact["settings"]
    types = 2 if family.two_types else 1
    materials = {str(t): _material(rng, family.youngs) for t in range(1, types + 1)}
    for m in materials.values():
        if settings.get("coatingAttrition") == "on":
            m["maxMoisture"] = 0.0 if rng.random() < 0.5 else 0.5
        if settings.get("useAttritionLimit") == "on":
            m["attritionLimit"] = _log_uniform(rng, 1e-7, 1e-3)
    interactions = {
        f"{i}-{j}": _interaction(rng) for i in range(1, types + 1) for j in range(i, types + 1)
    }
    return {"materials": materials, "interactions": interactions}


def _bodies(rng: np.random.Generator, family: Family) -> tuple[dict[str, Any], float]:
    """A member's bodies (touching; :func:`_place` sets them apart) and walls, and its
    normal impact speed (m/s): angle 0 to 80 degrees from the normal (head-on at times),
    the tangent in the plane of x and the normal or out of it, spins at times."""
    d1 = family.diameter * _log_uniform(rng, 0.5, 2.0)
    rho1 = family.density * _log_uniform(rng, 0.7, 1.4)
    speed = family.speed * _log_uniform(rng, 1.0 / 3.0, 3.0)
    angle = 0.0 if rng.random() < 0.2 else float(rng.uniform(0.0, 80.0))
    u_n = speed * math.cos(math.radians(angle))
    # n: the unit normal from the target (the wall, or sphere 2 at +x) to sphere 1
    if family.kind == "pw":
        normal = np.array([0.0, 0.0, 1.0])
        tangent = np.array([1.0, 0.0, 0.0]) if rng.random() < 0.7 else _unit(rng) * [1, 1, 0]
    else:
        normal = np.array([-1.0, 0.0, 0.0])
        tangent = np.array([0.0, 1.0, 0.0]) if rng.random() < 0.7 else _unit(rng) * [0, 1, 1]
    tangent = tangent / np.linalg.norm(tangent)
    velocity = -u_n * normal + speed * math.sin(math.radians(angle)) * tangent
    # a surface speed like the impact's, about any axis
    omega = np.zeros(3) if rng.random() < 0.5 else rng.uniform(-1.0, 1.0, 3) * 2.0 * speed / d1
    t2 = 2 if family.two_types else 1
    first: dict[str, Any] = {
        "type": 1,
        "diameter": d1,
        "density": rho1,
        "velocity": [float(v) for v in velocity],
        "omega": [float(w) for w in omega],
    }
    data: dict[str, Any] = {}
    if family.kind == "pw":
        data["particles"] = [first]
        wall: dict[str, Any] = {"type": t2, "plane": "zplane", "offset": 0.0}
        data["walls"] = [wall]
    else:
        second: dict[str, Any] = {
            "type": t2,
            "diameter": d1 * _log_uniform(rng, 0.25, 4.0),
            "density": rho1 * _log_uniform(rng, 1.0 / 3.0, 3.0),
            "velocity": [0.0, 0.0, 0.0],
        }
        if rng.random() < 0.3:  # the target moves too, along the tangent
            drift = 0.3 * speed * float(rng.uniform(-1.0, 1.0)) * tangent
            second["velocity"] = [float(v) for v in drift]
            first["velocity"] = [float(a + b) for a, b in zip(velocity, drift, strict=True)]
        data["particles"] = [first, second]
    if family.contact["settings"].get("coatingSpeciesName"):
        for p in data["particles"]:
            mass = math.pi * p["density"] * p["diameter"] ** 3 / 6.0
            p["species_mass"] = {"coat": mass * _log_uniform(rng, 1e-6, 1e-2)}
    _place(data, family.kind, 0.0)
    return data, u_n


def _limits(rng: np.random.Generator, data: dict[str, Any], u_n: float, f_peak: float) -> None:
    """velocityLimit within 1 % of the normal speed ``u_n`` (m/s) at times, else
    anywhere below twice it; forceLimit 0.2 to 1.2 of the peak force ``f_peak`` (N)."""
    settings = data["contact"]["settings"]
    for inter in data["interactions"].values():
        if settings.get("useVelocityLimit") == "on":
            edge = rng.random() < 0.5
            inter["velocityLimit"] = u_n * (
                1.0 + float(rng.uniform(-0.01, 0.01)) if edge else float(rng.uniform(0.0, 2.0))
            )
        if settings.get("useForceLimit") == "on":
            inter["forceLimit"] = f_peak * float(rng.uniform(0.2, 1.2))


def random_family(rng: np.random.Generator, names: list[str]) -> list[dict[str, Any]]:
    """One ensemble's worth of valid two-body scenes (case files' dicts), one a name:
    they share their family (:class:`Family`), time step and duration. The step resolves
    the shortest contact with 40 to 150 steps; each member starts 5 to 200 steps of
    flight from its touch; the run ends at least 1.2 contact times after the last touch."""
    family = _family(rng)
    members = []
    for name in names:
        data: dict[str, Any] = {
            "name": name,
            "description": "a random scene of attrition fuzz",
            "simulation": {"timestep": 1e-6, "duration": 1e-6},
            "contact": copy.deepcopy(family.contact),
            **({"globals": dict(family.globals)} if family.globals else {}),
            **copy.deepcopy(family.materials or _materials(rng, family)),
        }
        if family.gravity is not None:
            data["simulation"]["gravity"] = family.gravity
        for _ in range(MAX_REDRAWS):  # within the small-strain contact law
            bodies, u_n = _bodies(rng, family)
            data.update(bodies)
            touching = parse_case(_without_limits(data), name)
            t_c, f_peak = _first_contact(touching, u_n)
            # a linear spring's peak overlap is u t_c / pi; Hertz's 2 % less
            if u_n * t_c / math.pi <= MAX_STRAIN * min(p.radius for p in touching.bodies):
                break
        members.append((data, u_n, t_c, f_peak))
    if family.materials is not None:  # shared: limits at the edge of the first member
        first = members[0]
        _limits(rng, first[0], first[1], first[3])
        for data, *_ in members[1:]:
            data["interactions"] = copy.deepcopy(first[0]["interactions"])
    else:
        for data, u_n, _, f_peak in members:
            _limits(rng, data, u_n, f_peak)
    dt = min(m[2] for m in members) / float(rng.uniform(40.0, 150.0))
    ends = []
    for data, u_n, t_c, _ in members:
        flight = float(rng.uniform(5.0, 200.0)) * dt
        _place(data, family.kind, u_n * flight)
        ends.append(flight + t_c * float(rng.uniform(1.2, 2.5)))
    steps = max(1, math.ceil(max(ends) / dt))
    for data, *_ in members:
        data["simulation"].update(
            timestep=dt, duration=steps * dt, output_every=int(rng.integers(1, steps + 1))
        )
    return [m[0] for m in members]


def _without_limits(data: dict[str, Any]) -> dict[str, Any]:
    """``data`` without the limit switches (their values are drawn after the advice)."""
    out = copy.deepcopy(data)
    for k in ("useVelocityLimit", "useForceLimit"):
        out["contact"]["settings"].pop(k, None)
    return out


def _first_contact(case: Case, u_n: float) -> tuple[float, float]:
    """The elastic contact time (s) of sphere 1's first contact at normal speed ``u_n``
    (m/s), from the normal model (refmodel.advisor.contact_time), and Hertz's elastic
    peak normal force (N) there (for Hooke, the scale the force limit is put near)."""
    touch = closed_forms.first_touch(case, 0)
    other = case.bodies[touch.j].type if touch.j is not None else case.walls[touch.wall or 0].type
    tables = build_tables(case)
    ti = case.bodies[0].type - 1
    t_c = advisor.contact_time(case, tables, touch.m_eff, touch.r_eff, ti, other - 1, u_n)
    if t_c is None:
        raise ValueError(f"{case.name}: no contact at normal speed {u_n} m/s")
    f_peak = analytic.hertz_max_force(touch.m_eff, touch.r_eff, touch.y_eff, max(u_n, 1e-6))
    return t_c, float(f_peak)


def _place(data: dict[str, Any], kind: str, gap: float) -> None:
    """Positions: pp, the pair on the x axis ``gap`` (m) apart around the origin; pw,
    the sphere ``gap`` above the plane z = 0."""
    parts = data["particles"]
    if kind == "pw":
        parts[0]["position"] = [0.0, 0.0, 0.5 * parts[0]["diameter"] + gap]
        return
    r1, r2 = 0.5 * parts[0]["diameter"], 0.5 * parts[1]["diameter"]
    parts[0]["position"] = [-(r1 + 0.5 * gap), 0.0, 0.0]
    parts[1]["position"] = [r2 + 0.5 * gap, 0.0, 0.0]


def random_assembly(rng: np.random.Generator, name: str) -> dict[str, Any]:
    """A small assembly (8 to 32 spheres of one family's sizes, a loose random packing
    with random velocities) on a floor, with gravity at times and side walls at times;
    the family's settings (no species: a block gives every sphere the same species
    mass) and materials; 1,000 to 3,000 steps that resolve a contact at the largest
    relative speed with 40 to 100 steps. Checked alone, not as an ensemble."""
    family = _family(rng)
    family.contact["settings"].pop("coatingSpeciesName", None)
    materials = _materials(rng, family)
    n = int(rng.integers(8, 33))
    d = family.diameter
    side = 1.5 * d * (math.ceil(n ** (1.0 / 3.0)) + 1)
    spread = family.speed
    block: dict[str, Any] = {
        "kind": "random",
        "lo": [0.0, 0.0, 0.0],
        "hi": [side, side, side],
        "count": n,
        "diameter_range": [0.8 * d, 1.2 * d],
        "density": family.density,
        "seed": int(rng.integers(2**31)),
        "velocity_spread": spread,
    }
    if family.two_types:
        block["types"] = {"1": 0.5, "2": 0.5}
    else:
        block["type"] = 1
    wall_type = 2 if family.two_types else 1
    walls: list[dict[str, Any]] = [{"type": wall_type, "plane": "zplane", "offset": -0.01 * d}]
    if rng.random() < 0.5:
        walls += [
            {"type": wall_type, "plane": "xplane", "offset": -0.01 * d},
            {"type": wall_type, "plane": "xplane", "offset": side + 0.01 * d},
        ]
    if rng.random() < 0.3:
        walls[0]["velocity"] = [float(rng.uniform(-1.0, 1.0)) * spread, 0.0, 0.0]
    data: dict[str, Any] = {
        "name": name,
        "description": "a random assembly of attrition fuzz",
        "simulation": {"timestep": 1e-6, "duration": 1e-6},
        "contact": family.contact,
        **({"globals": dict(family.globals)} if family.globals else {}),
        **materials,
        "particle_blocks": [block],
        "walls": walls,
    }
    if rng.random() < 0.6:
        data["simulation"]["gravity"] = [0.0, 0.0, -G]
    case = parse_case(_without_limits(data), name)
    advice = advisor.advise(case)
    t_c = min(c.contact_time for c in advice.contacts if c.contact_time is not None)
    # the limits at the edges of a typical sphere's impact on the floor
    a, b = case.material(1), case.material(wall_type)
    f_peak = analytic.hertz_max_force(
        analytic.sphere_mass(d, family.density),
        0.5 * d,
        analytic.youngs_eff(a.youngs_modulus, a.poissons_ratio, b.youngs_modulus, b.poissons_ratio),
        spread,
    )
    _limits(rng, data, spread, float(f_peak))
    dt = t_c / float(rng.uniform(40.0, 100.0))
    steps = int(rng.integers(1000, 3001))
    data["simulation"].update(
        timestep=dt, duration=steps * dt, output_every=int(rng.integers(1, steps + 1))
    )
    return data


@dataclass
class Drawn:
    """The scenes of one seed for one engine, and the draws the engine refused."""

    cases: list[Case]
    data: list[dict[str, Any]]
    refused: dict[str, int] = field(default_factory=dict)


def draw(
    engine: ProductionEngine,
    n: int,
    seed: int,
    prefix: str = "fuzz",
    family_size: int = FAMILY,
    assemblies: bool = False,
) -> Drawn:
    """``n`` scenes the engine can run, drawn with ``seed`` in families of
    ``family_size`` (or ``assemblies``: :func:`random_assembly`); a drawn scene the
    engine cannot run (``not_runnable``) is counted by reason and drawn again. A draw
    the case validator refuses is a bug of this module: CaseError propagates."""
    rng = np.random.default_rng(seed)
    out = Drawn([], [])
    while len(out.cases) < n:
        k = len(out.cases)
        names = [f"{prefix}_{seed}_{k + j}" for j in range(min(family_size, n - k))]
        batch = [random_assembly(rng, names[0])] if assemblies else random_family(rng, names)
        for data in batch:
            case = parse_case(data, data["name"])
            why = engine.not_runnable(case)
            if why is not None:
                reason = why.split(":")[0]
                out.refused[reason] = out.refused.get(reason, 0) + 1
                if sum(out.refused.values()) > 20 * n + 100:
                    raise RuntimeError(f"{engine.name} refuses almost every scene: {out.refused}")
                continue
            # named in the order kept: the refused leave no gaps
            data["name"] = f"{prefix}_{seed}_{len(out.cases)}"
            out.cases.append(case.model_copy(update={"name": data["name"]}))
            out.data.append(data)
    return out
