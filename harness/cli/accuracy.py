"""``attrition accuracy``: the time-step sweep of a two-body case against its converged
solution, in any engine (or, with --all, of every bundled two-body case)."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table
from rich.text import Text

from harness.check.accuracy import liggghts_runner, sweep_not_runnable
from harness.engines.liggghts.engine import LIGGGHTS_ATTRITION
from harness.engines.protocol import UnknownEngine
from harness.engines.registry import ENGINES, LIGGGHTS_ENGINES
from harness.engines.registry import engine as engine_called
from refmodel.case.files import bundled_cases
from refmodel.case.model import Case
from refmodel.console import (
    console,
    description_column,
    err_console,
    error,
    fail,
    load_or_exit,
    progress_bar,
)
from refmodel.identity import REFERENCE
from refmodel.integrate.modes import fixed_step_names
from refmodel.study import accuracy
from refmodel.study import accuracy_report as rep
from refmodel.study.accuracy import NAMES, Point, Runner, Sweep
from refmodel.study.accuracy_report import case_timesteps

#: ``accuracy --engine`` names of earlier versions, refused with what to write now
OLD_ENGINE_NAMES = {
    "ref": REFERENCE,
    "both": f"{REFERENCE},{LIGGGHTS_ATTRITION}",
}


def _accuracy_table(result: Sweep) -> Table:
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

        def done(p: Point) -> None:
            bar.update(task, advance=1, description=f"{p.engine}/{p.mode} {p.steps} steps")

        try:
            result = accuracy.sweep(case, steps, mode_list, usable, runners, done=done)
        except ValueError as err:
            raise fail(str(err)) from None
        # harness.engines.liggghts.engine.LiggghtsError: a failed LIGGGHTS run
        except RuntimeError as err:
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
            except RuntimeError as err:  # harness.engines.liggghts.engine.LiggghtsError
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
