"""``POST /v1/wear`` and ``/v1/wear/batch``: the wear laws through ``wear_batch``, the
kernel the time stepper uses."""

from __future__ import annotations

from typing import Any

import numpy as np
from fastapi import APIRouter
from fastapi.responses import Response

from refmodel.wear import BatchWear, wear_batch

from ..errors import invalid
from ..schemas import (
    LimitColumns,
    Limits,
    WearBatchRequest,
    WearBatchResponse,
    WearRequest,
    WearResponse,
)

router = APIRouter(prefix="/v1/wear", tags=["wear"])


def _compute(req: WearRequest | WearBatchRequest) -> BatchWear:
    problems = req.missing()
    if isinstance(req, WearBatchRequest):
        problems += req.mismatched()
    if problems:
        raise invalid(list(problems))

    def col(value: Any) -> Any:
        return np.asarray(value, dtype=float)

    on = {k: getattr(req, k) == "on" for k in ("useVelocityLimit", "useForceLimit",
                                               "useAttritionLimit")}  # fmt: skip
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is answered below
        out = wear_batch(
            normal_force=col(req.normalForce),
            sliding_distance=col(req.slidingDistance),
            impact_speed=col(req.impactSpeed),
            density=col(req.density),
            diameter=col(req.diameter),
            abrasive_severity=col(req.abrasiveWearSeverity),
            erosive_severity=col(req.erosiveWearSeverity),
            attrition_so_far=col(req.attritionSoFar),
            velocity_limit=col(req.velocityLimit) if on["useVelocityLimit"] else None,
            force_limit=col(req.forceLimit) if on["useForceLimit"] else None,
            attrition_limit=col(req.attritionLimit) if on["useAttritionLimit"] else None,
        )
    # finite inputs can still overflow a double (u = 1e200); never answer NaN or inf
    scalar = isinstance(req, WearRequest)
    for name, values, blame in (("erosive", out.xi_erosive, "impactSpeed"),
                                ("abrasive", out.xi_abrasive, "normalForce"),
                                ("total", out.attrition, "normalForce")):  # fmt: skip
        bad = np.flatnonzero(~np.isfinite(values.reshape(-1)))
        if len(bad):
            loc: tuple[str | int, ...] = (blame,) if scalar else (blame, int(bad[0]))
            raise invalid([(loc, f"the {name} wear of this contact overflows a double")])
    return out


@router.post("")
def wear(req: WearRequest) -> WearResponse:
    """One contact -> its erosive and abrasive increments and the clamped total."""
    out = _compute(req)
    return WearResponse(
        xi_abrasive=float(out.xi_abrasive),
        xi_erosive=float(out.xi_erosive),
        attrition=float(out.attrition),
        limits=Limits(
            velocity=bool(out.velocity_limited),
            force=bool(out.force_limited),
            attrition=bool(out.attrition_limited),
        ),
    )


@router.post("/batch", response_model=WearBatchResponse)
def wear_many(req: WearBatchRequest) -> Response:
    """Columns of up to 1,000,000 contacts, vectorised through the same kernel."""
    out = _compute(req)
    body = WearBatchResponse.model_construct(
        count=int(out.attrition.size),
        xi_abrasive=out.xi_abrasive.tolist(),
        xi_erosive=out.xi_erosive.tolist(),
        attrition=out.attrition.tolist(),
        limits=LimitColumns.model_construct(
            velocity=out.velocity_limited.tolist(),
            force=out.force_limited.tolist(),
            attrition=out.attrition_limited.tolist(),
        ),
    )
    # serialised in pydantic-core: lists of a million floats stay fast
    return Response(body.model_dump_json(), media_type="application/json")
