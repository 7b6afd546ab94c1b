"""The HTTP service: ``create_app()`` wires settings, error handlers and routes."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.exceptions import RequestValidationError

from service.errors import COMMON_RESPONSES, BodySizeLimit, validation_handler
from service.jobs import WorkQueue
from service.routes import cases, health, model, page, simulate, sweep, wear
from service.settings import Settings


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings.from_env()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        yield
        app.state.queue.shutdown()

    app = FastAPI(
        lifespan=lifespan,
        responses=COMMON_RESPONSES,
        title="attrition-kit",
        summary="The wear laws of tangential history/attrition, the bundled cases, the model",
    )
    app.state.settings = settings
    app.state.queue = WorkQueue(settings.workers, settings.queue)
    app.add_middleware(BodySizeLimit, max_bytes=settings.max_body_bytes)
    app.add_exception_handler(RequestValidationError, validation_handler)
    for module in (health, wear, simulate, sweep, cases, model):
        app.include_router(module.router)
    app.include_router(page.router)
    return app
