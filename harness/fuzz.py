"""Random scenes in a production engine against the reference (``attrition fuzz``).

Hand-chosen cases miss what nobody thought of; this module searches instead. It draws
valid two-body scenes across the keyword space (:func:`random_scene`): Hertz or Hooke,
sphere-sphere or sphere-wall, sizes, densities, speeds, impact angles and spins, every
setting of ``tangential history/attrition`` on or off, and the limits placed at the
edge of what the impact reaches (a velocityLimit within 1 % of the normal speed, a
forceLimit near the peak force, an attritionLimit the run may or may not reach). A
scene the engine cannot run (its limits: ``not_runnable``) is drawn again; the counts
of those are reported.

The scenes run as ensembles (harness.ensemble: one engine process for many members,
and one reference ensemble), compared member by member at the last step with the
single-case tolerances. Each disagreeing scene is then shrunk (:func:`shrink`): the
simplifications of :data:`SIMPLIFICATIONS` are tried one after the other, and each is
kept if the scene, checked alone as ``attrition check`` checks it (every sample, not
only the last), still disagrees. What is left is written as a case file that
reproduces the disagreement with ``attrition check FILE --engine ENGINE``.

Everything is drawn from one NumPy generator seeded with the run's seed, in a fixed
order: the same seed gives the same scenes on every machine.
"""

from __future__ import annotations

import copy
import json
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from harness.compare import check_case
from harness.engines import ProductionEngine, production_engine
from harness.ensemble import EnsembleCheck, check_ensemble
from refmodel import analytic
from refmodel.case.errors import CaseError
from refmodel.case.files import parse_case
from refmodel.case.materials import build_tables
from refmodel.case.model import Case
from refmodel.case.tables import Contact, Globals
from refmodel.case.writer import case_toml
from refmodel.contact import registry
from refmodel.study import advisor, closed_forms

#: the seed ``attrition fuzz`` uses when given none
DEFAULT_SEED = 20261217
#: simplification attempts a disagreement's shrinking makes at most
SHRINK_BUDGET = 80
#: disagreements shrunk by default (each some SHRINK_BUDGET engine runs; the others
#: are written as drawn)
SHRINK_AT_MOST = 3
#: disagreements confirmed by a check alone at most (the rest are reported unconfirmed)
RECHECK_AT_MOST = 20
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
    """What the members of one ensemble share (refmodel.ensemble.ensemble_key): the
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


# -- shrinking --------------------------------------------------------------------------

Simplification = Callable[[dict[str, Any]], Iterator[dict[str, Any]]]


def _each_setting_off(data: dict[str, Any]) -> Iterator[dict[str, Any]]:
    for key in list(data["contact"].get("settings", {})):
        out = copy.deepcopy(data)
        del out["contact"]["settings"][key]
        if key == "coatingSpeciesName":
            for p in out.get("particles", []):
                p.pop("species_mass", None)
        if key == "coatingAttrition":
            out.get("globals", {}).pop("coatingInit", None)
            for m in out["materials"].values():
                m.pop("maxMoisture", None)
        yield out


def _unused_values_out(data: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """Values no setting reads any more (after a setting went off)."""
    out = copy.deepcopy(data)
    on = {k for k, v in out["contact"].get("settings", {}).items() if v == "on"}
    for inter in out["interactions"].values():
        if "useVelocityLimit" not in on:
            inter.pop("velocityLimit", None)
        if "useForceLimit" not in on:
            inter.pop("forceLimit", None)
    if "useAttritionLimit" not in on:
        for m in out["materials"].values():
            m.pop("attritionLimit", None)
    if out != data:
        yield out


def _each_severity_zero(data: dict[str, Any]) -> Iterator[dict[str, Any]]:
    for pair, inter in data["interactions"].items():
        for key in ("abrasiveWearSeverity", "erosiveWearSeverity"):
            if inter.get(key):
                out = copy.deepcopy(data)
                out["interactions"][pair][key] = 0.0
                yield out


def _motion_simpler(data: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """No spin, no gravity, no wall motion, a target at rest, no out-of-plane motion."""
    for k, p in enumerate(data.get("particles", [])):
        if any(p.get("omega", [0.0] * 3)):
            out = copy.deepcopy(data)
            out["particles"][k].pop("omega")
            yield out
    if any(data["simulation"].get("gravity", [0.0] * 3)):
        out = copy.deepcopy(data)
        out["simulation"].pop("gravity")
        yield out
    for k, w in enumerate(data.get("walls", [])):
        if any(w.get("velocity", [0.0] * 3)):
            out = copy.deepcopy(data)
            out["walls"][k].pop("velocity")
            yield out
    for k, p in enumerate(data.get("particles", [])):
        v = p.get("velocity", [0.0] * 3)
        if k > 0 and any(v):
            out = copy.deepcopy(data)
            first = out["particles"][0]["velocity"]
            out["particles"][0]["velocity"] = [a - b for a, b in zip(first, v, strict=True)]
            out["particles"][k]["velocity"] = [0.0, 0.0, 0.0]
            yield out
        axis = 2 if not data.get("walls") else 1  # out of the plane of the impact
        if v[axis] != 0.0:
            out = copy.deepcopy(data)
            out["particles"][k]["velocity"][axis] = 0.0
            yield out


def _bodies_alike(data: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """One type for all; the second sphere as the first."""
    if len(data["materials"]) > 1:
        out = copy.deepcopy(data)
        out["materials"] = {"1": out["materials"]["1"]}
        out["interactions"] = {"1-1": out["interactions"]["1-1"]}
        for p in out.get("particles", []):
            p["type"] = 1
        for block in out.get("particle_blocks", []):
            block.pop("types", None)
            block["type"] = 1
        for w in out.get("walls", []):
            w["type"] = 1
        yield out
    parts = data.get("particles", [])
    if len(parts) == 2:
        gap = parts[1]["position"][0] - parts[0]["position"][0]
        gap -= 0.5 * (parts[0]["diameter"] + parts[1]["diameter"])
        for key in ("diameter", "density"):
            if parts[1][key] != parts[0][key]:
                out = copy.deepcopy(data)
                out["particles"][1][key] = parts[0][key]
                # the same gap between the surfaces
                out["particles"][1]["position"][0] = (
                    parts[0]["position"][0]
                    + gap
                    + 0.5 * (parts[0]["diameter"] + out["particles"][1]["diameter"])
                )
                yield out


def _models_simpler(data: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """The default normal model (without the globals only the other needs); elastic,
    frictionless."""
    default = Contact.model_fields["normal"].default
    normal = data["contact"].get("normal", default)
    if normal != default:
        out = copy.deepcopy(data)
        out["contact"]["normal"] = default
        needed = set(registry.NORMAL[default].global_coefficients)
        for name in set(registry.NORMAL[normal].global_coefficients) - needed:
            out.get("globals", {}).pop(Globals.model_fields[name].alias or name, None)
        yield out
    for pair, inter in data["interactions"].items():
        for key, value in (("coefficientRestitution", 1.0), ("coefficientFriction", 0.0)):
            if inter[key] != value:
                out = copy.deepcopy(data)
                out["interactions"][pair][key] = value
                yield out


def _shorter(data: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """Half the run; every sample."""
    sim = data["simulation"]
    steps = round(sim["duration"] / sim["timestep"])
    if steps > 1:
        out = copy.deepcopy(data)
        out["simulation"]["duration"] = (steps // 2) * sim["timestep"]
        out["simulation"]["output_every"] = min(sim.get("output_every", 100), steps // 2)
        yield out


def _rounder(data: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """Material and interaction numbers to two significant digits."""

    def two(x: float) -> float:
        return float(f"{x:.2g}")

    out = copy.deepcopy(data)
    for table in ("materials", "interactions"):
        for props in out[table].values():
            for key, value in props.items():
                if isinstance(value, float):
                    props[key] = two(value)
    if out != data:
        yield out


#: the simplifications, tried in this order, each to every scene it applies to
SIMPLIFICATIONS: tuple[Simplification, ...] = (
    _each_setting_off,
    _unused_values_out,
    _each_severity_zero,
    _motion_simpler,
    _bodies_alike,
    _models_simpler,
    _rounder,
    _shorter,
)


def shrink(
    data: dict[str, Any],
    disagrees: Callable[[Case], bool],
    budget: int = SHRINK_BUDGET,
) -> tuple[dict[str, Any], int]:
    """The smallest scene found from ``data`` that still ``disagrees``, and the checks
    made; simplifications that give an invalid case are passed over."""
    current, tried = data, 0
    changed = True
    while changed and tried < budget:
        changed = False
        for simplify in SIMPLIFICATIONS:
            for candidate in simplify(current):
                if tried >= budget:
                    break
                try:
                    case = parse_case(candidate, candidate["name"])
                except CaseError:
                    continue
                tried += 1
                if disagrees(case):
                    current, changed = candidate, True
                    break
    return current, tried


# -- the run ----------------------------------------------------------------------------


@dataclass
class Disagreement:
    """A scene engine and reference disagree on."""

    member: int
    case: str
    quantity: str
    #: its error as a multiple of the tolerance, at the last step
    ratio: float
    error: str | None = None
    #: whether it disagrees checked alone too (beyond RECHECK_AT_MOST: not rechecked)
    confirmed: bool = False
    #: the case file written (shrunk, or as drawn beyond SHRINK_AT_MOST)
    path: Path | None = None
    shrunk: bool = False
    shrink_checks: int = 0
    #: the settings and values the shrunk scene still has
    uses: list[str] = field(default_factory=list)


@dataclass
class FuzzResult:
    engine: str
    binary: str
    seed: int
    scenes: int
    refused: dict[str, int]
    disagreements: list[Disagreement]
    engine_s: float
    reference_s: float
    wall_s: float
    kinds: dict[str, int] = field(default_factory=dict)
    #: scenes that differed in the ensemble but agree checked alone
    agree_alone: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return not self.disagreements

    def summary(self) -> dict[str, Any]:
        return {
            "engine": self.engine,
            "binary": self.binary,
            "seed": self.seed,
            "scenes": self.scenes,
            "kinds": self.kinds,
            "refused_draws": self.refused,
            "differ_in_ensemble_only": self.agree_alone,
            "disagreements": [
                {
                    "case": d.case,
                    "quantity": d.quantity,
                    "ratio_to_tolerance": d.ratio,
                    "error": d.error,
                    "file": None if d.path is None else d.path.name,
                    "confirmed_alone": d.confirmed,
                    "shrunk": d.shrunk,
                    "shrink_checks": d.shrink_checks,
                    "uses": d.uses,
                }
                for d in self.disagreements
            ],
            "engine_s": self.engine_s,
            "reference_s": self.reference_s,
            "wall_s": self.wall_s,
            "passed": self.passed,
        }


def uses(data: dict[str, Any]) -> list[str]:
    """What a scene switches on: its on settings and its non-zero severities and limits."""
    out = [f"{k}={v}" for k, v in data["contact"].get("settings", {}).items()]
    out.append(f"normal={data['contact'].get('normal', 'hertz')}")
    for inter in data["interactions"].values():
        for key, value in inter.items():
            if key not in ("coefficientRestitution", "coefficientFriction") and value:
                out.append(key)
    return sorted(set(out))


Bad = tuple[int, str, float, str | None]


@dataclass
class Checked:
    """The members that disagree, each (member, worst quantity, its error as a multiple
    of its tolerance, the engine's error if it failed), and the wall times (s)."""

    bad: list[Bad]
    engine_s: float = 0.0
    reference_s: float = 0.0
    processes: int = 0


def check_scenes(
    cases: list[Case],
    engine: str,
    binary: str,
    workroot: Path,
    tick: Callable[[int], None] | None = None,
) -> Checked:
    """Run ``cases`` as ensembles in ``engine`` and in the reference, in groups of one
    mechanics-only reason; a group whose engine run fails is run again member by
    member, to name the members that fail. ``tick(members)`` after each group."""
    eng = production_engine(engine)
    by_reason: dict[str | None, list[int]] = {}
    for k, c in enumerate(cases):
        by_reason.setdefault(eng.mechanics_only_reason(c), []).append(k)
    out = Checked([])

    def run(indices: list[int], where: str) -> EnsembleCheck:
        result = check_ensemble([cases[k] for k in indices], engine, binary, workroot / where)
        out.engine_s += result.engine_s
        out.reference_s += result.reference_s
        out.processes += result.processes
        return result

    for g, indices in enumerate(by_reason.values()):
        result = run(indices, f"g{g}")
        if tick is not None:
            tick(len(indices))
        if result.error is None:
            out.bad += _bad_members(result, indices)
            continue
        for k in indices:
            out.bad += _bad_members(run([k], f"m{k}"), [k])
    out.bad.sort()
    return out


def _bad_members(result: EnsembleCheck, indices: list[int]) -> list[Bad]:
    if result.error is not None:
        return [(indices[0], "", math.inf, result.error)]
    out: list[Bad] = []
    for check in result.members:
        if not check.passed:
            ratio, quantity = check.worst_quantity
            out.append((indices[check.member], quantity, ratio, None))
    return out


def check_alone(
    cases: list[Case],
    engine: str,
    binary: str,
    workroot: Path,
    tick: Callable[[int], None] | None = None,
) -> Checked:
    """Each case checked alone as ``attrition check`` checks it (every sample)."""
    out = Checked([])
    for k, case in enumerate(cases):
        report = check_case(case, engine, binary, workroot / f"a{k}")
        out.engine_s += report.engine_s
        out.reference_s += report.reference_s
        out.processes += 1
        if report.not_runnable is None and not report.passed:
            ratios = {
                q.name: q.max_rel / q.tolerance if q.tolerance > 0 else math.inf
                for q in report.quantities
                if not q.passed
            }
            name = max(ratios, key=lambda q: ratios[q], default="")
            out.bad.append((k, name, ratios.get(name, math.inf), report.error))
        if tick is not None:
            tick(1)
    return out


def disagrees_alone(engine: str, binary: str, workroot: Path) -> Callable[[Case], bool]:
    """Whether a case, checked alone as ``attrition check`` checks it (every sample),
    fails in ``engine``; each check in a folder of its own under ``workroot``."""
    counter = iter(range(10**9))

    def disagrees(case: Case) -> bool:
        report = check_case(case, engine, binary, workroot / f"alone_{next(counter)}")
        return report.not_runnable is None and not report.passed

    return disagrees


def run_fuzz(
    engine: str,
    binary: str,
    n: int,
    seed: int,
    workroot: Path,
    out: Path | None = None,
    progress: Callable[[str], None] | None = None,
    tick: Callable[[int], None] | None = None,
    shrink_at_most: int = SHRINK_AT_MOST,
    assemblies: bool = False,
) -> FuzzResult:
    """Draw ``n`` scenes with ``seed``, run them in ``engine`` (``binary``) and in the
    reference, shrink the first ``shrink_at_most`` disagreements and write them all
    into ``out`` (a case file each, and fuzz.json). ``progress(message)`` says what it
    does; ``tick(members)`` counts the members checked. The members the ensemble flags
    are checked alone until ``shrink_at_most`` (at least 1) disagree alone too, or
    RECHECK_AT_MOST were checked; those after are reported as the ensemble found them.
    With ``assemblies``, small assemblies (:func:`random_assembly`), each checked alone
    (``attrition check``'s comparison of every sample, the assemblies' tolerances)."""
    say = progress or (lambda _: None)
    started = time.perf_counter()
    eng = production_engine(engine)
    drawn = draw(eng, n, seed, assemblies=assemblies)
    kinds: dict[str, int] = {}
    for c in drawn.cases:
        kind = "assembly" if len(c.bodies) > 2 else "sphere-wall" if c.walls else "sphere-sphere"
        kinds[kind] = kinds.get(kind, 0) + 1
    say(f"{n} scenes drawn with seed {seed} ({kinds}; {sum(drawn.refused.values())} refused)")
    if assemblies:
        checked = check_alone(drawn.cases, engine, binary, workroot / "assemblies", tick)
    else:
        checked = check_scenes(drawn.cases, engine, binary, workroot, tick)
    say(
        f"checked: {len(checked.bad)} disagree ({checked.processes} {engine} processes, "
        f"{checked.engine_s:.1f} s; reference {checked.reference_s:.1f} s)"
    )
    # The ensemble is a fast screen: a member shifted in space rounds differently, and
    # an ill-conditioned scene (a contact at the edge of sticking) can then differ at
    # 1e-9. A member is a disagreement when it also disagrees checked alone, as
    # ``attrition check`` checks it.
    disagrees = disagrees_alone(engine, binary, workroot / "alone")
    disagreements: list[Disagreement] = []
    agree_alone: list[str] = []
    for k, quantity, ratio, error in checked.bad:
        d = Disagreement(k, drawn.cases[k].name, quantity, ratio, error)
        confirmed = sum(x.confirmed for x in disagreements)
        if len(disagreements) < RECHECK_AT_MOST and confirmed < max(shrink_at_most, 1):
            if not disagrees(drawn.cases[k]):
                agree_alone.append(d.case)
                continue
            d.confirmed = True
        disagreements.append(d)
    if agree_alone:
        say(f"{len(agree_alone)} differ in the ensemble only and agree checked alone")
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        for stale in [*out.glob("fuzz_*.toml"), out / "fuzz.json"]:
            stale.unlink(missing_ok=True)
    for rank, d in enumerate(disagreements):
        data = drawn.data[d.member]
        if rank < shrink_at_most and d.confirmed:
            say(f"shrinking {d.case} ({d.quantity or d.error})")
            data, d.shrink_checks = shrink(data, disagrees)
            d.shrunk = True
        d.uses = uses(data)
        if out is not None:
            d.path = out / f"{d.case}.toml"
            note = (
                f"attrition fuzz --engine {engine} --seed {seed}: scene {d.member}"
                f"{', shrunk' if d.shrunk else ''}; {d.quantity or d.error} disagrees.\n"
                f"Reproduce: attrition check {d.path.name} --engine {engine}"
            )
            d.path.write_text(case_toml(data, note))
    result = FuzzResult(
        engine,
        binary,
        seed,
        n,
        drawn.refused,
        disagreements,
        checked.engine_s,
        checked.reference_s,
        time.perf_counter() - started,
        kinds,
        agree_alone,
    )
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "fuzz.json").write_text(json.dumps(result.summary(), indent=2) + "\n")
    return result
