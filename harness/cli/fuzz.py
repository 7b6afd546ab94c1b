"""``attrition fuzz``: random valid scenes in a production engine against the reference,
each disagreement shrunk to a case file that reproduces it."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import TextColumn
from rich.text import Text

from harness.check.batch import CheckSetupError, choose_engine
from harness.cli.options import BinaryOption
from harness.engines.liggghts.engine import LIGGGHTS_ATTRITION
from harness.engines.registry import PRODUCTION_ENGINES
from harness.fuzz.run import DEFAULT_SEED, SHRINK_AT_MOST, run_fuzz
from refmodel.console import console, fail, progress_bar


def fuzz_command(
    engine: Annotated[
        str, typer.Option(help=" or ".join(PRODUCTION_ENGINES) + " or exec:PROGRAM")
    ] = LIGGGHTS_ATTRITION,
    liggghts: BinaryOption = None,
    n: Annotated[int, typer.Option("--n", help="random scenes to run")] = 1000,
    seed: Annotated[
        str, typer.Option(help="the scenes' seed (an integer), or 'clock' for one from the time")
    ] = str(DEFAULT_SEED),
    out: Annotated[
        Path | None,
        typer.Option(help="folder for the disagreeing scenes (case files) and fuzz.json"),
    ] = None,
    assemblies: Annotated[
        bool, typer.Option(help="small random assemblies on a floor instead, each checked alone")
    ] = False,
    shrink: Annotated[
        int, typer.Option(help="disagreements shrunk (each some 80 engine runs); 0: none")
    ] = SHRINK_AT_MOST,
    quiet: Annotated[bool, typer.Option(help="no progress bar")] = False,
) -> None:
    """Random valid two-body scenes across the keyword space (or, with --assemblies,
    small assemblies), run as ensembles in a production engine and in the reference and
    compared member by member; each
    disagreeing scene is shrunk to a small case file in OUT (default out/fuzz/ENGINE)
    that reproduces it with ``attrition check``. The seed is printed, so a run can be
    repeated. Exit status 1 if a scene disagrees, 2 for bad arguments."""
    try:
        if n < 1 or shrink < 0:
            raise CheckSetupError("--n must be at least 1, --shrink at least 0")
        if seed == "clock":
            seed_value = time.time_ns() % 2**32
        elif seed.isdigit():
            seed_value = int(seed)
        else:
            raise CheckSetupError(f"--seed: {seed!r} is neither a non-negative integer nor 'clock'")
        choice = choose_engine(engine, liggghts)
    except CheckSetupError as err:
        raise fail(err) from None
    folder = out if out is not None else Path("out") / "fuzz" / choice.engine.name
    console.print(
        f"attrition fuzz --engine {choice.engine.name} --n {n} --seed {seed_value}",
        highlight=False,
    )
    with (
        tempfile.TemporaryDirectory(prefix="fuzz-") as tmp,
        progress_bar("fuzz", "scenes", quiet, TextColumn("")) as bar,
    ):
        task = bar.add_task("", total=n)
        result = run_fuzz(
            choice.engine,
            choice.binary,
            n,
            seed_value,
            Path(tmp),
            folder,
            progress=lambda message: console.print(message, highlight=False, soft_wrap=True),
            tick=lambda members: bar.update(task, advance=members),
            shrink_at_most=shrink,
            assemblies=assemblies,
        )
    for d in result.disagreements:
        where = f" -> {d.path}" if d.path is not None else ""
        what = d.error or f"{d.quantity} at {d.ratio:.3g} x its tolerance"
        console.print(Text.assemble(("DISAGREE", "red"), f" {d.case}: {what}{where}"))
    console.print(
        f"{n - len(result.disagreements)} of {n} scenes agree ({choice.engine.name}, seed "
        f"{seed_value}, {result.wall_s:.1f} s); summary in {folder / 'fuzz.json'}",
        highlight=False,
        soft_wrap=True,
    )
    if not result.passed:
        raise typer.Exit(1)
