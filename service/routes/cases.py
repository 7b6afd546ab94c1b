"""``GET /v1/cases``, ``/v1/cases/{name}`` and ``POST /v1/cases/{name}/run``: the bundled
cases, and runs of them within the service's limits."""

from __future__ import annotations

import functools
from typing import Annotated, Any

from fastapi import APIRouter, Body, HTTPException, Path, Request

from refmodel.case.fields import NAME_PATTERN
from refmodel.case.files import bundled_cases, load_case_data
from refmodel.case.model import Case
from service.errors import WORK_RESPONSES
from service.examples import CASE_NAMES, RUN_NAMES, RUN_OPTIONS, path_examples
from service.schemas import CaseDetail, CaseInfo, Problem, RunOptions, SimulateResponse
from service.simulation import simulate

router = APIRouter(prefix="/v1/cases", tags=["cases"])


@functools.cache
def _catalog() -> dict[str, tuple[Case, dict[str, Any]]]:
    return {path.stem: load_case_data(path) for path in bundled_cases()}


def _info(case: Case) -> dict[str, Any]:
    return {
        "name": case.name,
        "description": case.description,
        "bodies": len(case.bodies),
        "steps": case.simulation.steps,
    }


@router.get("")
def list_cases() -> list[CaseInfo]:
    return [CaseInfo(**_info(case)) for case, _ in _catalog().values()]


NOT_FOUND: dict[str, Any] = {"model": Problem, "description": "no bundled case of that name"}
CaseName = Annotated[
    str, Path(pattern=NAME_PATTERN, max_length=80, openapi_examples=path_examples(CASE_NAMES))
]
#: the same, its examples the cases cheapest to run
RunName = Annotated[
    str, Path(pattern=NAME_PATTERN, max_length=80, openapi_examples=path_examples(RUN_NAMES))
]


def _find(name: str) -> tuple[Case, dict[str, Any]]:
    found = _catalog().get(name)
    if found is None:
        raise HTTPException(404, f"no bundled case named '{name}'")
    return found


@router.get("/{name}", responses={404: NOT_FOUND})
def get_case(name: CaseName) -> CaseDetail:
    case, data = _find(name)
    return CaseDetail(**_info(case), case=data)


@router.post(
    "/{name}/run",
    response_model_exclude_none=True,
    responses={404: NOT_FOUND, **WORK_RESPONSES},
)
async def run_case(
    name: RunName,
    request: Request,
    options: Annotated[RunOptions | None, Body(openapi_examples=RUN_OPTIONS)] = None,
) -> SimulateResponse:
    """Run a bundled case; the summary at its end, and the time series if asked for."""
    case, _ = _find(name)
    timeseries = options is not None and options.timeseries
    state = request.app.state
    return await simulate(case, timeseries, state.settings, state.queue, field="options")
