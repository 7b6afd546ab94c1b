"""Paths into a case: a path names a numeric field of the case by the case file's
keywords (``materials.1.youngsModulus``, ``interactions.1-2.velocityLimit``,
``particles.1.velocity.0``: lists of tables counted from 1 in file order, vector
components from 0); where it points in the case's data, the field's unit (SI), and
setting a value there."""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, get_args, get_origin

from pydantic import BaseModel

from refmodel.case.model import Case
from refmodel.case.schema import bare_type


@dataclass(frozen=True)
class FieldTarget:
    """Where a path points in the case's data (keys of the dumped mapping: list
    positions 0-based), the field's unit and whether it takes integers."""

    keys: tuple[str | int, ...]
    unit: str | None
    integer: bool


def _alias_of(model: type[BaseModel], part: str) -> tuple[str, str] | None:
    """(attribute, alias) of the field ``part`` names (its keyword, else its name)."""
    for attr, info in model.model_fields.items():
        if part in (info.alias, attr):
            return attr, info.alias or attr
    return None


def resolve_path(case: Case, path: str) -> FieldTarget:
    """The numeric field ``path`` names in ``case``; ValueError naming the part of the
    path that is not there, or the field that is not a number."""
    node: Any = case
    annotation: Any = Case
    unit: str | None = None
    keys: list[str | int] = []
    done: list[str] = []
    for part in path.split("."):
        where = ".".join(done) or "the case"
        tp = bare_type(annotation)
        if isinstance(node, BaseModel):
            found = _alias_of(type(node), part)
            if found is None:
                known = ", ".join(str(i.alias or a) for a, i in type(node).model_fields.items())
                raise ValueError(f"'{part}' is not a field of {where} (fields: {known})")
            attr, alias = found
            info = type(node).model_fields[attr]
            extra = info.json_schema_extra
            given = extra.get("unit") if isinstance(extra, dict) else None
            unit = None if given is None else str(given)
            keys.append(alias)
            node, annotation = getattr(node, attr), info.annotation
        elif isinstance(node, dict):
            key = part.strip('"')
            if key not in node and where == "interactions":
                key = _same_pair(node, key)
            if key not in node:
                raise ValueError(f"{where} has no key '{key}' (keys: {', '.join(node)})")
            keys.append(key)
            node, annotation = node[key], get_args(tp)[1]
        elif isinstance(node, list):
            if not (part.isdigit() and 1 <= int(part) <= len(node)):
                raise ValueError(
                    f"{where} is counted from 1 in file order: '{part}' is not one of "
                    f"1..{len(node)}"
                )
            keys.append(int(part) - 1)
            node, annotation = node[int(part) - 1], get_args(tp)[0]
        elif isinstance(node, tuple):
            if not (part.isdigit() and int(part) < len(node)):
                raise ValueError(
                    f"{where} has components 0..{len(node) - 1}: '{part}' is not one of them"
                )
            keys.append(int(part))
            node, annotation = node[int(part)], get_args(tp)[int(part)]
        else:
            raise ValueError(f"{where} is a single value: nothing is inside it at '{part}'")
        done.append(part)
    leaf = bare_type(annotation)
    if get_origin(leaf) is not None or leaf not in (float, int) or isinstance(node, bool):
        hint = "; give a component, from 0" if isinstance(node, tuple) else ""
        raise ValueError(f"{path} is not a number of the case (it is {_kind_of(node)}){hint}")
    return FieldTarget(tuple(keys), unit, leaf is int)


def _same_pair(table: dict[str, Any], key: str) -> str:
    """The key of ``table`` naming the same type pair as ``key`` ('2-1' for '1-2')."""
    parts = key.split("-")
    if len(parts) == 2:
        flipped = f"{parts[1]}-{parts[0]}"
        if flipped in table:
            return flipped
    return key


def _kind_of(node: Any) -> str:
    if isinstance(node, BaseModel):
        return "a table"
    if isinstance(node, dict):
        return "a table of tables"
    if isinstance(node, list | tuple):
        return "a list"
    return f"{node!r}"


def put(data: dict[str, Any], full: dict[str, Any], keys: Sequence[str | int], value: Any) -> None:
    """Set ``data`` at ``keys``; a table or vector the file left out (at its default)
    is copied from ``full``, the case dumped with its defaults."""
    node: Any = data
    ref: Any = full
    for key in keys[:-1]:
        ref = ref[key]
        if isinstance(node, dict) and node.get(key) is None:
            node[key] = copy.deepcopy(ref)
        node = node[key]
    node[keys[-1]] = value
