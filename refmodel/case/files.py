"""Case files: validating a case given as a mapping, reading one from TOML, the bundled
cases, and a case changed table by table."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from pydantic import (
    ValidationError,
)

from refmodel.case.errors import CaseError, format_errors
from refmodel.case.model import Case


def parse_case(data: dict[str, Any], source: str = "<case>") -> Case:
    """Validate a case given as a mapping (from TOML or JSON); raise CaseError on bad input."""
    try:
        return Case.model_validate(data)
    except ValidationError as err:
        raise CaseError(format_errors(source, err)) from None


def _cases_dir() -> Path:
    """The bundled cases: package data ``refmodel/cases`` in an installed copy (the
    wheel maps the repository's ``cases/`` there), else ``cases/`` of the checkout."""
    package = Path(__file__).resolve().parent.parent  # refmodel/, above this wing
    installed = package / "cases"
    return installed if installed.is_dir() else package.parent / "cases"


#: the case files shipped with the project (``attrition cases``, ``GET /v1/cases``)
CASES_DIR = _cases_dir()


def bundled_cases() -> list[Path]:
    """The case files shipped in ``cases/``, sorted by name."""
    return sorted(CASES_DIR.glob("*.toml"))


def with_changes(case: Case, **tables: dict[str, Any]) -> Case:
    """``case`` dumped, its top-level tables updated from ``tables`` and parsed again.

    The update goes one level deeper: ``contact={"settings": {"a": "on"}}`` sets ``a``
    in the contact's settings and keeps the others. Any other value replaces what was
    there; an empty mapping too, so ``contact={"settings": {}}`` leaves no settings.
    The changed case carries no ``[[expect]]`` entries: they hold for the case as
    written, not for a variant of it."""
    data = case.model_dump(by_alias=True, exclude_unset=True, mode="json")
    data.pop("expect", None)
    for table, values in tables.items():
        node = data.setdefault(table, {})
        for key, value in values.items():
            if isinstance(value, dict) and value and isinstance(node.get(key), dict):
                node[key].update(value)
            else:
                node[key] = dict(value) if isinstance(value, dict) else value
    return parse_case(data, case.name)


def load_case_data(path: str | Path) -> tuple[Case, dict[str, Any]]:
    """Read and validate one case file: the case and the TOML it was read from. Its
    ``name`` must equal the file stem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise CaseError(f"{path}: cannot read: {err.strerror}") from None
    except UnicodeDecodeError:
        raise CaseError(f"{path}: not UTF-8 text") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise CaseError(f"{path}: not valid TOML: {err}") from None
    case = parse_case(data, str(path))
    if case.name != path.stem:
        raise CaseError(f"{path}: name: '{case.name}' must equal the file stem '{path.stem}'")
    return case, data


def load_case(path: str | Path) -> Case:
    """Read and validate one case file; its ``name`` must equal the file stem."""
    return load_case_data(path)[0]
