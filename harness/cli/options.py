"""The options more than one of the harness's commands take."""

from __future__ import annotations

from typing import Annotated

import typer

#: the options that make a sweep of a case (``check --sweep`` and ``codes --sweep``)
VaryOption = Annotated[
    list[str] | None, typer.Option(help="with --sweep CASE: an axis PATH=VALUES")
]
ZipOption = Annotated[bool, typer.Option("--zip", help="with --sweep: zip the axes")]
SeedOption = Annotated[int | None, typer.Option(help="with --sweep: the random axes' seed")]
#: the production engine's binary (``check`` and ``fuzz``; ``--liggghts`` kept as an alias)
BinaryOption = Annotated[
    str | None,
    typer.Option("--binary", "--liggghts", help="the engine's binary (LIGGGHTS, lmp ...)"),
]
