"""Ranges of the case schema's fields, read from the pydantic models of refmodel/case.py.

The service's schemas and ``GET /v1/model`` both take their bounds from here, so that
the case files and the HTTP edge cannot disagree."""

from __future__ import annotations

from typing import Annotated, Any, get_args, get_origin

import annotated_types as at
from pydantic import BaseModel, Field
from pydantic.fields import FieldInfo

_BOUNDS = {at.Ge: "ge", at.Gt: "gt", at.Le: "le", at.Lt: "lt"}


def _metadata(info: FieldInfo) -> list[Any]:
    found = list(info.metadata)
    stack = [info.annotation]
    while stack:
        tp = stack.pop()
        if get_origin(tp) is Annotated:
            for extra in get_args(tp)[1:]:
                found.extend(extra.metadata if isinstance(extra, FieldInfo) else [extra])
            stack.append(get_args(tp)[0])
        else:
            stack.extend(get_args(tp))
    return found


def bounds(model: type[BaseModel], field: str) -> dict[str, float]:
    """``{"ge": 0.0}`` and the like: the numeric bounds of ``model.field``."""
    out: dict[str, float] = {}
    for item in _metadata(model.model_fields[field]):
        for kind, key in _BOUNDS.items():
            if isinstance(item, kind):
                out[key] = float(getattr(item, key))
    return out


def finite(model: type[BaseModel] | None = None, field: str = "", **extra: float) -> Any:
    """Metadata for ``Annotated[float, ...]``: strict, finite, and the bounds of
    ``model.field`` (and ``extra``)."""
    limits = bounds(model, field) if model is not None else {}
    limits.update(extra)
    return Field(strict=True, allow_inf_nan=False, **limits)  # type: ignore[call-overload]
