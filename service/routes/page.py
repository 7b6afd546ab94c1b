"""``GET /``: the page (service/static/): one contact and its attrition over N impacts
(app.js), one impact's time series and a wear map over speed and angle (impact.js)."""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter, HTTPException
from fastapi.responses import FileResponse

STATIC = Path(__file__).resolve().parent.parent / "static"

#: the files the page is made of, and their media types (nothing else is served)
FILES = {
    "index.html": "text/html; charset=utf-8",
    "app.js": "text/javascript; charset=utf-8",
    "impact.js": "text/javascript; charset=utf-8",
    "style.css": "text/css; charset=utf-8",
}

#: the page loads nothing from elsewhere; the browser holds it to that
HEADERS = {
    "Content-Security-Policy": "default-src 'self'; object-src 'none'; base-uri 'none'; "
    "form-action 'self'; frame-ancestors 'none'",
    "X-Content-Type-Options": "nosniff",
}

router = APIRouter(include_in_schema=False)


def _file(name: str) -> FileResponse:
    if name not in FILES:
        raise HTTPException(404, f"no static file named '{name}'")
    return FileResponse(STATIC / name, media_type=FILES[name], headers=HEADERS)


@router.api_route("/", methods=["GET", "HEAD"])
def page() -> FileResponse:
    return _file("index.html")


@router.api_route("/static/{name}", methods=["GET", "HEAD"])
def static(name: str) -> FileResponse:
    return _file(name)
