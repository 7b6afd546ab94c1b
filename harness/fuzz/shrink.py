"""Shrinking a disagreeing scene: the simplifications of :data:`SIMPLIFICATIONS` tried one
after the other, each kept if the scene, checked alone, still disagrees."""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterator
from typing import Any

from refmodel.case.errors import CaseError
from refmodel.case.files import parse_case
from refmodel.case.model import Case
from refmodel.case.tables import Contact, Globals
from refmodel.contact import registry

#: simplification attempts a disagreement's shrinking makes at most
SHRINK_BUDGET = 80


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
