"""``POST /v1/sweep``: a case swept over axes by refmodel.study.sweep, within limits; the
table as JSON columns, or with ``Accept: text/csv`` the bytes of ``attrition sweep``'s
sweep.csv."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, Request
from fastapi.responses import Response

from service.errors import WORK_RESPONSES
from service.examples import SWEEP
from service.schemas import SweepRequest, SweepResponse
from service.sweep import CSV_MEDIA_TYPE, run_sweep, wants_csv

router = APIRouter(prefix="/v1/sweep", tags=["sweep"])

CSV_EXAMPLE = (
    "member,impact.speed,vx_1,vy_1,vz_1,omegax_1,omegay_1,omegaz_1,restitution,"
    "tangential_restitution,contact_duration,max_overlap,attrition_1,attrition_erosive_1,"
    "attrition_abrasive_1,no_contact\n"
    "0,1.0,0.0,0.0,0.7...,0.0,0.0,0.0,0.70...,nan,0.00115...,0.00034...,5e-06,5e-06,0.0,\n"
)
RESPONSES: dict[int | str, dict[str, Any]] = {
    200: {
        "description": "The table: JSON columns, or sweep.csv with Accept: text/csv",
        "content": {
            CSV_MEDIA_TYPE: {
                "schema": {"type": "string", "description": "sweep.csv, one row a member"},
                "example": CSV_EXAMPLE,
            }
        },
    },
    **WORK_RESPONSES,
}


@router.post("", response_model=SweepResponse, responses=RESPONSES)
async def sweep(
    req: Annotated[SweepRequest, Body(openapi_examples=SWEEP)], request: Request
) -> Response:
    """Run the case over the axes' values with the reference model: one row a member.
    Refused with 422 before any work when the axes or a limit (sweep_max_members,
    sweep_max_work, sweep_max_steps) is wrong; 504 past the wall-clock limit."""
    state = request.app.state
    as_csv = wants_csv(request.headers.get("accept"))
    return await run_sweep(req, state.settings, state.queue, as_csv)
