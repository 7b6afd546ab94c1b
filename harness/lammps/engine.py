"""Finding and running LAMMPS (``lmp``), and the engine ``attrition check --engine
lammps`` compares with the reference in its lammps dialect."""

from __future__ import annotations

import os
import shutil
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from refmodel.case import Case

from ..engine import CaseRun, EngineError, Program, in_dialect, run_program, which_first
from ..script import write_data
from .script import LammpsOptions, unsupported, write_script

LAMMPS = "lammps"


class LammpsError(EngineError):
    """A LAMMPS run that failed: non-zero exit, an ERROR line, or a time-out."""


#: ``-nocite``: no log.cite file and no citation reminder in the log
LAMMPS_PROGRAM = Program("LAMMPS", LammpsError, "in.lammps", "log.lammps", ("-nocite",))


def find_lammps(explicit: str | None = None) -> str | None:
    """The LAMMPS binary: ``explicit`` (None if it is no executable: a binary asked for
    is never replaced by another), else ``$LAMMPS`` or ``lmp`` on PATH (Debian's
    ``lammps`` package, which make setup installs)."""
    if explicit is not None:
        return shutil.which(explicit)
    return which_first(os.environ.get("LAMMPS"), "lmp")


def run_case_lammps(
    binary: str,
    case: Case,
    workdir: Path,
    options: LammpsOptions | None = None,
    timeout_s: float = 300.0,
    launcher: Sequence[str] | None = None,
) -> CaseRun:
    """Write ``case``'s data and script (``options``) into ``workdir``, run them with
    ``binary`` behind ``launcher`` (harness.engine.run_program) and time it; raise
    LammpsError on failure."""
    options = options or LammpsOptions()
    started = time.perf_counter()
    out = run_program(
        LAMMPS_PROGRAM,
        binary,
        write_script(case, options),
        workdir,
        {options.data_file: write_data(case, "LAMMPS")},
        timeout_s,
        launcher,
    )
    wall = time.perf_counter() - started
    dumps = tuple(out.workdir / f for _, _, f in options.dumps(case))
    # LAMMPS' dump custom has LIGGGHTS' layout and names the columns as the comparison
    # does (x ... omegaz, radius, mass): CaseRun reads them as they are
    return CaseRun(out.workdir, out.log, wall, dumps)


@dataclass(frozen=True)
class LammpsEngine:
    """LAMMPS' granular models, compared on the mechanics in the lammps dialect."""

    name: str = LAMMPS
    summary: str = "LAMMPS (pair_style granular): mechanics only, in its dialect"
    where: str = "lmp on PATH (make setup installs Debian's lammps) or $LAMMPS"

    def find(self, explicit: str | None = None) -> str | None:
        """``explicit``, else ``$LAMMPS``, else ``lmp`` on PATH; None if none is there."""
        return find_lammps(explicit)

    def not_runnable(self, case: Case) -> str | None:
        """What of ``case``'s mechanics LAMMPS cannot express (harness.lammps.script)."""
        return unsupported(case)

    def mechanics_only_reason(self, case: Case) -> str | None:
        """Always a reason: LAMMPS has no wear."""
        return "LAMMPS has no attrition model"

    def reference_case(self, case: Case) -> Case:
        """``case`` in the reference's lammps dialect of the contact model."""
        return in_dialect(case, "lammps")

    def run(
        self,
        binary: str,
        case: Case,
        workdir: Path,
        timeout_s: float = 300.0,
        launcher: Sequence[str] | None = None,
    ) -> CaseRun:
        """Run ``case``'s mechanics with ``binary`` in ``workdir``; raises LammpsError."""
        return run_case_lammps(binary, case, workdir, None, timeout_s, launcher)
