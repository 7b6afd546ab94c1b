"""Finding and running a LIGGGHTS binary."""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path


class LiggghtsError(RuntimeError):
    """A LIGGGHTS run that failed: non-zero exit, an ERROR line, or a time-out."""


ADDON_BUILT = Path(__file__).resolve().parent.parent / "build" / "addon" / "liggghts-attrition"


def find_addon(explicit: str | None = None) -> str | None:
    """The add-on launcher: ``explicit``, ``$LIGGGHTS_ATTRITION``, or the one
    ``make setup`` builds (build/addon/liggghts-attrition)."""
    for candidate in (explicit, os.environ.get("LIGGGHTS_ATTRITION"), str(ADDON_BUILT)):
        if candidate:
            found = shutil.which(candidate)
            if found:
                return found
    return None


def find_liggghts(explicit: str | None = None) -> str | None:
    """The path of a LIGGGHTS binary: ``explicit``, ``$LIGGGHTS``, or ``liggghts`` on PATH."""
    for candidate in (explicit, os.environ.get("LIGGGHTS"), "liggghts"):
        if candidate:
            found = shutil.which(candidate)
            if found:
                return found
    return None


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
            ],  # fmt: skip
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
