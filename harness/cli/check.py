"""``attrition check``: a production engine against the reference, sample by sample
(or, with --sweep, a sweep's members as ensembles)."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import TextColumn
from rich.table import Table
from rich.text import Text

from harness.check.batch import CheckSetupError, choose_engine, parse_shard, run_checks
from harness.check.batch import shard as take_shard
from harness.check.compare import CaseReport
from harness.check.report import ratio, timing_totals, write_report
from harness.check.sweeps import check_sweep, write_sweep_check
from harness.cli.options import BinaryOption, SeedOption, VaryOption, ZipOption
from harness.engines.liggghts.engine import LIGGGHTS_ATTRITION
from harness.engines.protocol import ProductionEngine
from harness.engines.registry import PRODUCTION_ENGINES
from refmodel.case.errors import CaseError
from refmodel.case.files import bundled_cases
from refmodel.console import (
    console,
    description_column,
    err_console,
    fail,
    load_or_exit,
    print_expectations,
    progress_bar,
    table_title,
    verdict,
)
from refmodel.study.sweep.errors import SweepError
from refmodel.study.sweep.files import sweep_from_arguments


def _check_table(report: CaseReport) -> Table:
    """One row a compared quantity of one case."""
    notes = [
        f"{report.engine}",
        f"{report.bodies} bodies",
        f"{report.steps} steps",
        f"{report.engine} {report.engine_s:.2f} s, reference {report.reference_s:.2f} s",
        *report.run_notes(),
        *(f"warning {w['code']} ({w['source']}): {w['message']}" for w in report.warnings),
    ]
    codes = report.warning_codes
    flagged = f" (warnings: {', '.join(codes)})" if codes else ""
    table = Table(
        title=table_title(f"{report.case}: ", verdict(report.passed), flagged),
        caption=", ".join(notes),
    )
    for col in ("quantity", "max abs error", "max rel error", "tolerance", "worst step", ""):
        table.add_column(
            col, justify="left" if col in ("quantity", "") else "right", no_wrap=col == "quantity"
        )
    for q in report.quantities:
        table.add_row(
            q.name,
            f"{q.max_abs:.3g}",
            f"{q.max_rel:.3g}",
            f"{q.tolerance:.3g}",
            str(q.worst_step),
            "pass" if q.passed else verdict(False),
        )
    if report.error is not None:
        table.add_row(Text("error", style="red"), report.error, "", "", "", verdict(False))
        for line in report.log_lines:
            table.add_row("", line, "", "", "", "")
    return table


def _timing_table(reports: list[CaseReport]) -> Table:
    """Wall time of each case's engine run and reference run, with totals."""
    table = Table(title="wall time (s)")
    for col in ("case", "bodies", "steps", "engine s", "reference s", "ratio"):
        table.add_column(col, justify="left" if col == "case" else "right")
    for r in reports:
        table.add_row(
            r.case,
            str(r.bodies),
            str(r.steps),
            f"{r.engine_s:.2f}",
            f"{r.reference_s:.2f}",
            ratio(r.engine_s, r.reference_s),
        )
    t = timing_totals(reports)
    lig, ref = float(t["engine_s"] or 0.0), float(t["reference_s"] or 0.0)
    table.add_row("total", "", "", f"{lig:.2f}", f"{ref:.2f}", ratio(lig, ref), style="bold")
    return table


def check_command(
    cases: Annotated[
        list[Path] | None, typer.Argument(help="case files (TOML); default: all bundled")
    ] = None,
    engine: Annotated[
        str,
        typer.Option(
            help=" or ".join(f"{e.name} ({e.summary})" for e in PRODUCTION_ENGINES.values())
            + " or exec:PROGRAM (your own engine, docs/harness.md)"
        ),
    ] = LIGGGHTS_ATTRITION,
    liggghts: BinaryOption = None,
    np: Annotated[int, typer.Option("--np", help="MPI ranks an engine's run (mpirun)")] = 1,
    jobs: Annotated[int, typer.Option(help="cases checked in parallel (processes)")] = 2,
    shard: Annotated[
        str | None, typer.Option(help="K/N: every N-th case starting with the K-th")
    ] = None,
    report: Annotated[
        Path | None, typer.Option(help="folder for report.json, report.md, junit.xml, PNGs")
    ] = None,
    quiet: Annotated[bool, typer.Option(help="no progress bar, no tables")] = False,
    sweep: Annotated[
        str | None,
        typer.Option(
            help="check a sweep instead of cases: a sweep file or bundled sweep, or a case "
            "with --vary (docs/sweeps.md); members run as ensembles in both engines"
        ),
    ] = None,
    vary: VaryOption = None,
    zip_axes: ZipOption = False,
    seed: SeedOption = None,
    allow_unresolved: Annotated[
        bool,
        typer.Option(
            help="compare a scene whose particles move more than their radius in a "
            "step (tunnelling) instead of refusing it; the report says so on the case's line"
        ),
    ] = False,
) -> None:
    """Run cases in a production engine and in the reference and compare them sample by
    sample;
    a case outside the engine's limits is listed as not runnable, with the reason.
    With --sweep, every member of a sweep at its last step, and the sweep's [[expect]]
    in both engines. Exit status 1 if a case fails, 2 for bad arguments."""
    try:
        if np < 1 or jobs < 1:
            raise CheckSetupError("--np and --jobs must be at least 1")
        if np > 1 and shutil.which("mpirun") is None:
            raise CheckSetupError("--np > 1 needs mpirun (openmpi-bin)")
        if sweep is None and (vary or zip_axes or seed is not None):
            raise CheckSetupError("--vary, --zip and --seed go with --sweep")
        if sweep is not None and (cases or shard is not None):
            raise CheckSetupError("--sweep checks one sweep: no case files, no --shard")
        k, n = parse_shard(shard) if shard is not None else (1, 1)
        choice = choose_engine(engine, liggghts)
    except CheckSetupError as err:
        raise fail(err) from None
    if choice.note is not None:
        err_console.print(Text.assemble(("note:", "yellow"), f" {choice.note}"))
    if sweep is not None:
        _check_sweep(
            sweep, vary or [], zip_axes, seed, choice.engine, choice.binary, np, report, quiet
        )
        return
    loaded = [load_or_exit(p) for p in (cases or bundled_cases())]
    unique = list({c.name: c for c in loaded}.values())
    selected = take_shard(unique, k, n)
    workroot = report / "runs" if report is not None else None
    with progress_bar("check", "cases", quiet, description_column()) as bar:
        task = bar.add_task("", total=len(selected))

        def done(r: CaseReport) -> None:
            bar.update(task, advance=1, description=f"{r.case} {r.status}")

        reports = run_checks(
            selected,
            choice,
            np=np,
            jobs=jobs,
            workroot=workroot,
            done=done,
            allow_unresolved=allow_unresolved,
        )
    ran = [r for r in reports if r.not_runnable is None]
    if not quiet:
        for r in ran:
            console.print(_check_table(r))
    failed = [r for r in reports if r.failed]
    skipped = [r for r in reports if r.not_runnable is not None]
    if not quiet and ran:
        console.print(_timing_table(ran))
    for r in skipped:
        console.print(Text.assemble(f"{r.case}: ", (r.failure_message(), "yellow")), soft_wrap=True)
    for r in failed:
        console.print(Text.assemble(verdict(False), f" {r.case}: {r.failure_message()}"))
    for r in ran:
        if r.warnings:
            console.print(
                Text.assemble(f"{r.case}: ", (f"warnings: {', '.join(r.warning_codes)}", "yellow")),
                soft_wrap=True,
            )
    not_run = f", {len(skipped)} not runnable in {choice.engine.name}" if skipped else ""
    console.print(
        f"{len(ran) - len(failed)} of {len(ran)} cases pass{not_run} ({choice.engine.name}, "
        f"{choice.binary})",
        highlight=False,
    )
    if report is not None:
        write_report(reports, report)
        console.print(
            f"report in {report}/ (report.md, report.json, junit.xml, <case>.png)", highlight=False
        )
    if failed:
        raise typer.Exit(1)


def _check_sweep(
    target: str,
    vary: list[str],
    zip_axes: bool,
    seed: int | None,
    engine: ProductionEngine,
    binary: str,
    np: int,
    report: Path | None,
    quiet: bool,
) -> None:
    """``attrition check --sweep``: see check_command."""
    try:
        swept = sweep_from_arguments(target, vary, zip_axes, seed)
        swept.validate()
    except (SweepError, CaseError) as err:
        raise fail(err, soft_wrap=True) from None
    console.print(
        f"sweep {swept.name}: {swept.total} members, {engine.name} against the reference",
        highlight=False,
    )
    with tempfile.TemporaryDirectory(prefix="check-sweep-") as tmp:
        workroot = report / "runs" if report is not None else Path(tmp)
        with progress_bar(swept.name, "members", quiet, TextColumn("")) as bar:
            task = bar.add_task("", total=swept.total)
            try:
                result = check_sweep(
                    swept, engine, binary, workroot, np, lambda d: bar.update(task, completed=d)
                )
            except CaseError as err:  # a member the reference refuses as not physics
                raise fail(f"refused: {err}", soft_wrap=True) from None
    if result.error is not None:
        console.print(Text.assemble(verdict(False), f" {swept.name}: {result.error}"))
    failed = result.failed_members
    worst = max((c.worst for _, c in result.members), default=0.0)
    console.print(
        f"{len(result.members) - len(failed)} of {len(result.members)} members pass in "
        f"{engine.name} (worst {worst:.2g} of the tolerance; {result.processes} {engine.name} "
        f"process{'es' if result.processes != 1 else ''}, {result.engine_s:.1f} s; reference "
        f"{result.reference_s:.1f} s)" + (f"; failing members {failed[:10]}" if failed else ""),
        highlight=False,
        soft_wrap=True,
    )
    if result.mechanics_only:
        console.print(Text.assemble(("mechanics only:", "yellow"), f" {result.mechanics_only}"))
    counts = result.warning_counts
    if counts:
        of = f"of {len(result.members)} members"
        console.print(
            Text.assemble(
                ("warnings:", "yellow"),
                " " + ", ".join(f"{c} in {n} {of}" for c, n in counts.items()),
            ),
            soft_wrap=True,
        )
    expectations = (("reference", result.reference_expect), (engine.name, result.engine_expect))
    for name, checks in expectations:
        if checks:
            console.print(Text(f"expectations in {name}", style="bold"))
            print_expectations([c.record() for c in checks])
    if report is not None:
        written = write_sweep_check(result, report)
        console.print(f"report in {report}/ ({', '.join(p.name for p in written)})")
    if not result.passed:
        raise typer.Exit(1)
