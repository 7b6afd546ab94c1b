"""``attrition postprocess``: wear from the contact records of a code without an
attrition model."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from harness.engines.postprocess import (
    NotPostProcessable,
    RecordError,
    post_process,
    read_records,
    write_samples,
)
from refmodel.console import console, fail, load_or_exit


def postprocess_command(
    case_file: Annotated[Path, typer.Argument(help="the case file (TOML) the run ran")],
    records: Annotated[
        Path,
        typer.Argument(help="its contact records, CSV (docs/harness.md, 'Post-processed wear')"),
    ],
    out: Annotated[
        Path | None,
        typer.Option(help="write the samples as CSV: step, id, attrition, attritionFlux ..."),
    ] = None,
) -> None:
    """Wear from the contact records of a code without an attrition model (one row a
    touching contact a step): the reference's wear laws and accounting on them, at the
    reference's sample steps. Exit status 2 for a case whose wear cannot be
    post-processed or a malformed record file, with the reason."""
    case = load_or_exit(case_file)
    try:
        wear = post_process(case, read_records(records, case))
    except (NotPostProcessable, RecordError) as err:
        raise fail(err, soft_wrap=True) from None
    last = wear.outputs(len(wear.step) - 1)
    table = Table(title=f"{case.name}: post-processed wear at step {wear.step[-1]}")
    table.add_column("id", justify="right")
    for name in last:
        table.add_column(name, justify="right")
    for k in range(wear.scene.particles.n):
        table.add_row(str(k + 1), *(f"{values[k]:.6g}" for values in last.values()))
    console.print(table)
    if out is not None:
        write_samples(out, wear)
        console.print(f"samples in {out} ({len(wear.step)} steps)", highlight=False)
