"""``GET /v1/model``: every seed keyword, property and output, and every field of the
case format, each with its unit, description, default, range and what requires it.

All of it is read from where it is kept once: the case schema's pydantic fields
(refmodel/case.py, through refmodel.schema) and, for the outputs,
refmodel.output.PARTICLE_OUTPUTS. Nothing here repeats a unit or a requirement."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from pydantic import BaseModel
from pydantic_core import to_jsonable_python

from refmodel.case import Case, Contact, ContactSettings, Globals, Interaction, Material, Particle
from refmodel.output import PARTICLE_OUTPUTS
from refmodel.schema import FieldDoc, field_doc, tables

router = APIRouter(prefix="/v1", tags=["model"])

Group = tuple[tuple[str, type[BaseModel], tuple[str, ...] | None], ...]

#: which case fields are the seed's keywords and its properties: (section, model,
#: attributes or None for all of them)
KEYWORDS: Group = (
    ("contact", Contact, ("normal", "tangential")),
    ("contact.settings", ContactSettings, None),
)
PROPERTIES: Group = (
    ("materials.T", Material, None),
    ('interactions."I-J"', Interaction, None),
    ("globals", Globals, None),
    (
        "particles[n]",
        Particle,
        ("diameter", "density", "coating", "surface_liquid_content", "species_mass"),
    ),
)


def _row(section: str, doc: FieldDoc) -> dict[str, Any]:
    row: dict[str, Any] = {
        "name": doc.name,
        "attribute": doc.attribute,
        "section": section,
        "description": doc.description,
        "unit": doc.unit,
        "required": doc.required,
        "required_by": doc.required_by,
        "default": to_jsonable_python(doc.default, by_alias=True),
        "if_absent": doc.if_absent,
        "range": doc.range,
    }
    if doc.values is not None:
        row["values"] = doc.values
    return row


def _group(group: Group) -> list[dict[str, Any]]:
    return [
        _row(section, field_doc(model, attr))
        for section, model, names in group
        for attr in model.model_fields
        if names is None or attr in names
    ]


def describe() -> dict[str, Any]:
    """The model's vocabulary, JSON-ready."""
    return {
        "keywords": _group(KEYWORDS),
        "properties": _group(PROPERTIES),
        "case": [
            _row(table.path, field_doc(table.model, attr))
            for table in tables(Case)
            for attr in table.model.model_fields
        ],
        "outputs": [
            {
                "name": name,
                "unit": out.unit,
                "description": out.description,
                "required_by": out.required_by,
            }
            for name, out in PARTICLE_OUTPUTS.items()
        ],
    }


@router.get("/model")
def model() -> dict[str, Any]:
    """Every keyword, property, case field and per-particle output, with its unit,
    description, default, range and what makes it required."""
    return describe()
