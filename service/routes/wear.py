"""``POST /v1/wear`` and ``/v1/wear/batch``: the wear laws of refmodel/wear/laws.py, the
kernel the time stepper uses.

Speed (bench/service.py, docs/performance.md): the one-contact route runs on the event
loop (its work is tens of microseconds, less than a thread-pool hop) and calls
``wear_contact``, the kernel's three laws on the contact's numbers without
``wear_batch``'s broadcasting; the batch route validates the raw body in pydantic-core
and writes its answer with orjson straight from the arrays, on the work queue."""

from __future__ import annotations

import math
from typing import Any, TypeVar

import numpy as np
import orjson
from fastapi import APIRouter, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import Response
from pydantic import BaseModel, ValidationError

from refmodel.wear.laws import BatchWear, wear_batch, wear_contact
from service.errors import WORK_RESPONSES, invalid
from service.examples import WEAR, WEAR_BATCH, Examples
from service.jobs import Deadline
from service.schemas import WearBatchRequest, WearBatchResponse, WearRequest, WearResponse

router = APIRouter(prefix="/v1/wear", tags=["wear"])

#: (which wear, BatchWear field, the input blamed) for a result that overflows a double
_OVERFLOW = (
    ("erosive", "xi_erosive", "impactSpeed"),
    ("abrasive", "xi_abrasive", "normalForce"),
    ("total", "attrition", "normalForce"),
)


def _overflowed(name: str, blame: str, where: int | None) -> RequestValidationError:
    loc: tuple[str | int, ...] = (blame,) if where is None else (blame, where)
    return invalid([(loc, f"the {name} wear of this contact overflows a double")])


def compute(req: WearRequest | WearBatchRequest) -> BatchWear:
    """The kernel (``wear_batch``) on a validated request: increments, clamped totals
    and limit flags per contact (volume fractions). Raises RequestValidationError (422)
    for a missing limit, columns of unequal lengths, or a result that overflows."""
    problems = req.missing()
    if isinstance(req, WearBatchRequest):
        problems += req.mismatched()
    if problems:
        raise invalid(list(problems))
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is answered below
        out = wear_batch(**req.kernel_args())
    # finite inputs can still overflow a double (u = 1e200); never answer NaN or inf
    scalar = isinstance(req, WearRequest)
    for name, field, blame in _OVERFLOW:
        bad = np.flatnonzero(~np.isfinite(getattr(out, field).reshape(-1)))
        if len(bad):
            raise _overflowed(name, blame, None if scalar else int(bad[0]))
    return out


def compute_one(req: WearRequest) -> dict[str, Any]:
    """One contact through refmodel's ``wear_contact`` (``wear_batch`` on 0-d values:
    the same bits, tests/service/test_service.py checks it): the answer of POST /v1/wear,
    volume fractions; 422 as ``compute``."""
    if problems := req.missing():
        raise invalid(list(problems))
    with np.errstate(over="ignore", invalid="ignore"):
        out = wear_contact(**req.kernel_args())
    values = {f: float(getattr(out, f)) for f in ("xi_abrasive", "xi_erosive", "attrition")}
    for name, field, blame in _OVERFLOW:
        if not math.isfinite(values[field]):  # floats: cheaper than NumPy for one contact
            raise _overflowed(name, blame, None)
    return {
        **values,
        "limits": {
            "velocity": bool(out.velocity_limited),
            "force": bool(out.force_limited),
            "attrition": bool(out.attrition_limited),
        },
    }


def _json(content: Any) -> Response:
    # finite numbers only reach here (checked above); orjson writes shortest round-trip
    # decimals, as json.dumps does, and NumPy arrays directly
    return Response(
        orjson.dumps(content, option=orjson.OPT_SERIALIZE_NUMPY), media_type="application/json"
    )


M = TypeVar("M", bound=BaseModel)


def decode(model: type[M], raw: bytes) -> M:
    """``model`` from a raw JSON body, parsed and validated in one pass of pydantic-core
    (no Python dict in between: three times faster than FastAPI's json.loads and
    validation, and no million Python floats for a batch); 422 with the fields' paths
    as FastAPI gives them."""
    try:
        return model.model_validate_json(raw)
    except ValidationError as exc:
        raise RequestValidationError(
            [{**e, "loc": ("body", *e["loc"])} for e in exc.errors(include_url=False)]
        ) from None


def decode_batch(raw: bytes) -> WearBatchRequest:
    return decode(WearBatchRequest, raw)


def _json_body(request: Request) -> None:
    """422 for a body declared as something else than JSON, as FastAPI answers it (it
    reads a body as JSON when Content-Type is absent, ``*/json`` or ``*/*+json``)."""
    kind = request.headers.get("content-type")
    if kind is not None:
        subtype = kind.partition(";")[0].strip().lower().partition("/")[2]
        if not (subtype == "json" or subtype.endswith("+json")):
            raise invalid([((), f"the body must be JSON (Content-Type {kind!r})")])


def _request_body(model: type[BaseModel], examples: Examples) -> dict[str, Any]:
    """OpenAPI's requestBody for a route that reads its body itself."""
    schema = model.model_json_schema()
    assert "$defs" not in schema  # inlined below: its references would not resolve
    content = {"application/json": {"schema": schema, "examples": examples}}
    return {"requestBody": {"required": True, "content": content}}


@router.post("", response_model=WearResponse, openapi_extra=_request_body(WearRequest, WEAR))
async def wear(request: Request) -> Response:
    """One contact -> its erosive and abrasive increments and the clamped total."""
    _json_body(request)
    return _json(compute_one(decode(WearRequest, await request.body())))


def encode_batch(out: BatchWear) -> bytes:
    """The JSON of a WearBatchResponse, from the arrays (volume fractions, flags)."""
    return orjson.dumps(
        {
            "count": int(out.attrition.size),
            "xi_abrasive": out.xi_abrasive,
            "xi_erosive": out.xi_erosive,
            "attrition": out.attrition,
            "limits": {
                "velocity": out.velocity_limited,
                "force": out.force_limited,
                "attrition": out.attrition_limited,
            },
        },
        option=orjson.OPT_SERIALIZE_NUMPY,
    )


def answer_batch(raw: bytes) -> Response:
    """The whole batch computation, body in, answer out (CPU-bound: run off the loop)."""
    return Response(encode_batch(compute(decode_batch(raw))), media_type="application/json")


@router.post(
    "/batch",
    response_model=WearBatchResponse,
    responses=WORK_RESPONSES,
    openapi_extra=_request_body(WearBatchRequest, WEAR_BATCH),
)
async def wear_many(request: Request) -> Response:
    """Columns of up to 1,000,000 contacts, vectorised through the same kernel."""
    _json_body(request)
    raw = await request.body()  # within the app's body-size limits
    state = request.app.state
    # on the bounded work queue, like the simulations: 503 rather than a pile-up
    return await state.queue.run(
        Deadline(state.settings.sim_timeout_s), lambda _deadline: answer_batch(raw)
    )
