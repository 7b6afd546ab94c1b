"""The documentation of a schema field, kept on the pydantic field itself and read back.

Every field of the case format (refmodel/case/) and of the HTTP API (service/schemas.py)
carries its ``description`` and, in ``json_schema_extra`` (made by :func:`meta`), its
``unit`` (SI; "1" for a dimensionless number, None for what is not a quantity: names,
switches, tables), what makes it required (``required_by``) and, where absence means
more than its default value, what an absent value means (``if_absent``). ``GET
/v1/model``, the OpenAPI schema and the field tables of cases/README.md
(refmodel/case/schema_doc.py) are all read from there; bounds come from the types' own
constraints (:func:`bounds`)."""

from __future__ import annotations

import types
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import annotated_types as at
from pydantic import BaseModel, Field
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

_BOUNDS = {at.Ge: "ge", at.Gt: "gt", at.Le: "le", at.Lt: "lt"}


def meta(
    *,
    unit: str | None,
    required_by: str | None = None,
    if_absent: str | None = None,
    key: str | None = None,
    **more: Any,
) -> dict[str, Any]:
    """``json_schema_extra`` of a documented field. ``unit`` must always be given (None:
    not a quantity); ``required_by``: the setting that makes an optional field required
    ("useVelocityLimit on"); ``if_absent``: what leaving the field out means, when the
    default value alone does not say it; ``key``: how a table of tables names its keys
    ("T" for ``[materials.T]``); ``more``: further entries. An entry that is None, but
    for ``unit``, is left out."""
    entries = {"required_by": required_by, "if_absent": if_absent, "key": key, **more}
    return {"unit": unit, **{k: v for k, v in entries.items() if v is not None}}


def _extra(info: FieldInfo) -> dict[str, Any]:
    extra = info.json_schema_extra
    return dict(extra) if isinstance(extra, dict) else {}


def like(
    model: type[BaseModel], attr: str, default: Any = PydanticUndefined, **changes: Any
) -> Any:
    """A field documented as ``model.attr`` (its alias, description, unit, required_by),
    for a field elsewhere that is the same quantity: the HTTP API's ``density`` is the
    case's particle density. ``changes`` replace entries of :func:`meta`
    (``required_by=None`` drops it)."""
    info = model.model_fields[attr]
    return Field(
        default,
        alias=info.alias,
        description=info.description,
        json_schema_extra=meta(**{**_extra(info), **changes}),
    )


def split_annotated(tp: Any) -> tuple[Any, list[Any]]:
    """The bare type inside ``Annotated`` and the constraints around it (its
    annotations, a ``Field(...)``'s metadata among them)."""
    found: list[Any] = []
    while get_origin(tp) is Annotated:
        base, *extras = get_args(tp)
        for extra in extras:
            found.extend(extra.metadata if isinstance(extra, FieldInfo) else [extra])
        tp = base
    return tp, found


def _metadata(info: FieldInfo) -> list[Any]:
    """Every constraint of the field: its own and those inside its (nested) type."""
    found = list(info.metadata)
    stack = [info.annotation]
    while stack:
        tp, constraints = split_annotated(stack.pop())
        found.extend(constraints)
        stack.extend(get_args(tp))
    return found


def bounds_of(constraints: Sequence[Any]) -> dict[str, float]:
    """``{"ge": 0.0}`` and the like: the numeric bounds among ``constraints``."""
    out: dict[str, float] = {}
    for item in constraints:
        for kind, key in _BOUNDS.items():
            if isinstance(item, kind):
                out[key] = float(getattr(item, key))
    return out


def bounds(model: type[BaseModel], attr: str) -> dict[str, float]:
    """The numeric bounds of ``model.attr`` (its own and those inside its type)."""
    return bounds_of(_metadata(model.model_fields[attr]))


def literal_values(annotation: Any) -> list[str] | None:
    """The allowed strings of a field whose type is (or holds) a ``Literal``."""
    stack = [annotation]
    while stack:
        tp = stack.pop()
        if get_origin(tp) is Literal:
            return [str(v) for v in get_args(tp)]
        stack.extend(get_args(tp))
    return None


def is_union(tp: Any) -> bool:
    return get_origin(tp) in (Union, types.UnionType)


def models_in(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic models a field's type holds (itself, as dict values, as list items)."""
    found: list[type[BaseModel]] = []
    stack = [annotation]
    while stack:
        tp = stack.pop()
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            found.append(tp)
        else:
            stack.extend(reversed(get_args(tp)))
    return found


@dataclass(frozen=True)
class FieldDoc:
    """One field as documented: ``name`` the edge name (the seed's, the alias),
    ``attribute`` the Python name."""

    model: type[BaseModel]
    attribute: str
    name: str
    description: str | None
    unit: str | None
    required: bool
    required_by: str | None
    if_absent: str | None
    key: str | None
    default: Any
    range: dict[str, float]
    values: list[str] | None

    @property
    def info(self) -> FieldInfo:
        return self.model.model_fields[self.attribute]


def field_doc(model: type[BaseModel], attr: str) -> FieldDoc:
    """The documentation of ``model.attr``; ``default`` is None for a required field."""
    info = model.model_fields[attr]
    extra = _extra(info)
    default = info.get_default(call_default_factory=True)
    return FieldDoc(
        model=model,
        attribute=attr,
        name=info.alias or attr,
        description=info.description,
        unit=extra.get("unit"),
        required=info.is_required(),
        required_by=extra.get("required_by"),
        if_absent=extra.get("if_absent"),
        key=extra.get("key"),
        default=None if default is PydanticUndefined else default,
        range=bounds(model, attr),
        values=literal_values(info.annotation) or extra.get("enum"),
    )


def field_docs(model: type[BaseModel]) -> list[FieldDoc]:
    """Every field of ``model``, in declaration order."""
    return [field_doc(model, attr) for attr in model.model_fields]


def undocumented(model: type[BaseModel]) -> list[str]:
    """``Model.field: what is missing`` for each field of ``model`` without a description
    or without a declared unit (None is a declaration: not a quantity)."""
    out = []
    for attr, info in model.model_fields.items():
        if not (info.description or "").strip():
            out.append(f"{model.__name__}.{attr}: no description")
        if "unit" not in _extra(info):
            out.append(f"{model.__name__}.{attr}: no unit declared (meta(unit=...))")
    return out


@dataclass(frozen=True)
class Table:
    """A table of the case format: its ``model``, its ``path`` in error-message and
    ``GET /v1/model`` spelling ("contact.settings", "materials.T", "particles[n]"; ""
    for the root), its TOML ``header`` ("[contact.settings]", "[[particles]]"; "" for
    the root) and the field of the parent table that holds it."""

    model: type[BaseModel]
    path: str
    header: str
    parent: tuple[type[BaseModel], str] | None


def bare_type(annotation: Any) -> Any:
    """The type inside Annotated and Optional (``Positive | None`` gives float); a union
    of more than one type stays that union."""
    tp, _ = split_annotated(annotation)
    while is_union(tp):
        rest = [a for a in get_args(tp) if a is not type(None)]
        if len(rest) != 1:
            return tp
        tp, _ = split_annotated(rest[0])
    return tp


def _container(annotation: Any) -> tuple[str, type[BaseModel]] | None:
    """("table" | "tables" | "array", model) for a field that holds tables."""
    tp = bare_type(annotation)
    if is_union(tp):
        return None
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return "table", tp
    inner = models_in(tp)
    if len(inner) != 1:
        return None
    if get_origin(tp) is dict:
        return "tables", inner[0]
    if get_origin(tp) in (list, tuple):
        return "array", inner[0]
    return None


def tables(root: type[BaseModel]) -> list[Table]:
    """``root`` and every table its fields hold, depth first in field order, each model
    once (where it first appears)."""
    found: list[Table] = []

    def visit(table: Table, segments: list[str]) -> None:
        if any(t.model is table.model for t in found):
            return
        found.append(table)
        for attr, info in table.model.model_fields.items():
            held = _container(info.annotation)
            if held is None:
                continue
            kind, model = held
            name = info.alias or attr
            inner = [*segments, name]
            prefix = f"{table.path}." if table.path else ""
            if kind == "tables":
                key = _extra(info).get("key", "KEY")
                inner.append(key)
                path, header = f"{prefix}{name}.{key}", f"[{'.'.join(inner)}]"
            elif kind == "array":
                path, header = f"{prefix}{name}[n]", f"[[{'.'.join(inner)}]]"
            else:
                path, header = f"{prefix}{name}", f"[{'.'.join(inner)}]"
            visit(Table(model, path, header, (table.model, attr)), inner)

    visit(Table(root, "", "", None), [])
    return found
