"""The reference model's commands of ``attrition`` (run, advise, run-all, cases), and
the console helpers the other packages' commands share (attrition/cli.py joins them)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, ProgressColumn, TextColumn, TimeRemainingColumn
from rich.table import Table

from .advisor import MAX_RAYLEIGH_FRACTION, MIN_STEPS_PER_CONTACT, Advice, advise
from .case import Case, CaseError, bundled_cases, load_case
from .integrate import MODES, Result, run_case
from .output import summary, write_outputs
from .pipeline import compile_pipeline

app = typer.Typer()
console = Console()
err_console = Console(stderr=True)


def progress_bar(title: str, unit: str, quiet: bool, last: ProgressColumn) -> Progress:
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


def load_or_exit(path: Path) -> Case:
    """The case in ``path``; if it is invalid, its errors on stderr and exit status 2."""
    try:
        return load_case(path)
    except CaseError as err:
        err_console.print(f"[red]invalid case[/red]\n{err}", highlight=False)
        raise typer.Exit(2) from None


def _run_with_progress(case: Case, quiet: bool, mode: str = "liggghts") -> Result:
    with progress_bar(case.name, "steps", quiet, TimeRemainingColumn()) as bar:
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
        str, typer.Option(help="liggghts (as LIGGGHTS 3.8) or synchronised (docs/model.md)")
    ] = "liggghts",
) -> None:
    """Run one case; write summary.json, timeseries.csv and attrition.png into OUT."""
    if integrator not in MODES:
        err_console.print(
            f"[red]error:[/red] --integrator must be one of {', '.join(MODES)}, not "
            f"{integrator!r}", highlight=False,
        )  # fmt: skip
        raise typer.Exit(2)
    case = load_or_exit(case_file)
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
    advice = advise(load_or_exit(case_file))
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
    cases = [load_or_exit(p) for p in bundled_cases()]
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
        case = load_or_exit(path)
        table.add_row(case.name, case.description)
    console.print(table)
