"""The reference model's commands of ``attrition``: run, advise, run-all, cases, expect
and sweep (attrition/cli.py joins them with the other packages' commands; what they
share is refmodel/console.py)."""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.progress import TimeRemainingColumn
from rich.table import Table
from rich.text import Text

from refmodel.case.errors import CaseError
from refmodel.case.files import bundled_cases
from refmodel.case.model import Case
from refmodel.case.pipeline import compile_pipeline
from refmodel.console import (
    Commands,
    HelpGroup,
    console,
    fail,
    load_or_exit,
    print_expectations,
    progress_bar,
    table_title,
    verdict,
    warning,
    with_steps,
)
from refmodel.integrate.contract import FixedStepMode
from refmodel.integrate.modes import DEFAULT, STANDARD, fixed_step_mode
from refmodel.integrate.output import summary, write_outputs
from refmodel.integrate.results import Result
from refmodel.study.advisor import MAX_RAYLEIGH_FRACTION, MIN_STEPS_PER_CONTACT, Advice, advise
from refmodel.study.expect import CaseChecks, UpdateError, check_case, run_for, update_file
from refmodel.study.runs import run_advised
from refmodel.study.sweep.chunks import parse_shard, shard_range
from refmodel.study.sweep.errors import SweepError
from refmodel.study.sweep.files import sweep_from_arguments
from refmodel.study.sweep.folder import SweepOutputError
from refmodel.study.sweep.merge import merge
from refmodel.study.sweep.run import run_sweep

app = Commands()


def _run_with_progress(
    case: Case, quiet: bool, mode: FixedStepMode = STANDARD, advice: Advice | None = None
) -> Result:
    """The case's run with its advice's warnings (refmodel.study.runs); a run that cannot
    be physics (refmodel.integrate.run_warnings.UnresolvedRun) is exit status 2, with
    nothing written."""
    try:
        return with_steps(
            case.name,
            quiet,
            lambda tick: run_advised(case, advice, progress=tick, mode=mode),
        )
    except CaseError as err:
        raise fail(f"refused: {err}", soft_wrap=True) from None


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
    try:
        mode = fixed_step_mode(integrator)
    except ValueError as err:
        raise fail(f"--integrator: {err}") from None
    case = load_or_exit(case_file)
    if explain:
        console.print(compile_pipeline(case).explain(), highlight=False)
        return
    advice = advise(case)
    _warn_timestep(advice)
    result = _run_with_progress(case, quiet, mode, advice)
    files = write_outputs(result, out)
    console.print(_summary_table(result))
    console.print(f"wrote {', '.join(str(f) for f in files.values())}", highlight=False)


def _warn_timestep(advice: Advice) -> None:
    """The advisor's warnings on stderr; a warning, never an error."""
    for w in advice.warnings:
        warning(w.message)
    if advice.suggested_timestep is not None:
        warning(
            f"suggested simulation.timestep = {advice.suggested_timestep:.3g} s "
            "(attrition advise shows why)"
        )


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
        table.add_row(
            "Rayleigh",
            f"type {t.type}",
            "",
            f"{t.rayleigh_time:.3g}",
            f"{t.rayleigh_time / advice.timestep:.3g}",
        )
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
    for w in advice.warnings:
        warning(w.message, to=console)
    if advice.suggested_timestep is not None:
        console.print(
            f"suggested simulation.timestep = {advice.suggested_timestep:.3g} s", highlight=False
        )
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


def _expect_table(checks: CaseChecks) -> Table:
    """One row an entry of one case's ``[[expect]]`` (and one more where the converged
    mode is held to it too)."""
    table = Table(title=table_title(f"{checks.case}: ", verdict(checks.passed)))
    for col in ("quantity", "p", "source", "expected", "got", "error", "allowed", ""):
        left = col in ("quantity", "source", "")
        table.add_column(col, justify="left" if left else "right", no_wrap=col != "")
    for c in checks.checks:
        e = c.entry
        source = e.source if c.path == "run" else "  (converged mode)"
        table.add_row(
            e.quantity,
            "" if e.particle is None else str(e.particle),
            source,
            f"{c.reference:.7g}",
            f"{c.got:.7g}",
            f"{c.error:.2g}",
            f"{c.allowed:.2g}",
            "pass" if c.passed else Text.assemble(verdict(False), f" {c.problem or ''}"),
        )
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

    if update:
        if not cases:
            raise fail("--update needs the case files to rewrite")
        for path in cases:
            load_or_exit(path)
            try:
                done = with_steps(path.stem, quiet, partial(update_file, path))
            except UpdateError as err:
                raise fail(err) from None
            for u in done:
                console.print(
                    f"{path}: expect[{u.index}] {u.entry.quantity}: {u.old!r} -> {u.new!r}",
                    highlight=False,
                )
            console.print(f"{path}: {len(done)} regression value(s) rewritten", highlight=False)
        return
    loaded = [load_or_exit(p) for p in (cases or bundled_cases())]
    missed = entries = 0
    for case in loaded:
        try:
            result = with_steps(case.name, quiet, partial(run_for, case))
        except CaseError as err:  # a run that cannot be physics
            raise fail(f"refused: {err}", soft_wrap=True) from None
        checks = check_case(case, result)
        if checks.checks and not quiet:
            console.print(_expect_table(checks))
        entries += len(checks.checks)
        missed += sum(not c.passed for c in checks.checks)
    console.print(
        f"{entries - missed} of {entries} checks hold in {len(loaded)} case(s)", highlight=False
    )
    if missed:
        raise typer.Exit(1)


# -- sweeps (docs/sweeps.md) -----------------------------------------------------------


class _RunByDefault(HelpGroup):
    """``attrition sweep TARGET ...`` is ``attrition sweep run TARGET ...``: an
    argument that names no subcommand (merge, run) starts a run."""

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:  # a click Context
        if args and args[0] not in self.commands and args[0] not in ctx.help_option_names:
            args = ["run", *args]
        return super().parse_args(ctx, args)


sweep_app = Commands(
    cls=_RunByDefault,
    no_args_is_help=True,
    help="Sweep a case over axes (docs/sweeps.md). `attrition sweep CASE|SWEEPFILE ...` "
    "runs one (the same as `attrition sweep run ...`); `attrition sweep merge DIR...` "
    "joins the shards of one.",
)
app.add_typer(sweep_app, name="sweep")


@sweep_app.command("run")
def sweep_run_command(
    target: Annotated[
        str,
        typer.Argument(
            help="a case (file or bundled name) with --vary, or a sweep file "
            "(cases/sweeps/*.toml, or a bundled sweep's name)"
        ),
    ],
    vary: Annotated[
        list[str] | None,
        typer.Option(
            help="an axis PATH=VALUES: 1,2,5 or linspace|logspace|uniform|loguniform:A:B:N, "
            "e.g. impact.angle=linspace:0:85:18 (repeat for more axes)"
        ),
    ] = None,
    zip_axes: Annotated[
        bool, typer.Option("--zip", help="zip the axes (equal lengths) instead of a product")
    ] = False,
    seed: Annotated[
        int | None, typer.Option(help="seed of the random axes (default: drawn and printed)")
    ] = None,
    mode: Annotated[str, typer.Option(help="standard or synchronised (docs/model.md)")] = DEFAULT,
    out: Annotated[
        Path | None,
        typer.Option(help="output folder; default out/sweeps/<name> (/shard_K_of_N)"),
    ] = None,
    shard: Annotated[
        str | None, typer.Option(help="K/N: run only the K-th of N contiguous blocks")
    ] = None,
    quiet: Annotated[bool, typer.Option(help="no progress bar")] = False,
) -> None:
    """Run a sweep with the reference engine; write sweep.csv, sweep.json and plots
    into OUT. Every member is built and validated before any runs. Exit status 2 for
    bad arguments, an invalid axis or member."""

    try:
        stepping = fixed_step_mode(mode)
        sweep = sweep_from_arguments(target, vary or [], zip_axes, seed)
        k, n = parse_shard(shard) if shard is not None else (1, 1)
        if shard is not None and sweep.seed_drawn:
            raise SweepError(
                "--shard with random axes needs --seed (or seed in the sweep file): every "
                "shard must draw the same values"
            )
    except (SweepError, CaseError, ValueError) as err:
        raise fail(err, soft_wrap=True) from None
    start, stop = shard_range(sweep.total, k, n)
    if out is None:
        out = Path("out") / "sweeps" / sweep.name
        if shard is not None:
            out = out / f"shard_{k}_of_{n}"
    part = f", shard {k}/{n}: members {start}..{stop - 1}" if shard is not None else ""
    drawn = f" (drawn: --seed {sweep.seed} repeats it)" if sweep.seed_drawn else ""
    seeded = f", seed {sweep.seed}{drawn}" if sweep.seed is not None else ""
    console.print(
        f"sweep {sweep.name}: {sweep.total} members ({sweep.combine} of "
        f"{', '.join(f'{a.path} ({len(a)})' for a in sweep.axes)}){part}, mode {mode}{seeded}",
        highlight=False,
        soft_wrap=True,
    )
    with progress_bar("checking", "members", quiet, TimeRemainingColumn()) as bar:
        task = bar.add_task("check", total=stop - start)
        try:
            sweep.validate(start, stop, lambda done: bar.update(task, completed=done))
        except SweepError as err:
            raise fail(err, soft_wrap=True) from None
    with progress_bar(sweep.name, "members", quiet, TimeRemainingColumn()) as bar:
        task = bar.add_task("run", total=stop - start)
        try:
            meta = run_sweep(
                sweep,
                out,
                stepping,
                start,
                stop,
                shard,
                lambda done: bar.update(task, completed=done),
            )
        except CaseError as err:  # a member that cannot be physics: nothing written
            raise fail(f"refused: {err}", soft_wrap=True) from None
    console.print(
        f"{stop - start} members in {meta['elapsed_s']:.2f} s; wrote {out}/sweep.csv, "
        f"sweep.json{''.join(', ' + p for p in meta['plots'])}",
        highlight=False,
        soft_wrap=True,
    )
    failed = print_expectations(meta["expect"])
    if failed:
        raise typer.Exit(1)


@sweep_app.command("merge")
def sweep_merge_command(
    folders: Annotated[list[Path], typer.Argument(help="the folders of the shards")],
    out: Annotated[
        Path | None, typer.Option(help="output folder; default out/sweeps/<name>")
    ] = None,
) -> None:
    """Join the shards of one sweep (attrition sweep --shard K/N) into OUT: checks that
    they are the same sweep and hold every member once; writes the merged sweep.csv,
    sweep.json and plots. Exit status 2 naming the folder and the reason otherwise."""

    try:
        where, meta = merge(folders, out)
    except SweepOutputError as err:
        raise fail(err, soft_wrap=True) from None
    console.print(
        f"merged {len(folders)} shard(s), {meta['members']['total']} members, into {where}",
        highlight=False,
    )
