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

from refmodel.case import Case

from .dumps import Frame, read_dump_custom
from .script import ScriptOptions, write_data, write_script


class EngineError(RuntimeError):
    """A production engine's run that failed. The first line of the message says how;
    the lines after it are the relevant lines of the engine's log."""


class LiggghtsError(EngineError):
    """A LIGGGHTS run that failed: non-zero exit, an ERROR line, or a time-out."""


ADDON_BUILT = Path(__file__).resolve().parent.parent / "build" / "addon" / "liggghts-attrition"


def _which_first(*candidates: str | None) -> str | None:
    """The path of the first candidate given that names an executable."""
    for candidate in candidates:
        if candidate:
            found = shutil.which(candidate)
            if found:
                return found
    return None


def find_addon(explicit: str | None = None) -> str | None:
    """The add-on launcher: ``explicit``, ``$LIGGGHTS_ATTRITION``, or the one
    ``make setup`` builds (build/addon/liggghts-attrition)."""
    return _which_first(explicit, os.environ.get("LIGGGHTS_ATTRITION"), str(ADDON_BUILT))


def find_liggghts(explicit: str | None = None) -> str | None:
    """The path of a LIGGGHTS binary: ``explicit``, ``$LIGGGHTS``, or ``liggghts`` on PATH."""
    return _which_first(explicit, os.environ.get("LIGGGHTS"), "liggghts")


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
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.liggghts").write_text(script, encoding="ascii")
    for file_name, text in (files or {}).items():
        (workdir / file_name).write_text(text, encoding="ascii")
    try:
        proc = subprocess.run(
            [
                *(launcher or ()),
                binary,
                "-in",
                "in.liggghts",
                "-log",
                "log.liggghts",
                "-echo",
                "none",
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
        raise LiggghtsError(f"LIGGGHTS timed out after {timeout_s:g} s") from err
    except OSError as err:
        raise LiggghtsError(f"cannot start LIGGGHTS: {err}") from err
    log = proc.stdout + proc.stderr
    errors = [line for line in log.splitlines() if "ERROR" in line]
    if proc.returncode != 0 or errors:
        tail = "\n".join(errors or log.splitlines()[-15:])
        raise LiggghtsError(f"LIGGGHTS failed (exit {proc.returncode}):\n{tail}")
    if "Lost atoms" in log:
        raise LiggghtsError("LIGGGHTS lost atoms")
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
