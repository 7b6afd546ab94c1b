"""Finding and running LAMMPS (``lmp``), and the engine ``attrition check --engine
lammps`` compares with the reference in its lammps dialect: the mechanics as LAMMPS
computes them, the wear post-processed from its contacts of every step
(harness.engines.lammps.contacts, harness.engines.postprocess)."""

from __future__ import annotations

import os
import shutil
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from harness.engines.dumps import Frame
from harness.engines.lammps.contacts import contact_records
from harness.engines.lammps.script import LammpsOptions, unsupported, wall_fixes, write_script
from harness.engines.liggghts.engine import CaseRun
from harness.engines.liggghts.script import write_data
from harness.engines.postprocess import NOTE, WearSamples, not_post_processable, post_process
from harness.engines.process import EngineError, Program, run_program, which_first
from harness.engines.protocol import in_dialect
from refmodel.case.model import Case
from refmodel.contact.dialect import LAMMPS_NAME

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
    ``binary`` behind ``launcher`` (harness.engines.process.run_program) and time it; raise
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
    return CaseRun(out.workdir, out.log, wall, dumps, case.body_ids)


@dataclass
class LammpsRun(CaseRun):
    """A LAMMPS run of a case, with its wear post-processed (None: only the mechanics)."""

    wear: WearSamples | None = None
    #: what the report says of the wear (harness.engines.postprocess.NOTE), None without it
    post_processed: str | None = None
    #: wall time (s) of reading the contacts and post-processing the wear
    postprocess_s: float = 0.0
    _merged: list[Frame] | None = field(default=None, repr=False)

    def frames(self) -> list[Frame]:
        """The sample dumps' frames, with the post-processed wear of each sample as
        per-atom columns named as the add-on's (``f_attrition`` ...)."""
        if self._merged is not None:
            return self._merged
        frames = super().frames()
        if self.wear is not None:
            at = {step: k for k, step in enumerate(self.wear.step)}
            for frame in frames:
                if frame.step in at:
                    for key, values in self.wear.outputs(at[frame.step]).items():
                        frame.columns[f"f_{key}"] = values
        self._merged = frames
        return frames


def post_processed_reason(case: Case) -> str | None:
    """Why LAMMPS' run of ``case`` is compared on its mechanics only (the wear cannot be
    post-processed: harness.engines.postprocess.not_post_processable), else None."""
    reason = not_post_processable(case)
    if reason is None:
        return None
    return f"LAMMPS has no attrition model, and the wear is not post-processed: {reason}"


@dataclass(frozen=True)
class LammpsEngine:
    """LAMMPS' granular models, compared in the lammps dialect: the mechanics, and the
    wear post-processed from LAMMPS' contacts of every step."""

    name: str = LAMMPS
    summary: str = "LAMMPS (pair_style granular), in its dialect: mechanics, wear post-processed"
    where: str = "lmp on PATH (make setup installs Debian's lammps) or $LAMMPS"

    def find(self, explicit: str | None = None) -> str | None:
        """``explicit``, else ``$LAMMPS``, else ``lmp`` on PATH; None if none is there."""
        return find_lammps(explicit)

    def not_runnable(self, case: Case) -> str | None:
        """What of ``case``'s mechanics LAMMPS cannot express (harness.engines.lammps.script)."""
        return unsupported(case)

    def mechanics_only_reason(self, case: Case) -> str | None:
        """Why only the mechanics are compared (:func:`post_processed_reason`), else None:
        the wear is post-processed."""
        return post_processed_reason(case)

    def reference_case(self, case: Case) -> Case:
        """``case`` in the reference's lammps dialect of the contact model."""
        return in_dialect(case, LAMMPS_NAME)

    def run(
        self,
        binary: str,
        case: Case,
        workdir: Path,
        timeout_s: float = 300.0,
        launcher: Sequence[str] | None = None,
    ) -> LammpsRun:
        """Run ``case`` with ``binary`` in ``workdir``; where its wear can be
        post-processed, with the contacts dump, whose records are post-processed and
        which is then deleted (an assembly's is some 100 MB). Raises LammpsError if
        LAMMPS fails, ValueError (harness.engines.lammps.contacts.ContactDumpError,
        harness.engines.postprocess.RecordError) if its contacts dump is not the run's."""
        wear = post_processed_reason(case) is None
        options = LammpsOptions(contacts=wear)
        out = run_case_lammps(binary, case, workdir, options, timeout_s, launcher)
        run = LammpsRun(out.workdir, out.log, out.wall_s, out.dumps, out.ids)
        if wear:
            started = time.perf_counter()
            dump = out.workdir / options.contacts_file
            records = contact_records(case, dump, list(wall_fixes(case)))
            dump.unlink()
            run.wear = post_process(case, records)
            run.post_processed = NOTE
            run.postprocess_s = time.perf_counter() - started
        return run
