"""Finding and running a LIGGGHTS binary; the error of a failed production run."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from harness.dumps import Frame, read_dump_custom
from harness.script import ScriptOptions, write_data, write_script
from refmodel.case.files import with_changes
from refmodel.case.model import Case


class EngineError(RuntimeError):
    """A production engine's run that failed. The first line of the message says how;
    the lines after it are the relevant lines of the engine's log."""


def in_dialect(case: Case, dialect: str) -> Case:
    """``case`` in the reference's ``dialect`` of the contact model (``contact.dialect``),
    whatever dialect the case names: an engine is compared in the dialect it speaks."""
    if case.contact.dialect == dialect:
        return case
    return with_changes(case, contact={"dialect": dialect})


class LiggghtsError(EngineError):
    """A LIGGGHTS run that failed: non-zero exit, an ERROR line, or a time-out."""


ADDON_BUILT = Path(__file__).resolve().parent.parent / "build" / "addon" / "liggghts-attrition"


def which_first(*candidates: str | None) -> str | None:
    """The path of the first candidate given that names an executable."""
    for candidate in candidates:
        if candidate:
            found = shutil.which(candidate)
            if found:
                return found
    return None


def mpi_launcher(ranks: int, mpirun: str = "mpirun") -> list[str] | None:
    """The launcher of a run on ``ranks`` MPI ranks (None for one: no mpirun): as root
    (CI's containers), and oversubscribed where there are more ranks than cores (Open
    MPI refuses that otherwise)."""
    if ranks <= 1:
        return None
    over = ["--oversubscribe"] if ranks > (os.cpu_count() or 1) else []
    return [mpirun, "--allow-run-as-root", *over, "-np", str(ranks)]


def find_addon(explicit: str | None = None) -> str | None:
    """The add-on launcher: ``explicit``, ``$LIGGGHTS_ATTRITION``, or the one
    ``make setup`` builds (build/addon/liggghts-attrition)."""
    return which_first(explicit, os.environ.get("LIGGGHTS_ATTRITION"), str(ADDON_BUILT))


def find_liggghts(explicit: str | None = None) -> str | None:
    """The path of a LIGGGHTS binary: ``explicit``, ``$LIGGGHTS``, or ``liggghts`` on PATH."""
    return which_first(explicit, os.environ.get("LIGGGHTS"), "liggghts")


@contextmanager
def run_folder(workroot: Path | None, name: str, prefix: str) -> Iterator[Path]:
    """``workroot / name`` (kept) if ``workroot`` is given, else a throw-away folder
    (its name starts with ``prefix-name-``)."""
    if workroot is not None:
        yield workroot / name
        return
    with tempfile.TemporaryDirectory(prefix=f"{prefix}-{name}-") as tmp:
        yield Path(tmp)


@dataclass
class RunOutput:
    """A finished run: its folder and its log."""

    workdir: Path
    log: str


def run_liggghts(
    binary: str,
    script: str,
    workdir: Path,
    files: Mapping[str, str] | None = None,
    timeout_s: float = 300.0,
    launcher: Sequence[str] | None = None,
) -> RunOutput:
    """Run ``script`` in ``workdir`` (created, with ``files`` written into it) with
    ``binary``, behind ``launcher`` if given (e.g. ``mpirun -np 2``); raise LiggghtsError
    on failure."""
    return run_program(LIGGGHTS_PROGRAM, binary, script, workdir, files, timeout_s, launcher)


@dataclass(frozen=True)
class Program:
    """How a production code that reads an input script is run and fails."""

    #: its name in messages
    label: str
    #: the error a failed run raises
    error: type[EngineError]
    #: the input script's and the log's file names in the run folder
    script_file: str
    log_file: str
    #: further command-line arguments
    extra_args: tuple[str, ...] = ()


LIGGGHTS_PROGRAM = Program("LIGGGHTS", LiggghtsError, "in.liggghts", "log.liggghts")


def run_program(
    program: Program,
    binary: str,
    script: str,
    workdir: Path,
    files: Mapping[str, str] | None = None,
    timeout_s: float = 300.0,
    launcher: Sequence[str] | None = None,
) -> RunOutput:
    """Run ``script`` in ``workdir`` (created, with ``files`` written into it) with
    ``binary`` (``-in SCRIPT -log LOG -echo none``), behind ``launcher`` if given (e.g.
    ``mpirun -np 2``); raise ``program.error`` on a non-zero exit, an ERROR line, lost
    atoms or a time-out, with the ERROR lines (else the log's last lines) after the
    first line. The log is what the program printed (stdout and stderr)."""
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / program.script_file).write_text(script, encoding="ascii")
    for file_name, text in (files or {}).items():
        (workdir / file_name).write_text(text, encoding="ascii")
    label, error = program.label, program.error
    try:
        proc = subprocess.run(
            [
                *(launcher or ()),
                binary,
                "-in",
                program.script_file,
                "-log",
                program.log_file,
                "-echo",
                "none",
                *program.extra_args,
            ],
            cwd=workdir,
            capture_output=True,
            text=True,
            errors="replace",  # LIGGGHTS can print stray bytes in an error message
            timeout=timeout_s,
            check=False,
            stdin=subprocess.DEVNULL,
        )
    except subprocess.TimeoutExpired as err:
        raise error(f"{label} timed out after {timeout_s:g} s") from err
    except OSError as err:
        raise error(f"cannot start {label}: {err}") from err
    log = proc.stdout + proc.stderr
    errors = [line for line in log.splitlines() if "ERROR" in line]
    if proc.returncode != 0 or errors:
        tail = "\n".join(errors or log.splitlines()[-15:])
        raise error(f"{label} failed (exit {proc.returncode}):\n{tail}")
    if "Lost atoms" in log:
        raise error(f"{label} lost atoms")
    return RunOutput(workdir, log)


@dataclass
class CaseRun(RunOutput):
    """A finished run of a case: its folder, its log, the wall time (s) of writing
    the script and data and running LIGGGHTS, and where the dumps are."""

    wall_s: float
    dumps: tuple[Path, ...]

    def frames(self) -> list[Frame]:
        """The frames of all dumps, one a step, in step order (raises OSError,
        ValueError or IndexError on a bad dump)."""
        return merged_frames(self.dumps)


def merged_frames(dumps: Sequence[Path]) -> list[Frame]:
    """The frames of ``dumps`` in step order, a step dumped twice (step 0 and the last
    step are in the main dump and in the last-step dump) taken once, from the first."""
    by_step: dict[int, Frame] = {}
    for path in dumps:
        for frame in read_dump_custom(path):
            by_step.setdefault(frame.step, frame)
    return [by_step[step] for step in sorted(by_step)]


def run_case_liggghts(
    binary: str,
    case: Case,
    workdir: Path,
    options: ScriptOptions | None = None,
    timeout_s: float = 300.0,
    launcher: Sequence[str] | None = None,
) -> CaseRun:
    """Write ``case``'s script and data (``options``) into ``workdir``, run them with
    ``binary`` (see :func:`run_liggghts`) and time it; raise LiggghtsError on failure."""
    options = options or ScriptOptions()
    started = time.perf_counter()
    out = run_liggghts(
        binary,
        write_script(case, options),
        workdir,
        {options.data_file: write_data(case)},
        timeout_s,
        launcher,
    )
    wall = time.perf_counter() - started
    dumps = tuple(out.workdir / f for _, _, f in options.dumps(case))
    return CaseRun(out.workdir, out.log, wall, dumps)
