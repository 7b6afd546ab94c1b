"""The benchmark's baseline: a FastAPI app whose ``POST /v1/wear`` validates the same
request model as the service (``WearRequest``) and answers a constant of the same
shape (``WearResponse``), doing no work. What the service costs beyond FastAPI itself
is ours against this, measured side by side (bench/service.py).

Served by ``uvicorn bench.bare_app:app``."""

from __future__ import annotations

from fastapi import FastAPI

from service.schemas import Limits, WearRequest, WearResponse

app = FastAPI(title="bare baseline")

#: the answer to every request: numbers of the real answer's kind and shape
CONSTANT = WearResponse(
    xi_abrasive=2e-6,
    xi_erosive=7.5e-6,
    attrition=9.5e-6,
    limits=Limits(velocity=False, force=False, attrition=False),
)


@app.post("/v1/wear")
async def wear(req: WearRequest) -> WearResponse:
    """The request is parsed and validated by FastAPI as in the service, then ignored.
    ``async def``: no thread-pool hop, the cheapest a FastAPI endpoint can be."""
    del req
    return CONSTANT


@app.get("/healthz")
async def healthz() -> dict[str, str]:
    return {"status": "ok"}
