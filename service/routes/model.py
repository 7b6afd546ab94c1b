"""``GET /v1/model``: every seed keyword, property and output, and every field of the
case format, each with its unit, description, default, range and what requires it.

All of it is read from where it is kept once: the case schema's pydantic fields
(refmodel/case.py, through refmodel.schema) and, for the outputs,
refmodel.output.PARTICLE_OUTPUTS. Nothing here repeats a unit or a requirement."""

from __future__ import annotations

import functools
from typing import Any

from fastapi import APIRouter
from pydantic import BaseModel
from pydantic_core import to_jsonable_python

from refmodel.case.bodies import Particle
from refmodel.case.model import Case
from refmodel.case.outputs import PARTICLE_OUTPUTS
from refmodel.case.schema import FieldDoc, field_docs, tables
from refmodel.case.tables import Contact, ContactSettings, Globals, Interaction, Material

router = APIRouter(prefix="/v1", tags=["model"])

Group = tuple[tuple[type[BaseModel], tuple[str, ...] | None], ...]

#: which case fields are the seed's keywords and its properties: (model, attributes or
#: None for all of them); the section of each is its table's path (refmodel.schema.tables)
KEYWORDS: Group = (
    (Contact, ("normal", "tangential")),
    (ContactSettings, None),
)
PROPERTIES: Group = (
    (Material, None),
    (Interaction, None),
    (Globals, None),
    (Particle, ("diameter", "density", "coating", "surface_liquid_content", "species_mass")),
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


def _group(group: Group, sections: dict[type[BaseModel], str]) -> list[dict[str, Any]]:
    return [
        _row(sections[model], doc)
        for model, names in group
        for doc in field_docs(model)
        if names is None or doc.attribute in names
    ]


@functools.cache
def describe() -> dict[str, Any]:
    """The model's vocabulary, JSON-ready; built once (the schema does not change while
    the server runs), so the answer is shared: do not change it."""
    every = tables(Case)
    sections = {t.model: t.path for t in every}
    return {
        "keywords": _group(KEYWORDS, sections),
        "properties": _group(PROPERTIES, sections),
        "case": _group(tuple((t.model, None) for t in every), sections),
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
