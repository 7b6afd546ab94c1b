"""``POST /v1/simulate``: a case given in the request, run by refmodel within limits."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body, Request

from service.errors import WORK_RESPONSES, invalid
from service.examples import SIMULATE
from service.schemas import SimulateRequest, SimulateResponse
from service.simulation import simulate

router = APIRouter(prefix="/v1/simulate", tags=["simulate"])


@router.post("", response_model_exclude_none=True, responses=WORK_RESPONSES)
async def simulate_case(
    req: Annotated[SimulateRequest, Body(openapi_examples=SIMULATE)], request: Request
) -> SimulateResponse:
    """Run the case; the summary at its end, and the time series if asked for (with
    ``contacts``, each particle's normal contact force and overlap in it)."""
    if req.contacts and not req.timeseries:
        raise invalid([("contacts", "needs timeseries true: the contact columns are its own")])
    state = request.app.state
    return await simulate(
        req.case, req.timeseries, state.settings, state.queue, contacts=req.contacts
    )
