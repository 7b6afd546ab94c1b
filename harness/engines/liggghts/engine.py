"""The LIGGGHTS engines: stock Debian LIGGGHTS 3.8 (``liggghts``, the mechanics) and the add-on
(``liggghts-attrition``, with ``history/attrition``): finding the binary, running a case's
script (harness.engines.liggghts.script) and reading its dumps."""

from __future__ import annotations

import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from harness.engines.dumps import Frame, read_dump_custom
from harness.engines.liggghts.limits import LIGGGHTS_3_8, LiggghtsLimits
from harness.engines.liggghts.script import (
    ScriptOptions,
    addon_unsupported,
    write_data,
    write_script,
)
from harness.engines.process import EngineError, Program, RunOutput, run_program, which_first
from harness.engines.protocol import in_dialect
from refmodel.case.model import Case
from refmodel.contact.dialect import LIGGGHTS_NAME

LIGGGHTS = "liggghts"


LIGGGHTS_ATTRITION = "liggghts-attrition"


#: the contact.dialect of LIGGGHTS (refmodel.contact.dialect.DIALECTS)
LIGGGHTS_DIALECT = LIGGGHTS_NAME


@dataclass(frozen=True)
class LiggghtsEngine:
    """A LIGGGHTS binary driven through an input script (harness/engines/liggghts/script.py)."""

    name: str
    summary: str
    #: whether it has tangential history/attrition (else only the mechanics run)
    wear: bool
    #: where :meth:`find` looks for the binary, for a message that found none
    where: str
    limits: LiggghtsLimits = LIGGGHTS_3_8

    def find(self, explicit: str | None = None) -> str | None:
        """Its binary: ``explicit``, else the engine's environment variable and default
        (``$LIGGGHTS_ATTRITION`` or build/addon/liggghts-attrition for the add-on,
        ``$LIGGGHTS`` or ``liggghts`` on PATH for stock LIGGGHTS); None if none is there."""
        return find_addon(explicit) if self.wear else find_liggghts(explicit)

    def not_runnable(self, case: Case) -> str | None:
        """Why this LIGGGHTS refuses ``case`` (its limits, its models), else None. Without
        wear it runs the mechanics of the case's tangential model (``mechanics``)."""
        model = case.contact.tangential_model
        runs = model.name if self.wear else model.mechanics
        if not self.limits.has_tangential(runs, addon=self.wear):
            return f"contact.tangential: {self.name} has no tangential model '{runs}'"
        return self.limits.not_runnable(case)

    def mechanics_only_reason(self, case: Case) -> str | None:
        """Why this engine runs and compares only the mechanics of ``case``, else None:
        stock LIGGGHTS has no wear, and the add-on lacks some settings."""
        if not self.wear:
            return "stock LIGGGHTS has no history/attrition"
        if not case.contact.tangential_model.wears:
            return f"the case's tangential model is {case.contact.tangential}"
        return addon_unsupported(case)

    def reference_case(self, case: Case) -> Case:
        """``case`` in the liggghts dialect, the one LIGGGHTS computes."""
        return in_dialect(case, LIGGGHTS_DIALECT)

    def run(
        self,
        binary: str,
        case: Case,
        workdir: Path,
        timeout_s: float = 300.0,
        launcher: Sequence[str] | None = None,
    ) -> CaseRun:
        """Run ``case`` with ``binary`` in ``workdir`` (:func:`run_case_liggghts`); raises
        LiggghtsError if LIGGGHTS fails."""
        return run_case_liggghts(binary, case, workdir, ScriptOptions(), timeout_s, launcher)


class LiggghtsError(EngineError):
    """A LIGGGHTS run that failed: non-zero exit, an ERROR line, or a time-out."""


ADDON_BUILT = Path(__file__).resolve().parents[3] / "build" / "addon" / "liggghts-attrition"


def find_addon(explicit: str | None = None) -> str | None:
    """The add-on launcher: ``explicit``, ``$LIGGGHTS_ATTRITION``, or the one
    ``make setup`` builds (build/addon/liggghts-attrition)."""
    return which_first(explicit, os.environ.get("LIGGGHTS_ATTRITION"), str(ADDON_BUILT))


def find_liggghts(explicit: str | None = None) -> str | None:
    """The path of a LIGGGHTS binary: ``explicit``, ``$LIGGGHTS``, or ``liggghts`` on PATH."""
    return which_first(explicit, os.environ.get("LIGGGHTS"), "liggghts")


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


LIGGGHTS_PROGRAM = Program("LIGGGHTS", LiggghtsError, "in.liggghts", "log.liggghts")


@dataclass
class CaseRun(RunOutput):
    """A finished run of a case: its folder, its log, the wall time (s) of writing
    the script and data and running LIGGGHTS, where the dumps are, and the case's atom
    ids in body order (``Case.body_ids``, as the data file numbers the atoms)."""

    wall_s: float
    dumps: tuple[Path, ...]
    ids: tuple[int, ...]

    def frames(self) -> list[Frame]:
        """The frames of all dumps, one a step, in step order, each in body order
        (``Frame.in_body_order``: row k the case's body k, found by its id); raises
        OSError, ValueError or IndexError on a bad dump."""
        return [f.in_body_order(self.ids) for f in merged_frames(self.dumps)]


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
    return CaseRun(out.workdir, out.log, wall, dumps, case.body_ids)
