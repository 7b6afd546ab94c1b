"""Error responses: 422 with the field path and the reason, 413 for a body too large."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from fastapi import Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from refmodel.case.errors import field_path
from service.schemas import Problem, ValidationProblem

#: documented on every operation (the 413 and 400 come before any route runs)
COMMON_RESPONSES: dict[int | str, dict[str, Any]] = {
    400: {"model": Problem, "description": "the body is not JSON, or a bad Content-Length"},
    413: {"model": Problem, "description": "the request body is too large"},
    422: {"model": ValidationProblem, "description": "the fields that are wrong, and why"},
}
#: of the operations that run work on the bounded queue
WORK_RESPONSES: dict[int | str, dict[str, Any]] = {
    503: {"model": Problem, "description": "every work slot is taken; retry after Retry-After s"},
    504: {"model": Problem, "description": "the work exceeded the wall-clock limit"},
}


def request_field(loc: Sequence[int | str]) -> str:
    """The path of a field in the request, spelled as the case loader spells it:
    ``("body", "normalForce", 3)`` -> ``normalForce[3]``, ``("body", "case",
    "interactions", "1-2", "velocityLimit")`` -> ``case.interactions."1-2".velocityLimit``
    (the body's ``case.`` stays: it is where the case sits in the request)."""
    return field_path(loc[1:] if loc and loc[0] in ("body", "path", "query") else loc)


#: checks across fields: (field or loc in the body, reason) pairs, for :func:`invalid`
Problems = list[tuple[str | tuple[str | int, ...], str]]


def invalid(problems: Problems) -> RequestValidationError:
    """A 422 for checks across fields: (field or loc, reason) pairs."""
    return RequestValidationError(
        [
            {
                "type": "value_error",
                "loc": ("body", *(f if isinstance(f, tuple) else (f,))),
                "msg": msg,
            }
            for f, msg in problems
        ]
    )


async def validation_handler(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    detail: list[dict[str, Any]] = []
    for e in exc.errors():
        loc = tuple(e.get("loc", ()))
        # unions report the branch tried (list[float] ...); the client needs the field only
        loc = tuple(p for p in loc if not (isinstance(p, str) and ("[" in p or p in _BRANCHES)))
        msg = str(e["msg"]).removeprefix("Value error, ")
        detail.append(
            {
                "field": request_field(loc),
                "loc": list(loc),
                "msg": msg,
                "type": e.get("type", "value_error"),
            }
        )
    # a column's scalar branch ("should be a valid number") is noise beside its items' errors
    fields = [d["field"] for d in detail]
    detail = [
        d
        for d in detail
        if not (
            d["type"] in ("float_type", "list_type")
            and any(f != d["field"] and f.startswith(d["field"] + "[") for f in fields)
        )
    ]
    return JSONResponse({"detail": detail}, status_code=422)


_BRANCHES = {"float", "list", "none", "constrained-float", "function-after"}


class BodySizeLimit:
    """413 (JSON, like every other error) for a request body over ``max_bytes``: on its
    Content-Length before anything is read, else on the bytes as they arrive."""

    def __init__(self, app: ASGIApp, max_bytes: int) -> None:
        self.app = app
        self.max_bytes = max_bytes

    def _too_large(self, size: int | str) -> str:
        return f"request body of {size} bytes exceeds {self.max_bytes}"

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        for key, value in scope["headers"]:
            if key == b"content-length":
                size = int(value) if value.isdigit() else -1
                if size < 0 or size > self.max_bytes:
                    status, reason = (
                        (400, "bad Content-Length") if size < 0 else (413, self._too_large(size))
                    )
                    await JSONResponse({"detail": reason}, status_code=status)(scope, receive, send)
                    return
        seen = 0

        async def counted() -> Message:
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.max_bytes:
                    # raised inside the route's body read: the app answers it as JSON
                    raise HTTPException(413, self._too_large(f"more than {self.max_bytes}"))
            return message

        await self.app(scope, counted, send)
