"""Running a production code's program: a script in a run folder, a time-out, its errors;
one way to start a program and end it with every process it started
(:func:`run_command`)."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path


class EngineError(RuntimeError):
    """A production engine's run that failed. The first line of the message says how;
    the lines after it are the relevant lines of the engine's log."""


class EngineNotRunnable(EngineError):
    """A production engine that answers, when asked to run a case, that it cannot (an
    exec program's ``not_runnable.txt``, harness/engines/exec_engine.py); the message is
    its reason. ``attrition check`` reports the case as not runnable, not as failed."""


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


def run_command(
    command: Sequence[str], cwd: Path, timeout_s: float
) -> subprocess.CompletedProcess[str]:
    """Run ``command`` in ``cwd``, stdin closed, its output captured, in a session of its
    own: a time-out (subprocess.TimeoutExpired) or an interrupt ends it and every
    process it started (a wrapper script's interpreter, mpirun's ranks)."""
    with subprocess.Popen(
        command,
        cwd=cwd,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        errors="replace",
        start_new_session=True,
    ) as proc:
        try:
            out, err = proc.communicate(timeout=timeout_s)
        except BaseException:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            raise
    return subprocess.CompletedProcess(list(command), proc.returncode, out, err)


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
    command = [
        *(launcher or ()),
        binary,
        "-in",
        program.script_file,
        "-log",
        program.log_file,
        "-echo",
        "none",
        *program.extra_args,
    ]
    try:
        proc = run_command(command, workdir, timeout_s)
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
