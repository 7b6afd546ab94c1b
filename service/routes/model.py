"""``GET /v1/model``: every seed keyword, property and output, generated from the case
schema's pydantic models (refmodel/case.py); units and requirements, which the models
do not carry, come from the small tables below."""

from __future__ import annotations

from typing import Any, Literal, get_args, get_origin

from fastapi import APIRouter
from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from refmodel.case import (
    CHECK_QUANTITIES,
    Contact,
    ContactSettings,
    Globals,
    Interaction,
    Material,
    Particle,
)

from ..fields import bounds

router = APIRouter(prefix="/v1", tags=["model"])

#: (section, model, fields or None for all of them)
KEYWORDS: tuple[tuple[str, type[BaseModel], tuple[str, ...] | None], ...] = (
    ("contact", Contact, ("normal", "tangential")),
    ("contact.settings", ContactSettings, None),
)
PROPERTIES: tuple[tuple[str, type[BaseModel], tuple[str, ...] | None], ...] = (
    ("materials.T", Material, None),
    ('interactions."I-J"', Interaction, None),
    ("globals", Globals, None),
    (
        "particles[n]",
        Particle,
        ("diameter", "density", "coating", "surface_liquid_content", "species_mass"),
    ),  # fmt: skip
)

#: units of the properties by seed name ("1": a dimensionless number or fraction)
UNITS = {
    "youngsModulus": "Pa", "poissonsRatio": "1", "attritionLimit": "1", "maxMoisture": "1",
    "coefficientRestitution": "1", "coefficientFriction": "1",
    "abrasiveWearSeverity": "1/(N m)", "erosiveWearSeverity": "s^2/kg",
    "velocityLimit": "m/s", "forceLimit": "N", "coatingInit": "1",
    "characteristicVelocity": "m/s", "diameter": "m", "density": "kg/m^3", "coating": "1",
    "surfaceLiquidContent": "1", "species_mass": "kg",
}  # fmt: skip

#: what makes a property required (docs/model.md; refmodel/case.py _check_required_properties)
REQUIRED_BY = {
    "abrasiveWearSeverity": "tangential history/attrition",
    "erosiveWearSeverity": "tangential history/attrition",
    "velocityLimit": "useVelocityLimit on",
    "forceLimit": "useForceLimit on",
    "attritionLimit": "useAttritionLimit on",
    "maxMoisture": "coatingAttrition on",
    "coatingInit": "coatingAttrition on (unless every particle sets coating)",
    "characteristicVelocity": "normal model hooke",
    "species_mass": "coatingSpeciesName",
}

#: per-particle outputs (refmodel/output.py): unit and the setting that adds it
OUTPUTS = {
    "attrition": ("1", "tangential history/attrition"),
    "attritionFlux": ("1/s", "tangential history/attrition"),
    "attrition_erosive": ("1", "outputAttritionSeparate on"),
    "attrition_abrasive": ("1", "outputAttritionSeparate on"),
    "coating": ("1", "coatingAttrition on"),
    "surfaceLiquidContent": ("1", "coatingAttrition on"),
    "species_mass": ("kg", "coatingSpeciesName"),
    "frictionalHeatingPower": ("W", "heating_tangential_history on"),
    "frictionalHeat": ("J", "heating_tangential_history on"),
}
assert set(OUTPUTS) <= set(CHECK_QUANTITIES)


def _values(annotation: Any) -> list[str] | None:
    stack = [annotation]
    while stack:
        tp = stack.pop()
        if get_origin(tp) is Literal:
            return [str(v) for v in get_args(tp)]
        stack.extend(get_args(tp))
    return None


def _entries(
    spec: tuple[tuple[str, type[BaseModel], tuple[str, ...] | None], ...], units: bool
) -> list[dict[str, Any]]:
    out = []
    for section, model, names in spec:
        for attr, info in model.model_fields.items():
            if names is not None and attr not in names:
                continue
            name = info.alias or attr
            default = info.get_default(call_default_factory=True)
            row: dict[str, Any] = {
                "name": name,
                "attribute": attr,
                "section": section,
                "required": info.is_required(),
                "default": None if default is PydanticUndefined else default,
                "description": info.description,
            }
            if (values := _values(info.annotation)) is not None:
                row["values"] = values
            if units:
                row["unit"] = UNITS[name]
                row["range"] = bounds(model, attr)
                row["required_by"] = REQUIRED_BY.get(name)
            out.append(row)
    return out


def describe() -> dict[str, Any]:
    """The model's vocabulary, JSON-ready."""
    return {
        "keywords": _entries(KEYWORDS, units=False),
        "properties": _entries(PROPERTIES, units=True),
        "outputs": [{"name": k, "unit": u, "required_by": r} for k, (u, r) in OUTPUTS.items()],
    }


@router.get("/model")
def model() -> dict[str, Any]:
    return describe()
