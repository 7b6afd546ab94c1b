"""``GET /v1/cases`` and ``/v1/cases/{name}``: the bundled cases."""

from __future__ import annotations

import functools
import tomllib
from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Path

from refmodel.case import NAME_PATTERN, Case, load_case
from refmodel.cli import bundled_cases

from ..schemas import CaseDetail, CaseInfo

router = APIRouter(prefix="/v1/cases", tags=["cases"])


@functools.cache
def _catalog() -> dict[str, tuple[Case, dict[str, Any]]]:
    out = {}
    for path in bundled_cases():
        with open(path, "rb") as fh:
            out[path.stem] = (load_case(path), tomllib.load(fh))
    return out


def _info(case: Case) -> dict[str, Any]:
    return {"name": case.name, "description": case.description, "bodies": len(case.bodies),
            "steps": case.simulation.steps}  # fmt: skip


@router.get("")
def list_cases() -> list[CaseInfo]:
    return [CaseInfo(**_info(case)) for case, _ in _catalog().values()]


@router.get("/{name}")
def get_case(name: Annotated[str, Path(pattern=NAME_PATTERN, max_length=80)]) -> CaseDetail:
    found = _catalog().get(name)
    if found is None:
        raise HTTPException(404, f"no bundled case named '{name}'")
    return CaseDetail(**_info(found[0]), case=found[1])
