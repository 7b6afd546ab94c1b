"""Writing a case file: a case's data (the dict ``parse_case`` takes) as TOML.

The inverse of reading one (tomllib): ``tomllib.loads(case_toml(data)) == data`` for
every dict of the shapes a case has (tables, arrays of tables, strings, booleans,
integers, finite floats and arrays of them). Floats are written with ``repr``, the
shortest text that reads back to the same bits. Used where the kit hands a user a
scene to run again (``attrition fuzz`` writes the scenes it shrinks).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

#: keys written bare; anything else is quoted (TOML would take "1-1" bare, but case
#: files quote a pair of types, as their readers expect to see it)
_BARE_KEY = re.compile(r"^[A-Za-z0-9_]+$")


def _key(key: str) -> str:
    return key if _BARE_KEY.match(key) else json.dumps(key)


def _value(value: Any, where: str) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{where}: {value} has no TOML form in a case file")
        return repr(value)  # "1e-07", "0.5", "-0.0": each valid TOML, the same bits
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a TOML basic string
    if isinstance(value, Sequence):
        return "[" + ", ".join(_value(v, where) for v in value) + "]"
    if isinstance(value, Mapping):
        inner = ", ".join(f"{_key(k)} = {_value(v, f'{where}.{k}')}" for k, v in value.items())
        return "{" + inner + "}"
    raise ValueError(f"{where}: a {type(value).__name__} has no TOML form in a case file")


def _is_table(value: Any) -> bool:
    return isinstance(value, Mapping)


def _is_table_array(value: Any) -> bool:
    return (
        isinstance(value, Sequence)
        and not isinstance(value, str)
        and len(value) > 0
        and all(_is_table(v) for v in value)
    )


def _emit(table: Mapping[str, Any], path: list[str], lines: list[str]) -> None:
    """``table``'s scalars under its header, then its sub-tables and arrays of tables."""
    for key, value in table.items():
        if value is None:
            continue
        if not _is_table(value) and not _is_table_array(value):
            lines.append(f"{_key(key)} = {_value(value, '.'.join([*path, key]))}")
    for key, value in table.items():
        here = [*path, _key(key)]
        if _is_table(value):
            has_own = not value or any(
                v is not None and not _is_table(v) and not _is_table_array(v)
                for v in value.values()
            )
            if has_own:  # a table of only sub-tables needs no header of its own
                lines += ["", f"[{'.'.join(here)}]"]
            _emit(value, here, lines)
        elif _is_table_array(value):
            for item in value:
                lines += ["", f"[[{'.'.join(here)}]]"]
                _emit(item, here, lines)


def case_toml(data: Mapping[str, Any], comment: str | None = None) -> str:
    """The case file of ``data`` (a case's dict, keys as in case files); ``comment``
    becomes the file's first lines, each prefixed ``# ``. Values that are None are
    left out (a case file writes an absent value by not writing it)."""
    lines = [f"# {line}".rstrip() for line in comment.splitlines()] if comment else []
    _emit(data, [], lines)
    return "\n".join(lines).lstrip("\n") + "\n"
