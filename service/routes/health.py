from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from fastapi import APIRouter

from service.schemas import Health

router = APIRouter(tags=["health"])


@router.get("/healthz")
def healthz() -> Health:
    try:
        v = version("attrition-kit")
    except PackageNotFoundError:  # pragma: no cover - a source tree without install
        v = "unknown"
    return Health(status="ok", version=v)
