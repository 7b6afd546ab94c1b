"""The harness's commands of ``attrition``: ``check`` (a production engine against the
reference, sample by sample), ``accuracy`` (the time-step sweep, in any engine),
``codes`` (how LAMMPS and LIGGGHTS differ, switch by switch) and ``postprocess`` (wear
from a code's contact records); attrition/cli.py joins them with the other packages'
commands."""

from __future__ import annotations

import math
import shutil
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.progress import TextColumn
from rich.table import Table
from rich.text import Text

from harness.engines.liggghts.engine import LIGGGHTS_ATTRITION
from harness.engines.protocol import UnknownEngine
from harness.engines.registry import ENGINES, LIGGGHTS_ENGINES, PRODUCTION_ENGINES
from harness.engines.registry import engine as engine_called
from harness.fuzz.run import DEFAULT_SEED, SHRINK_AT_MOST
from refmodel.case.files import bundled_cases
from refmodel.case.model import Case
from refmodel.console import (
    Commands,
    console,
    description_column,
    err_console,
    error,
    load_or_exit,
    progress_bar,
    table_title,
    verdict,
)
from refmodel.identity import REFERENCE
from refmodel.integrate.modes import fixed_step_names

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

if TYPE_CHECKING:
    from harness.check.compare import CaseReport
    from refmodel.study.accuracy import Point, Runner, Sweep

app = Commands()

#: ``accuracy --engine`` names of earlier versions, refused with what to write now
OLD_ENGINE_NAMES = {
    "ref": REFERENCE,
    "both": f"{REFERENCE},{LIGGGHTS_ATTRITION}",
}


def _check_table(report: CaseReport) -> Table:
    """One row a compared quantity of one case."""
    notes = [
        f"{report.engine}",
        f"{report.bodies} bodies",
        f"{report.steps} steps",
        f"{report.engine} {report.engine_s:.2f} s, reference {report.reference_s:.2f} s",
    ]
    if report.shortened_to is not None:
        notes.append(f"shortened to its first {report.shortened_to} steps")
    if report.mechanics_only is not None:
        notes.append(f"mechanics only ({report.mechanics_only})")
    if report.post_processed is not None:
        notes.append(f"{report.post_processed}, {report.postprocess_s:.2f} s")
    table = Table(
        title=table_title(f"{report.case}: ", verdict(report.passed)), caption=", ".join(notes)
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
    from harness.check.report import ratio, timing_totals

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


@app.command("check")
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
) -> None:
    """Run cases in a production engine and in the reference and compare them sample by
    sample;
    a case outside the engine's limits is listed as not runnable, with the reason.
    With --sweep, every member of a sweep at its last step, and the sweep's [[expect]]
    in both engines. Exit status 1 if a case fails, 2 for bad arguments."""
    from harness.check.batch import CheckSetupError, choose_engine, parse_shard, run_checks
    from harness.check.batch import shard as take_shard
    from harness.check.report import write_report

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
        error(err)
        raise typer.Exit(2) from None
    if choice.note is not None:
        err_console.print(Text.assemble(("note:", "yellow"), f" {choice.note}"))
    if sweep is not None:
        _check_sweep(
            sweep, vary or [], zip_axes, seed, choice.engine.name, choice.binary, np, report, quiet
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

        reports = run_checks(selected, choice, np=np, jobs=jobs, workroot=workroot, done=done)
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
    engine: str,
    binary: str,
    np: int,
    report: Path | None,
    quiet: bool,
) -> None:
    """``attrition check --sweep``: see check_command."""
    import tempfile

    from harness.check.sweeps import check_sweep, write_sweep_check
    from refmodel.case.errors import CaseError
    from refmodel.console import print_expectations
    from refmodel.study.sweep import SweepError, sweep_from_arguments

    try:
        swept = sweep_from_arguments(target, vary, zip_axes, seed)
        swept.validate()
    except (SweepError, CaseError) as err:
        error(err, soft_wrap=True)
        raise typer.Exit(2) from None
    console.print(
        f"sweep {swept.name}: {swept.total} members, {engine} against the reference",
        highlight=False,
    )
    with tempfile.TemporaryDirectory(prefix="check-sweep-") as tmp:
        workroot = report / "runs" if report is not None else Path(tmp)
        with progress_bar(swept.name, "members", quiet, TextColumn("")) as bar:
            task = bar.add_task("", total=swept.total)
            result = check_sweep(
                swept, engine, binary, workroot, np, lambda d: bar.update(task, completed=d)
            )
    if result.error is not None:
        console.print(Text.assemble(verdict(False), f" {swept.name}: {result.error}"))
    failed = result.failed_members
    worst = max((c.worst for _, c in result.members), default=0.0)
    console.print(
        f"{len(result.members) - len(failed)} of {len(result.members)} members pass in "
        f"{engine} (worst {worst:.2g} of the tolerance; {result.processes} {engine} "
        f"process{'es' if result.processes != 1 else ''}, {result.engine_s:.1f} s; reference "
        f"{result.reference_s:.1f} s)" + (f"; failing members {failed[:10]}" if failed else ""),
        highlight=False,
        soft_wrap=True,
    )
    if result.mechanics_only:
        console.print(Text.assemble(("mechanics only:", "yellow"), f" {result.mechanics_only}"))
    for name, checks in (("reference", result.reference_expect), (engine, result.engine_expect)):
        if checks:
            console.print(Text(f"expectations in {name}", style="bold"))
            print_expectations([c.record() for c in checks])
    if report is not None:
        written = write_sweep_check(result, report)
        console.print(f"report in {report}/ ({', '.join(p.name for p in written)})")
    if not result.passed:
        raise typer.Exit(1)


def _accuracy_table(result: Sweep) -> Table:
    from refmodel.study.accuracy import NAMES

    table = Table(title=f"{result.case}: observed order of convergence")
    table.add_column("engine / mode")
    for q in NAMES:
        table.add_column(q, justify="right")
    for (engine, mode), orders in result.orders().items():
        cells = ("n/a" if math.isnan(o) else f"{o:.2f}" for o in orders.values())
        table.add_row(f"{engine} / {mode}", *cells)
    return table


class _BadArgument(ValueError):
    """A bad ``accuracy`` argument: exit status 2 with the message."""


def parse_engines(text: str) -> list[str]:
    """``--engine``: engine names, comma-separated, each once; _BadArgument otherwise."""
    names = [e.strip() for e in text.split(",") if e.strip()]
    for e in names:
        if e in OLD_ENGINE_NAMES:
            raise _BadArgument(f"--engine {e!r} is now --engine {OLD_ENGINE_NAMES[e]}")
        try:
            engine_called(e)
        except UnknownEngine as err:
            raise _BadArgument(f"--engine: {err}") from None
    if not names:
        raise _BadArgument(f"--engine: none given; one or more of {', '.join(ENGINES)}")
    if len(set(names)) != len(names):
        raise _BadArgument("--engine names an engine twice")
    return names


def _runners(engines: list[str], liggghts: str | None) -> dict[str, Runner]:
    """A sweep runner for every LIGGGHTS engine of ``engines`` (``liggghts``: its binary)."""
    from harness.check.accuracy import liggghts_runner

    wanted = [LIGGGHTS_ENGINES[e] for e in engines if e in LIGGGHTS_ENGINES]
    if liggghts is not None and len(wanted) != 1:
        raise _BadArgument(
            f"--liggghts gives the binary of one LIGGGHTS engine; --engine names {len(wanted)}"
        )
    runners: dict[str, Runner] = {}
    for lig in wanted:
        binary = lig.find(liggghts)
        if binary is None:
            raise _BadArgument(f"--engine {lig.name} needs its binary: {lig.where}, or --liggghts")
        runners[lig.name] = liggghts_runner(lig, binary)
    return runners


def runnable_engines(case: Case, engines: list[str]) -> tuple[list[str], dict[str, str]]:
    """The engines of ``engines`` that can run ``case``'s sweep, and for the others why not."""
    from harness.check.accuracy import sweep_not_runnable

    reasons = {}
    for e in engines:
        lig = LIGGGHTS_ENGINES.get(e)
        reason = ENGINES[e].not_runnable(case) if lig is None else sweep_not_runnable(lig, case)
        if reason is not None:
            reasons[e] = reason
    return [e for e in engines if e not in reasons], reasons


def _lines(engines: list[str], modes: list[str]) -> int:
    """Sweep lines: the reference runs each mode, every other engine its own."""
    return sum(len(modes) if e == REFERENCE else 1 for e in engines)


@app.command("accuracy")
def accuracy_command(
    case_file: Annotated[
        Path | None, typer.Argument(help="a case file (TOML) of one or two particles")
    ] = None,
    all_cases: Annotated[
        bool, typer.Option("--all", help="every bundled two-body case, and a summary")
    ] = False,
    engine: Annotated[
        str,
        typer.Option(
            help=f"engines, comma-separated: {', '.join(ENGINES)} (e.g. "
            f"{REFERENCE},{LIGGGHTS_ATTRITION})"
        ),
    ] = REFERENCE,
    dts: Annotated[
        str | None,
        typer.Option(
            help="time steps in s, comma-separated; default: 8 log-spaced from "
            "t_c/10 to t_c/3000 of the first contact"
        ),
    ] = None,
    modes: Annotated[
        str, typer.Option(help="integration modes of the reference, comma-separated")
    ] = ",".join(fixed_step_names()),
    out: Annotated[Path, typer.Option(help="output folder")] = Path("out/accuracy"),
    liggghts: Annotated[
        str | None, typer.Option(help="the binary of the (one) LIGGGHTS engine asked for")
    ] = None,
    quiet: Annotated[bool, typer.Option(help="no progress bar")] = False,
) -> None:
    """Sweep the time step (and the integration mode) of a two-body case against its
    converged solution; write accuracy.md, accuracy.csv and accuracy.png into OUT.
    With --all: every bundled two-body case into OUT/<case>/, and summary.md,
    summary.csv and frontier.png into OUT. An engine that cannot run a case (its
    limits) is left out of that case's sweep, with the reason."""
    from refmodel.study import accuracy
    from refmodel.study.accuracy_report import case_timesteps

    def fail(message: str) -> typer.Exit:
        error(message)
        return typer.Exit(2)

    try:
        engines = parse_engines(engine)
    except _BadArgument as err:
        raise fail(str(err)) from None
    mode_list = [m.strip() for m in modes.split(",") if m.strip()]
    names = fixed_step_names()
    bad = [m for m in mode_list if m not in names]
    if bad or not mode_list:
        raise fail(f"--modes: {', '.join(bad) or 'none given'}; each one of {', '.join(names)}")
    try:
        dt_list = None if dts is None else [float(v) for v in dts.split(",") if v.strip()]
    except ValueError:
        raise fail(f"--dts must be numbers in s, comma-separated, not {dts!r}") from None
    if all_cases == (case_file is not None):
        raise fail("give either a case file or --all")
    if dt_list is not None and any(not (d > 0.0 and math.isfinite(d)) for d in dt_list):
        raise fail("--dts: every time step must be a positive number of seconds")
    try:
        runners = _runners(engines, liggghts)
    except _BadArgument as err:
        raise fail(str(err)) from None
    if case_file is None:
        _accuracy_all(engines, mode_list, runners, dt_list, out, quiet)
        return
    case = load_or_exit(case_file)
    try:
        # the first impact's Hertz time, or the advisor's for bodies resting in contact
        steps = dt_list if dt_list is not None else case_timesteps(case)[0]
    except ValueError as err:
        raise fail(str(err).replace("(dts)", "(--dts)")) from None
    if not accuracy.two_body(case):
        raise fail(f"the sweep needs a case of one or two particles, not {len(case.bodies)}")
    usable, reasons = runnable_engines(case, engines)
    for e, why in reasons.items():
        console.print(Text.assemble(("not runnable", "yellow"), f" in {e}: {why}"), soft_wrap=True)
    if not usable:
        console.print(
            f"{case.name}: no engine asked for can run it; nothing written", highlight=False
        )
        return
    total = len(steps) * _lines(usable, mode_list)
    with progress_bar(f"accuracy {case.name}", "runs", quiet, description_column()) as bar:
        task = bar.add_task("converged solution", total=total)

        def done(p: accuracy.Point) -> None:
            bar.update(task, advance=1, description=f"{p.engine}/{p.mode} {p.steps} steps")

        try:
            result = accuracy.sweep(case, steps, mode_list, usable, runners, done=done)
        except ValueError as err:
            raise fail(str(err)) from None
        except RuntimeError as err:  # harness.engine.LiggghtsError: a failed LIGGGHTS run
            error(err, label="LIGGGHTS failed:")
            raise typer.Exit(1) from None
    files = accuracy.write_outputs(result, out)
    if not quiet:
        console.print(_accuracy_table(result))
    console.print(f"wrote {', '.join(str(f) for f in files.values())}", highlight=False)


def _accuracy_all(
    engines: list[str],
    modes: list[str],
    runners: dict[str, Runner],
    dts: list[float] | None,
    out: Path,
    quiet: bool,
) -> None:
    """``accuracy --all``: sweep every bundled case that is a two-body scene; a line of
    progress a run (readable in a log file too)."""
    from refmodel.study import accuracy_report as rep

    loaded = [load_or_exit(p) for p in bundled_cases()]
    cases = [c for c in loaded if rep.two_body(c)]
    summaries = []
    started = time.perf_counter()
    for k, case in enumerate(cases, 1):
        head = f"[{k}/{len(cases)}] {case.name}"

        def done(p: Point, head: str = head) -> None:
            if not quiet:
                err_console.print(
                    f"{head}: {p.engine}/{p.mode} {p.steps} steps, "
                    f"{p.wall_s:.2f} s ({time.perf_counter() - started:.0f} s "
                    "in all)",
                    highlight=False,
                    soft_wrap=True,
                )

        usable, reasons = runnable_engines(case, engines)
        if not usable:
            why = "; ".join(f"not runnable in {e}: {r}" for e, r in reasons.items())
            s = rep.CaseSummary(case.name, why)
        else:
            try:
                s = rep.report_case(case, usable, modes, runners, dts, done=done)
            except ValueError as err:
                s = rep.CaseSummary(case.name, f"sweep failed: {err}")
            except RuntimeError as err:  # harness.engine.LiggghtsError
                s = rep.CaseSummary(case.name, f"LIGGGHTS failed: {err}")
            s.not_runnable = reasons
        if not quiet:
            lines = _lines(usable, modes)
            note = f"refused: {s.refused}" if s.refused else f"{lines} lines, target {s.target()}"
            err_console.print(f"{head}: {note}", highlight=False, soft_wrap=True)
            for e, why in s.not_runnable.items():
                err_console.print(
                    f"{head}: not runnable in {e}: {why}", highlight=False, soft_wrap=True
                )
        summaries.append(s)
    files = rep.write_report(summaries, out)
    skipped = [c.name for c in loaded if not rep.two_body(c)]
    console.print(f"not two-body scenes, left out: {', '.join(skipped)}", highlight=False)
    console.print(
        f"wrote {', '.join(str(f) for f in files.values())} and {out}/<case>/", highlight=False
    )


@app.command("codes")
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
    from harness.codes import report as rep
    from harness.codes import runs as cmp
    from refmodel.case.errors import CaseError
    from refmodel.case.files import load_case
    from refmodel.study.sweep import SweepError, find_case, sweep_from_arguments

    def fail(message: str) -> typer.Exit:
        error(message, soft_wrap=True)
        return typer.Exit(2)

    if jobs < 1:
        raise fail("--jobs must be at least 1")
    if sweep is None and (vary or zip_axes or seed is not None):
        raise fail("--vary, --zip and --seed go with --sweep")
    if sweep is not None and cases:
        raise fail("--sweep compares one sweep: no cases with it")
    swept = None
    try:
        if sweep is not None:
            swept = sweep_from_arguments(sweep, vary or [], zip_axes, seed)
            targets = [
                cmp.target(c, cmp.member_name(swept, m), swept.frame, m.values)
                for m, c in swept.cases()
            ]
        elif cases:
            targets = [cmp.target(load_case(find_case(text))) for text in cases]
        else:
            loaded = [load_case(p) for p in bundled_cases()]
            targets = [cmp.target(c) for c in loaded if cmp.two_body(c)]
    except (SweepError, CaseError, ValueError) as err:
        raise fail(str(err)) from None
    binaries = {}
    for code, given in ((cmp.LIGGGHTS_ATTRITION, liggghts), (cmp.LAMMPS_ENGINE, lammps)):
        engine = PRODUCTION_ENGINES[code]
        found = engine.find(given)
        if found is None:
            flag = "--liggghts" if code == cmp.LIGGGHTS_ATTRITION else "--lammps"
            raise fail(f"{code} is needed: {engine.where}, or {flag}")
        binaries[code] = found
    words = ["attrition codes", *(cases or [])]
    if sweep is not None:
        words += [f"--sweep {sweep}", *(f"--vary {v}" for v in vary or [])]
        words += ["--zip"] if zip_axes else []
        words += [f"--seed {seed}"] if seed is not None else []
    info = rep.RunInfo(" ".join([*words, f"--out {out}"]), binaries)
    with progress_bar("codes", "runs", quiet, description_column()) as bar:
        engines_task = bar.add_task("engine runs", total=len(targets) * len(cmp.CODES))
        reference_task = bar.add_task("reference runs", total=None)

        def engine_done(name: str, code: str) -> None:
            bar.update(engines_task, advance=1, description=f"{code} {name}")

        def reference(done: int, total: int) -> None:
            bar.update(reference_task, completed=done, total=total)

        results = cmp.compare(
            targets, binaries, jobs=jobs, engines_done=engine_done, reference_progress=reference
        )
    if swept is None:
        written = rep.write_cases(results, out, info)
        tables = [t for c in results if c.complete for t in rep.case_tables(c)]
    else:
        written = rep.write_sweep(results, swept, out, info)
        tables = rep.sweep_tables(results, swept)
    if not quiet:
        for data in tables:
            table = Table(title=data.title, caption=data.caption)
            for k, col in enumerate(data.header):
                table.add_column(col, justify="left" if k < data.left else "right")
            for row in data.rows:
                table.add_row(*row)
            console.print(table)
    for c in results:
        if c.not_runnable is not None:
            console.print(Text.assemble(f"{c.name}: ", (c.not_runnable, "yellow")))
        elif c.error is not None:
            console.print(Text.assemble(verdict(False), f" {c.name}: {c.error}"), soft_wrap=True)
    done = [c for c in results if c.complete]
    mismatched = [c.name for c in done if not c.dialects_match]
    worst = max((c.worst_dialect_error() for c in done), default=0.0)
    above = f" above {cmp.DIALECT_TOLERANCE:g} in {', '.join(mismatched)}" if mismatched else ""
    console.print(
        Text.assemble(
            f"{len(done)} compared, {len(results) - len(done)} not; the reference's dialects "
            f"against the codes: largest difference {worst:.2g} of an outcome's scale",
            (above, "red"),
        ),
        soft_wrap=True,
    )
    for source in sorted({c.attrition_from[cmp.LAMMPS_ENGINE] for c in done}):
        console.print(f"LAMMPS' attrition: {source}", highlight=False, soft_wrap=True)
    console.print(f"wrote {', '.join(str(p) for p in written)}", highlight=False, soft_wrap=True)
    if mismatched or any(c.error is not None for c in results):
        raise typer.Exit(1)


@app.command("fuzz")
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
    import tempfile

    from harness.check.batch import CheckSetupError, choose_engine
    from harness.fuzz.run import run_fuzz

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
        error(err)
        raise typer.Exit(2) from None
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
            choice.engine.name,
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


@app.command("postprocess")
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
    from harness.engines.postprocess import (
        NotPostProcessable,
        RecordError,
        post_process,
        read_records,
        write_samples,
    )

    case = load_or_exit(case_file)
    try:
        wear = post_process(case, read_records(records, case))
    except (NotPostProcessable, RecordError) as err:
        error(err, soft_wrap=True)
        raise typer.Exit(2) from None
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
