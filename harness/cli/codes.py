"""``attrition codes``: how LAMMPS and LIGGGHTS differ, switch by switch (docs/codes.md).
The command parses its arguments into what to compare (:func:`_targets`,
:func:`_binaries`), runs it (:func:`_run`) and prints the outcome (:func:`_print_tables`,
:func:`_print_outcome`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table
from rich.text import Text

from harness.cli.options import SeedOption, VaryOption, ZipOption
from harness.codes.report import (
    RunInfo,
    TableData,
    case_tables,
    sweep_tables,
    write_cases,
    write_sweep,
)
from harness.codes.runs import (
    CODES,
    DIALECT_TOLERANCE,
    Comparison,
    Target,
    compare,
    member_name,
    target,
    two_body,
)
from harness.engines.lammps.engine import LAMMPS
from harness.engines.liggghts.engine import LIGGGHTS_ATTRITION
from harness.engines.registry import PRODUCTION_ENGINES
from refmodel.case.errors import CaseError
from refmodel.case.files import bundled_cases, load_case
from refmodel.console import console, description_column, fail, progress_bar, verdict
from refmodel.study.sweep.errors import SweepError
from refmodel.study.sweep.files import find_case, sweep_from_arguments
from refmodel.study.sweep.spec import Sweep


def codes_command(
    cases: Annotated[
        list[str] | None,
        typer.Argument(
            help="two-body case files or bundled case names; default: every bundled case of "
            "two spheres or a sphere and a wall"
        ),
    ] = None,
    out: Annotated[
        Path, typer.Option(help="folder for codes.md, codes.json and PNGs (or <sweep>.*)")
    ] = Path("out/codes"),
    sweep: Annotated[
        str | None,
        typer.Option(
            help="compare a sweep's members instead: a sweep file or bundled sweep, or a case "
            "with --vary (docs/sweeps.md)"
        ),
    ] = None,
    vary: VaryOption = None,
    zip_axes: ZipOption = False,
    seed: SeedOption = None,
    liggghts: Annotated[
        str | None, typer.Option(help="the LIGGGHTS add-on (liggghts-attrition) to run")
    ] = None,
    lammps: Annotated[str | None, typer.Option(help="the LAMMPS binary (lmp) to run")] = None,
    jobs: Annotated[int, typer.Option(help="engine runs at a time (processes)")] = 2,
    quiet: Annotated[bool, typer.Option(help="no progress bar, no tables")] = False,
) -> None:
    """How LAMMPS and LIGGGHTS differ: run two-body cases in both (LIGGGHTS with the
    add-on's wear), each in its own dialect, dumped every step; report the differences of
    the first contact's outcomes (rebound velocity and spin, restitutions, contact time,
    largest overlap, attrition) and attribute each to the dialect switches, turning one
    at a time in the reference (docs/codes.md). Exit status 1 if a run fails or the
    reference's dialects do not equal the codes, 2 for bad arguments."""
    if jobs < 1:
        raise fail("--jobs must be at least 1", soft_wrap=True)
    if sweep is None and (vary or zip_axes or seed is not None):
        raise fail("--vary, --zip and --seed go with --sweep", soft_wrap=True)
    if sweep is not None and cases:
        raise fail("--sweep compares one sweep: no cases with it", soft_wrap=True)
    targets, swept = _targets(cases or [], sweep, vary or [], zip_axes, seed)
    binaries = _binaries(liggghts, lammps)
    info = RunInfo(_command_line(cases or [], sweep, vary or [], zip_axes, seed, out), binaries)
    results = _run(targets, binaries, jobs, quiet)
    if swept is None:
        written = write_cases(results, out, info)
        tables = [t for c in results if c.complete for t in case_tables(c)]
    else:
        written = write_sweep(results, swept, out, info)
        tables = sweep_tables(results, swept)
    if not quiet:
        _print_tables(tables)
    if not _print_outcome(results, written):
        raise typer.Exit(1)


def _targets(
    cases: list[str], sweep: str | None, vary: list[str], zip_axes: bool, seed: int | None
) -> tuple[list[Target], Sweep | None]:
    """What to compare: the members of the sweep ``sweep`` names (and the sweep), else
    the cases named, else every bundled two-body case; exit status 2 for a bad one."""
    try:
        if sweep is not None:
            swept = sweep_from_arguments(sweep, vary, zip_axes, seed)
            members = [
                target(c, member_name(swept, m), swept.frame, m.values) for m, c in swept.cases()
            ]
            return members, swept
        if cases:
            return [target(load_case(find_case(text))) for text in cases], None
        loaded = [load_case(p) for p in bundled_cases()]
        return [target(c) for c in loaded if two_body(c)], None
    except (SweepError, CaseError, ValueError) as err:
        raise fail(err, soft_wrap=True) from None


def _binaries(liggghts: str | None, lammps: str | None) -> dict[str, str]:
    """The program of each code (code -> program): the one given, else the engine's
    own; exit status 2 for a code without one."""
    binaries = {}
    for code, given, flag in (
        (LIGGGHTS_ATTRITION, liggghts, "--liggghts"),
        (LAMMPS, lammps, "--lammps"),
    ):
        engine = PRODUCTION_ENGINES[code]
        found = engine.find(given)
        if found is None:
            raise fail(f"{code} is needed: {engine.where}, or {flag}", soft_wrap=True)
        binaries[code] = found
    return binaries


def _command_line(
    cases: list[str],
    sweep: str | None,
    vary: list[str],
    zip_axes: bool,
    seed: int | None,
    out: Path,
) -> str:
    """The command as the reports show it."""
    words = ["attrition codes", *cases]
    if sweep is not None:
        words += [f"--sweep {sweep}", *(f"--vary {v}" for v in vary)]
        words += ["--zip"] if zip_axes else []
        words += [f"--seed {seed}"] if seed is not None else []
    return " ".join([*words, f"--out {out}"])


def _run(
    targets: list[Target], binaries: dict[str, str], jobs: int, quiet: bool
) -> list[Comparison]:
    """Every target in both codes (``jobs`` runs at a time) and in the reference, under a
    progress bar of both."""
    with progress_bar("codes", "runs", quiet, description_column()) as bar:
        engines_task = bar.add_task("engine runs", total=len(targets) * len(CODES))
        reference_task = bar.add_task("reference runs", total=None)

        def engine_done(name: str, code: str) -> None:
            bar.update(engines_task, advance=1, description=f"{code} {name}")

        def reference(done: int, total: int) -> None:
            bar.update(reference_task, completed=done, total=total)

        return compare(
            targets, binaries, jobs=jobs, engines_done=engine_done, reference_progress=reference
        )


def _print_tables(tables: list[TableData]) -> None:
    """The reports' terminal tables, as rich tables."""
    for data in tables:
        table = Table(title=data.title, caption=data.caption)
        for k, col in enumerate(data.header):
            table.add_column(col, justify="left" if k < data.left else "right")
        for row in data.rows:
            table.add_row(*row)
        console.print(table)


def _print_outcome(results: list[Comparison], written: list[Path]) -> bool:
    """What could not be compared and why, how far the reference's dialects are from
    the codes, where LAMMPS' attrition came from, and the files ``written``; whether
    every run ran and every dialect equals its code."""
    for c in results:
        if c.not_runnable is not None:
            console.print(Text.assemble(f"{c.name}: ", (c.not_runnable, "yellow")))
        elif c.error is not None:
            console.print(Text.assemble(verdict(False), f" {c.name}: {c.error}"), soft_wrap=True)
    done = [c for c in results if c.complete]
    mismatched = [c.name for c in done if not c.dialects_match]
    worst = max((c.worst_dialect_error() for c in done), default=0.0)
    above = f" above {DIALECT_TOLERANCE:g} in {', '.join(mismatched)}" if mismatched else ""
    console.print(
        Text.assemble(
            f"{len(done)} compared, {len(results) - len(done)} not; the reference's dialects "
            f"against the codes: largest difference {worst:.2g} of an outcome's scale",
            (above, "red"),
        ),
        soft_wrap=True,
    )
    for source in sorted({c.attrition_from[LAMMPS] for c in done}):
        console.print(f"LAMMPS' attrition: {source}", highlight=False, soft_wrap=True)
    console.print(f"wrote {', '.join(str(p) for p in written)}", highlight=False, soft_wrap=True)
    return not mismatched and all(c.error is None for c in results)
