"""The ``attrition`` command line: run cases, list them, explain their pipeline."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from .case import Case, CaseError, load_case
from .integrate import Result, run
from .output import summary, write_outputs
from .pipeline import compile_pipeline
from .scene import build_scene

CASES_DIR = Path(__file__).resolve().parent.parent / "cases"

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__)
console = Console()
err_console = Console(stderr=True)


def bundled_cases() -> list[Path]:
    """The case files shipped in ``cases/``, sorted by name."""
    return sorted(CASES_DIR.glob("*.toml"))


def _load(path: Path) -> Case:
    try:
        return load_case(path)
    except CaseError as err:
        err_console.print(f"[red]invalid case[/red]\n{err}", highlight=False)
        raise typer.Exit(2) from None


def _run_with_progress(case: Case, quiet: bool) -> Result:
    scene = build_scene(case)
    with Progress(
        TextColumn(f"[bold]{case.name}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} steps"),
        TimeRemainingColumn(),
        console=err_console,
        disable=quiet,
        transient=True,
    ) as bar:
        task = bar.add_task("run", total=scene.steps)
        return run(scene, progress=lambda step, _total: bar.update(task, completed=step))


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
) -> None:
    """Run one case; write summary.json, timeseries.csv and attrition.png into OUT."""
    case = _load(case_file)
    if explain:
        console.print(compile_pipeline(case).explain(), highlight=False)
        return
    result = _run_with_progress(case, quiet)
    files = write_outputs(result, out)
    console.print(_summary_table(result))
    console.print(f"wrote {', '.join(str(f) for f in files.values())}", highlight=False)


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


def main() -> None:
    """Entry point of the ``attrition`` console script."""
    app()
