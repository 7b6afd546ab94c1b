"""Number types of the HTTP edge: strict, finite, and bounded as the case schema's field
of the same quantity (refmodel/case/, read through refmodel.case.schema.bounds), so that
the case files and the HTTP edge cannot disagree."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field

from refmodel.case.schema import bounds


def finite(model: type[BaseModel] | None = None, field: str = "", **extra: float) -> Any:
    """Metadata for ``Annotated[float, ...]``: strict, finite, and the bounds of
    ``model.field`` (and ``extra``)."""
    limits = bounds(model, field) if model is not None else {}
    limits.update(extra)
    return Field(strict=True, allow_inf_nan=False, **limits)  # type: ignore[call-overload]
