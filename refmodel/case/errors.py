"""The errors of a case: :class:`CaseError`, and the field path every message names."""

from __future__ import annotations

from collections.abc import Sequence

from pydantic import (
    ValidationError,
)
from pydantic_core import InitErrorDetails


class CaseError(ValueError):
    """A case that cannot be used; the message names the file, the field and the reason."""


def located(loc: tuple[str | int, ...], msg: str) -> ValidationError:
    """The error of a check across fields, located at ``loc`` within the model whose
    validator raises it. pydantic puts the model's own location in front (``case`` in a
    request to the service), so the loader and the service both name the field the
    check is about, not the whole case."""
    return ValidationError.from_exception_data(
        "Case",
        [InitErrorDetails(type="value_error", loc=loc, input=None, ctx={"error": msg})],
    )


def field_path(loc: Sequence[int | str]) -> str:
    """A pydantic error location as a path: ``particles[0].type``,
    ``interactions."1-2".velocityLimit``, ``materials.1.poissonsRatio``. The one spelling
    of the loader's messages and of the service's 422 answers (service/errors.py)."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            key = part if part.replace("_", "a").isalnum() else f'"{part}"'
            out += f".{key}" if out else key
    return out


def format_errors(source: str, err: ValidationError) -> str:
    lines = []
    for e in err.errors():
        msg = e["msg"].removeprefix("Value error, ")
        path = field_path(e["loc"])
        # only an input that is not a table at all has no location
        lines.append(f"{source}: {path}: {msg}" if path else f"{source}: {msg}")
    return "\n".join(lines)
