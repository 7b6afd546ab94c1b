"""The service's command of ``attrition``: ``serve`` (attrition/cli.py joins the commands)."""

from __future__ import annotations

import signal
from typing import Annotated

import typer

from refmodel.console import Commands, fail
from service.settings import Settings

app = Commands()


@app.command("serve")
def serve_command(
    host: Annotated[
        str | None, typer.Option(help="address to listen on [default: ATTRITION_HOST or 127.0.0.1]")
    ] = None,
    port: Annotated[
        int | None, typer.Option(help="TCP port [default: ATTRITION_PORT or 8000]")
    ] = None,
) -> None:
    """Serve the HTTP API (service/) with uvicorn; SIGTERM stops it with exit code 0.
    The service's settings come from ATTRITION_* variables (docs/service.md)."""
    # imported here for start-up time alone: at module level, uvicorn and FastAPI
    # (service.app) would add some 0.5 s, a third, to every command's start
    # (`attrition --help`: 1.39 s of CPU, 1.92 s with them)
    import uvicorn

    from service.app import create_app

    try:
        settings = Settings.from_env()
    except ValueError as err:
        raise fail(err) from None

    def stop(_signum: int, _frame: object) -> None:
        raise SystemExit(0)

    # uvicorn shuts down gracefully on SIGTERM and then re-raises it under the handler
    # it found: the default one would end a clean stop with 143 (killed) instead of 0
    signal.signal(signal.SIGTERM, stop)
    uvicorn.run(create_app(settings), host=host or settings.host, port=port or settings.port)
