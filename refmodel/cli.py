"""The ``attrition`` command line: run cases, list them, explain their pipeline, advise
on their time step, and cross-check them against LIGGGHTS."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, TypeVar

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, ProgressColumn, TextColumn, TimeRemainingColumn
from rich.table import Table

from .advisor import MAX_RAYLEIGH_FRACTION, MIN_STEPS_PER_CONTACT, Advice, advise
from .case import Case, CaseError, bundled_cases, load_case
from .integrate import Result, run_case
from .modes import DEFAULT, fixed_step_names
from .output import summary, write_outputs
from .pipeline import compile_pipeline

if TYPE_CHECKING:
    from harness.compare import CaseReport

    from .accuracy import Point, Runner, Sweep
    from .expect import CaseChecks

T = TypeVar("T")

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__)
console = Console()
err_console = Console(stderr=True)


def _progress(title: str, unit: str, quiet: bool, last: ProgressColumn) -> Progress:
    """A progress bar on stderr, gone when done: ``title``, the bar, done/total ``unit``."""
    return Progress(
        TextColumn(f"[bold]{title}"),
        BarColumn(),
        TextColumn(f"{{task.completed}}/{{task.total}} {unit}"),
        last,
        console=err_console,
        disable=quiet,
        transient=True,
    )


def _load(path: Path) -> Case:
    try:
        return load_case(path)
    except CaseError as err:
        err_console.print(f"[red]invalid case[/red]\n{err}", highlight=False)
        raise typer.Exit(2) from None


def _run_with_progress(case: Case, quiet: bool, mode: str = DEFAULT) -> Result:
    with _progress(case.name, "steps", quiet, TimeRemainingColumn()) as bar:
        task = bar.add_task("run", total=case.simulation.steps)
        return run_case(
            case, progress=lambda step, _total: bar.update(task, completed=step), mode=mode
        )


def _summary_table(result: Result) -> Table:
    """One row a per-particle quantity, one column a particle (the first few)."""
    data = summary(result)
    table = Table(
        title=f"{data['case']}: {data['steps']} steps of {data['timestep']:.3g} s "
        f"in {data['elapsed_s']:.2f} s"
    )
    shown = data["particles"][:8]
    table.add_column("quantity")
    for row in shown:
        table.add_column(f"particle {row['id']}", justify="right")

    def fmt(value: object) -> str:
        if isinstance(value, float):
            return f"{value:.6g}"
        if isinstance(value, list):
            return "(" + ", ".join(f"{v:.4g}" for v in value) + ")"
        if isinstance(value, dict):
            return ", ".join(f"{k}={v:.4g}" for k, v in value.items())
        return str(value)

    for key in shown[0]:
        if key != "id":
            table.add_row(key, *(fmt(row[key]) for row in shown))
    return table


@app.command("run")
def run_command(
    case_file: Annotated[Path, typer.Argument(help="a case file (TOML)")],
    out: Annotated[Path, typer.Option(help="output folder")] = Path("out"),
    explain: Annotated[bool, typer.Option(help="print the stages and why, then stop")] = False,
    quiet: Annotated[bool, typer.Option(help="no progress bar")] = False,
    integrator: Annotated[
        str, typer.Option(help="standard (LIGGGHTS 3.8's step) or synchronised (docs/model.md)")
    ] = DEFAULT,
) -> None:
    """Run one case; write summary.json, timeseries.csv and attrition.png into OUT."""
    if integrator not in fixed_step_names():
        err_console.print(
            f"[red]error:[/red] --integrator must be one of {', '.join(fixed_step_names())}, not "
            f"{integrator!r}", highlight=False,
        )  # fmt: skip
        raise typer.Exit(2)
    case = _load(case_file)
    if explain:
        console.print(compile_pipeline(case).explain(), highlight=False)
        return
    _warn_timestep(advise(case))
    result = _run_with_progress(case, quiet, integrator)
    files = write_outputs(result, out)
    console.print(_summary_table(result))
    console.print(f"wrote {', '.join(str(f) for f in files.values())}", highlight=False)


def _warn_timestep(advice: Advice) -> None:
    """The advisor's warnings on stderr; a warning, never an error."""
    for line in advice.warnings:
        err_console.print(f"[yellow]warning:[/yellow] {line}", highlight=False, soft_wrap=True)
    if advice.suggested_timestep is not None:
        err_console.print(
            f"[yellow]warning:[/yellow] suggested simulation.timestep = "
            f"{advice.suggested_timestep:.3g} s (attrition advise shows why)",
            highlight=False, soft_wrap=True,
        )  # fmt: skip


def _advice_table(advice: Advice) -> Table:
    """The Rayleigh time of each particle type and the steps of each contact kind."""
    sp = advice.speeds
    table = Table(
        title=f"{advice.case}: timestep {advice.timestep:.3g} s",
        caption=f"speeds: pairs {sp.pairs:.3g}, walls {sp.walls:.3g}, shear +{sp.wall_shear:.3g}, "
        f"gravity +{sp.gravity:.3g} m/s; warnings below {MIN_STEPS_PER_CONTACT} steps a "
        f"contact or above {MAX_RAYLEIGH_FRACTION:.0%} of a Rayleigh time",
    )
    for col in ("time", "of", "speed m/s", "s", "steps"):
        table.add_column(col, justify="left" if col in ("time", "of") else "right")
    for t in advice.types:
        table.add_row("Rayleigh", f"type {t.type}", "", f"{t.rayleigh_time:.3g}",
                      f"{t.rayleigh_time / advice.timestep:.3g}")  # fmt: skip
    for c in advice.contacts:
        tc = "n/a" if c.contact_time is None else f"{c.contact_time:.3g}"
        steps = "n/a" if c.steps is None else f"{c.steps:.0f}"
        table.add_row("contact", c.label, f"{c.speed:.3g}", tc, steps)
    return table


@app.command("advise")
def advise_command(
    case_file: Annotated[Path, typer.Argument(help="a case file (TOML)")],
) -> None:
    """Print the time-step advice for one case: Rayleigh times, estimated approach
    speeds, contact times and steps per contact, and a suggested timestep if needed."""
    advice = advise(_load(case_file))
    console.print(_advice_table(advice))
    for line in advice.warnings:
        console.print(f"[yellow]warning:[/yellow] {line}", highlight=False, soft_wrap=True)
    if advice.suggested_timestep is not None:
        console.print(f"suggested simulation.timestep = {advice.suggested_timestep:.3g} s",
                      highlight=False)  # fmt: skip
    else:
        console.print("the timestep is fine", highlight=False)


@app.command("run-all")
def run_all_command(
    out: Annotated[Path, typer.Option(help="output folder; one subfolder a case")] = Path("out"),
    quiet: Annotated[bool, typer.Option(help="no progress bar")] = False,
) -> None:
    """Run every bundled case into OUT/<case>/."""
    cases = [_load(p) for p in bundled_cases()]
    table = Table(title=f"{len(cases)} bundled cases")
    for col in ("case", "steps", "particles", "max attrition", "seconds"):
        table.add_column(col, justify="right" if col != "case" else "left")
    for case in cases:
        result = _run_with_progress(case, quiet)
        write_outputs(result, out / case.name)
        table.add_row(
            case.name,
            str(result.scene.steps),
            str(result.scene.particles.n),
            f"{result.attrition.max():.4g}",
            f"{result.elapsed_s:.2f}",
        )
    console.print(table)
    console.print(f"outputs in {out}/<case>/", highlight=False)


@app.command("cases")
def cases_command() -> None:
    """List the bundled cases with their descriptions."""
    table = Table(title="bundled cases")
    table.add_column("case")
    table.add_column("description")
    for path in bundled_cases():
        case = _load(path)
        table.add_row(case.name, case.description)
    console.print(table)


def _check_table(report: CaseReport) -> Table:
    """One row a compared quantity of one case."""
    status = "[green]pass[/green]" if report.passed else "[red]FAIL[/red]"
    notes = [f"{report.engine}", f"{report.bodies} bodies", f"{report.steps} steps",
             f"LIGGGHTS {report.liggghts_s:.2f} s, reference {report.reference_s:.2f} s"]
    if report.shortened_to is not None:
        notes.append(f"shortened to its first {report.shortened_to} steps")
    if report.mechanics_only is not None:
        notes.append(f"mechanics only ({report.mechanics_only})")
    table = Table(title=f"{report.case}: {status}", caption=", ".join(notes))
    for col in ("quantity", "max abs error", "max rel error", "tolerance", "worst step", ""):
        table.add_column(
            col, justify="left" if col in ("quantity", "") else "right", no_wrap=col == "quantity"
        )
    for q in report.quantities:
        table.add_row(
            q.name, f"{q.max_abs:.3g}", f"{q.max_rel:.3g}", f"{q.tolerance:.3g}",
            str(q.worst_step), "pass" if q.passed else "[red]FAIL[/red]",
        )  # fmt: skip
    if report.error is not None:
        table.add_row("[red]error[/red]", report.error, "", "", "", "[red]FAIL[/red]")
        for line in report.log_lines:
            table.add_row("", line, "", "", "", "")
    return table


def _timing_table(reports: list[CaseReport]) -> Table:
    """Wall time of each case's LIGGGHTS run and reference run, with totals."""
    from harness.report import timing_totals

    def ratio(lig: float, ref: float) -> str:
        return f"{lig / ref:.3g}" if ref > 0 else "n/a"

    table = Table(title="wall time (s)")
    for col in ("case", "bodies", "steps", "LIGGGHTS s", "reference s", "ratio"):
        table.add_column(col, justify="left" if col == "case" else "right")
    for r in reports:
        table.add_row(
            r.case, str(r.bodies), str(r.steps), f"{r.liggghts_s:.2f}", f"{r.reference_s:.2f}",
            ratio(r.liggghts_s, r.reference_s),
        )  # fmt: skip
    t = timing_totals(reports)
    lig, ref = float(t["liggghts_s"] or 0.0), float(t["reference_s"] or 0.0)
    table.add_row("total", "", "", f"{lig:.2f}", f"{ref:.2f}", ratio(lig, ref), style="bold")
    return table


@app.command("check")
def check_command(
    cases: Annotated[
        list[Path] | None, typer.Argument(help="case files (TOML); default: all bundled")
    ] = None,
    engine: Annotated[
        str, typer.Option(help="liggghts-attrition (the add-on) or liggghts (stock: mechanics)")
    ] = "liggghts-attrition",
    liggghts: Annotated[str | None, typer.Option(help="the LIGGGHTS binary to use")] = None,
    np: Annotated[int, typer.Option("--np", help="MPI ranks a LIGGGHTS run (mpirun)")] = 1,
    jobs: Annotated[int, typer.Option(help="cases checked in parallel (processes)")] = 2,
    shard: Annotated[
        str | None, typer.Option(help="K/N: every N-th case starting with the K-th")
    ] = None,
    report: Annotated[
        Path | None, typer.Option(help="folder for report.json, report.md, junit.xml, PNGs")
    ] = None,
    quiet: Annotated[bool, typer.Option(help="no progress bar, no tables")] = False,
) -> None:
    """Run cases in LIGGGHTS and in the reference and compare them sample by sample;
    exit status 1 if a case fails, 2 for bad arguments."""
    import shutil

    from harness.batch import CheckSetupError, choose_engine, parse_shard, run_checks
    from harness.batch import shard as take_shard
    from harness.report import write_report

    try:
        if np < 1 or jobs < 1:
            raise CheckSetupError("--np and --jobs must be at least 1")
        if np > 1 and shutil.which("mpirun") is None:
            raise CheckSetupError("--np > 1 needs mpirun (openmpi-bin)")
        k, n = parse_shard(shard) if shard is not None else (1, 1)
        choice = choose_engine(engine, liggghts)
    except CheckSetupError as err:
        err_console.print(f"[red]error:[/red] {err}", highlight=False)
        raise typer.Exit(2) from None
    if choice.note is not None:
        err_console.print(f"[yellow]note:[/yellow] {choice.note}", highlight=False)
    loaded = [_load(p) for p in (cases or bundled_cases())]
    unique = list({c.name: c for c in loaded}.values())
    selected = take_shard(unique, k, n)
    workroot = report / "runs" if report is not None else None
    with _progress("check", "cases", quiet, TextColumn("{task.description}")) as bar:
        task = bar.add_task("", total=len(selected))

        def done(r: CaseReport) -> None:
            bar.update(task, advance=1, description=f"{r.case} {'ok' if r.passed else 'FAILED'}")

        reports = run_checks(selected, choice, np=np, jobs=jobs, workroot=workroot, done=done)
    if not quiet:
        for r in reports:
            console.print(_check_table(r))
    failed = [r for r in reports if not r.passed]
    if not quiet and reports:
        console.print(_timing_table(reports))
    for r in failed:
        console.print(f"[red]FAIL[/red] {r.case}: {r.failure_message()}", highlight=False)
    console.print(
        f"{len(reports) - len(failed)} of {len(reports)} cases pass ({choice.engine}, "
        f"{choice.binary})",
        highlight=False,
    )
    if report is not None:
        write_report(reports, report)
        console.print(f"report in {report}/ (report.md, report.json, junit.xml, <case>.png)",
                      highlight=False)  # fmt: skip
    if failed:
        raise typer.Exit(1)


def _with_steps(title: str, quiet: bool, work: Callable[[Callable[[int, int], None]], T]) -> T:
    """``work(tick)`` under a progress bar of steps that ``tick(step, steps)`` moves."""
    with _progress(title, "steps", quiet, TimeRemainingColumn()) as bar:
        task = bar.add_task("run")
        return work(lambda step, steps: bar.update(task, completed=step, total=steps))


def _expect_table(checks: CaseChecks) -> Table:
    """One row an entry of one case's ``[[expect]]`` (and one more where the converged
    mode is held to it too)."""
    status = "[green]pass[/green]" if checks.passed else "[red]FAIL[/red]"
    table = Table(title=f"{checks.case}: {status}")
    for col in ("quantity", "p", "source", "expected", "got", "error", "allowed", ""):
        left = col in ("quantity", "source", "")
        table.add_column(col, justify="left" if left else "right", no_wrap=col != "")
    for c in checks.checks:
        e = c.entry
        source = e.source if c.path == "run" else "  (converged mode)"
        table.add_row(
            e.quantity, "" if e.particle is None else str(e.particle), source,
            f"{c.reference:.7g}", f"{c.got:.7g}", f"{c.error:.2g}", f"{c.allowed:.2g}",
            "pass" if c.passed else f"[red]FAIL[/red] {c.problem or ''}",
        )  # fmt: skip
    return table


@app.command("expect")
def expect_command(
    cases: Annotated[
        list[Path] | None, typer.Argument(help="case files (TOML); default: all bundled")
    ] = None,
    update: Annotated[
        bool, typer.Option(help="rewrite the cases' regression values from a fresh run")
    ] = False,
    quiet: Annotated[bool, typer.Option(help="no progress bar, no tables")] = False,
) -> None:
    """Check the expected values ([[expect]]) of cases against their runs; exit status 1
    if one misses, 2 for a bad case. With --update: rewrite the regression values of
    the cases named, in place (no other value and no other byte of the file changes)."""
    from .expect import UpdateError, check_case, run_for, update_file

    if update:
        if not cases:
            err_console.print("[red]error:[/red] --update needs the case files to rewrite",
                              highlight=False)  # fmt: skip
            raise typer.Exit(2)
        for path in cases:
            _load(path)
            try:
                done = _with_steps(path.stem, quiet, partial(update_file, path))
            except UpdateError as err:
                err_console.print(f"[red]error:[/red] {err}", highlight=False)
                raise typer.Exit(2) from None
            for u in done:
                console.print(f"{path}: expect[{u.index}] {u.entry.quantity}: {u.old!r} -> "
                              f"{u.new!r}", highlight=False)  # fmt: skip
            console.print(f"{path}: {len(done)} regression value(s) rewritten", highlight=False)
        return
    loaded = [_load(p) for p in (cases or bundled_cases())]
    missed = entries = 0
    for case in loaded:
        result = _with_steps(case.name, quiet, partial(run_for, case))
        checks = check_case(case, result)
        if checks.checks and not quiet:
            console.print(_expect_table(checks))
        entries += len(checks.checks)
        missed += sum(not c.passed for c in checks.checks)
    console.print(f"{entries - missed} of {entries} checks hold in {len(loaded)} case(s)",
                  highlight=False)  # fmt: skip
    if missed:
        raise typer.Exit(1)


def _accuracy_table(result: Sweep) -> Table:
    from .accuracy import NAMES

    table = Table(title=f"{result.case}: observed order of convergence")
    table.add_column("engine / mode")
    for q in NAMES:
        table.add_column(q, justify="right")
    for (engine, mode), orders in result.orders().items():
        cells = ("n/a" if math.isnan(o) else f"{o:.2f}" for o in orders.values())
        table.add_row(f"{engine} / {mode}", *cells)
    return table


@app.command("accuracy")
def accuracy_command(
    case_file: Annotated[
        Path | None, typer.Argument(help="a case file (TOML) of one or two particles")
    ] = None,
    all_cases: Annotated[
        bool, typer.Option("--all", help="every bundled two-body case, and a summary")
    ] = False,
    engine: Annotated[str, typer.Option(help="ref, liggghts (the add-on) or both")] = "ref",
    dts: Annotated[
        str | None,
        typer.Option(help="time steps in s, comma-separated; default: 8 log-spaced from "
                     "t_c/10 to t_c/3000 of the first contact"),
    ] = None,
    modes: Annotated[
        str, typer.Option(help="integration modes of the reference, comma-separated")
    ] = ",".join(fixed_step_names()),
    out: Annotated[Path, typer.Option(help="output folder")] = Path("out/accuracy"),
    liggghts: Annotated[str | None, typer.Option(help="the add-on binary to use")] = None,
    quiet: Annotated[bool, typer.Option(help="no progress bar")] = False,
) -> None:
    """Sweep the time step (and the integration mode) of a two-body case against its
    converged solution; write accuracy.md, accuracy.csv and accuracy.png into OUT.
    With --all: every bundled two-body case into OUT/<case>/, and summary.md,
    summary.csv and frontier.png into OUT."""
    from . import accuracy
    from .accuracy_report import case_timesteps

    def fail(message: str) -> typer.Exit:
        err_console.print(f"[red]error:[/red] {message}", highlight=False)
        return typer.Exit(2)

    engines = {"ref": ["ref"], "liggghts": ["liggghts"], "both": ["ref", "liggghts"]}.get(engine)
    if engines is None:
        raise fail(f"--engine must be ref, liggghts or both, not {engine!r}")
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
    runners: dict[str, accuracy.Runner] = {}
    if "liggghts" in engines:
        from harness.accuracy import addon_runner
        from harness.engine import find_addon

        binary = find_addon(liggghts)
        if binary is None:
            raise fail("--engine liggghts needs the add-on (build/addon/liggghts-attrition, "
                       "make setup) or --liggghts")  # fmt: skip
        runners["liggghts"] = addon_runner(binary)
    if case_file is None:
        _accuracy_all(engines, mode_list, runners, dt_list, out, quiet)
        return
    case = _load(case_file)
    try:
        # the first impact's Hertz time, or the advisor's for bodies resting in contact
        steps = dt_list if dt_list is not None else case_timesteps(case)[0]
    except ValueError as err:
        raise fail(str(err).replace("(dts)", "(--dts)")) from None
    if not accuracy.two_body(case):
        raise fail(f"the sweep needs a case of one or two particles, not {len(case.bodies)}")
    per_engine = {"ref": len(mode_list), "liggghts": 1}
    total = len(steps) * sum(per_engine[e] for e in engines)
    with _progress(f"accuracy {case.name}", "runs", quiet, TextColumn("{task.description}")) as bar:
        task = bar.add_task("converged solution", total=total)

        def done(p: accuracy.Point) -> None:
            bar.update(task, advance=1, description=f"{p.engine}/{p.mode} {p.steps} steps")

        try:
            result = accuracy.sweep(case, steps, mode_list, engines, runners, done=done)
        except ValueError as err:  # includes a setting the add-on does not implement
            raise fail(str(err)) from None
        except RuntimeError as err:  # harness.engine.LiggghtsError: a failed LIGGGHTS run
            err_console.print(f"[red]LIGGGHTS failed:[/red] {err}", highlight=False)
            raise typer.Exit(1) from None
    files = accuracy.write_outputs(result, out)
    if not quiet:
        console.print(_accuracy_table(result))
    console.print(f"wrote {', '.join(str(f) for f in files.values())}", highlight=False)


def _accuracy_all(engines: list[str], modes: list[str], runners: dict[str, Runner],
                  dts: list[float] | None, out: Path, quiet: bool) -> None:  # fmt: skip
    """``accuracy --all``: sweep every bundled case that is a two-body scene; a line of
    progress a run (readable in a log file too)."""
    from . import accuracy_report as rep

    loaded = [_load(p) for p in bundled_cases()]
    cases = [c for c in loaded if rep.two_body(c)]
    lines = sum(len(modes) if e == "ref" else 1 for e in engines)
    summaries = []
    started = time.perf_counter()
    for k, case in enumerate(cases, 1):
        head = f"[{k}/{len(cases)}] {case.name}"

        def done(p: Point, head: str = head) -> None:
            if not quiet:
                err_console.print(f"{head}: {p.engine}/{p.mode} {p.steps} steps, "
                                  f"{p.wall_s:.2f} s ({time.perf_counter() - started:.0f} s "
                                  "in all)", highlight=False, soft_wrap=True)  # fmt: skip

        try:
            s = rep.report_case(case, engines, modes, runners, dts, done=done)
        except ValueError as err:  # e.g. a setting the add-on does not implement
            s = rep.CaseSummary(case.name, f"sweep failed: {err}")
        except RuntimeError as err:  # harness.engine.LiggghtsError
            s = rep.CaseSummary(case.name, f"LIGGGHTS failed: {err}")
        if not quiet:
            note = f"refused: {s.refused}" if s.refused else f"{lines} lines, target {s.target()}"
            err_console.print(f"{head}: {note}", highlight=False, soft_wrap=True)
        summaries.append(s)
    files = rep.write_report(summaries, out)
    skipped = [c.name for c in loaded if not rep.two_body(c)]
    console.print(f"not two-body scenes, left out: {', '.join(skipped)}", highlight=False)
    console.print(f"wrote {', '.join(str(f) for f in files.values())} and {out}/<case>/",
                  highlight=False)  # fmt: skip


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
    import signal

    import uvicorn

    from service.app import create_app
    from service.settings import Settings

    try:
        settings = Settings.from_env()
    except ValueError as err:
        err_console.print(f"[red]error:[/red] {err}", highlight=False)
        raise typer.Exit(2) from None

    def stop(_signum: int, _frame: object) -> None:
        raise SystemExit(0)

    # uvicorn shuts down gracefully on SIGTERM and then re-raises it under the handler
    # it found: the default one would end a clean stop with 143 (killed) instead of 0
    signal.signal(signal.SIGTERM, stop)
    uvicorn.run(create_app(settings), host=host or settings.host, port=port or settings.port)


def main() -> None:
    """Entry point of the ``attrition`` console script."""
    app()
