"""The engines that run a case: the reference model and two LIGGGHTS builds.

One object an engine: its name (what ``attrition check --engine`` and ``attrition
accuracy --engine`` take), a summary (their help), how its binary is found, which cases
it cannot run (``not_runnable``: its own limits, never the model's) and its run.

- ``reference``: refmodel, the model itself; it runs every valid case.
- ``liggghts``: stock Debian LIGGGHTS 3.8; mechanics only (no ``history/attrition``).
- ``liggghts-attrition``: the add-on (harness/liggghts_addon), LIGGGHTS 3.8 with
  ``history/attrition``: mechanics and wear.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from refmodel.accuracy import REFERENCE
from refmodel.case import Case

from .engine import CaseRun, find_addon, find_liggghts, run_case_liggghts
from .limits import LIGGGHTS_3_8, LiggghtsLimits
from .script import ScriptOptions

LIGGGHTS = "liggghts"
LIGGGHTS_ATTRITION = "liggghts-attrition"


@dataclass(frozen=True)
class ReferenceEngine:
    """refmodel: the model's equations, for every case the validator accepts."""

    name: str = REFERENCE
    summary: str = "the reference model (refmodel)"

    def not_runnable(self, case: Case) -> str | None:
        """None: every valid case is one the reference can compute."""
        return None


@dataclass(frozen=True)
class LiggghtsEngine:
    """A LIGGGHTS binary driven through an input script (harness/script.py)."""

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

    def run(
        self,
        binary: str,
        case: Case,
        workdir: Path,
        tangential: str | None = None,
        timeout_s: float = 300.0,
        launcher: Sequence[str] | None = None,
    ) -> CaseRun:
        """Run ``case`` with ``binary`` in ``workdir`` (harness.engine.run_case_liggghts),
        ``tangential`` overriding the case's model; raises LiggghtsError if LIGGGHTS fails."""
        options = ScriptOptions(tangential=tangential)
        return run_case_liggghts(binary, case, workdir, options, timeout_s, launcher)


Engine = ReferenceEngine | LiggghtsEngine

ENGINES: dict[str, Engine] = {
    e.name: e
    for e in (
        ReferenceEngine(),
        LiggghtsEngine(
            LIGGGHTS,
            "stock LIGGGHTS 3.8: mechanics only",
            wear=False,
            where="liggghts on PATH or $LIGGGHTS",
        ),
        LiggghtsEngine(
            LIGGGHTS_ATTRITION,
            "LIGGGHTS 3.8 with the add-on history/attrition: mechanics and wear",
            wear=True,
            where="build/addon/liggghts-attrition (make setup) or $LIGGGHTS_ATTRITION",
        ),
    )
}
#: the engines that run LIGGGHTS, which ``attrition check`` compares with the reference
LIGGGHTS_ENGINES: dict[str, LiggghtsEngine] = {
    name: e for name, e in ENGINES.items() if isinstance(e, LiggghtsEngine)
}


class UnknownEngine(ValueError):
    """An engine name that is not one of ENGINES."""


def engine(name: str) -> Engine:
    """The engine called ``name``; UnknownEngine (naming the known ones) otherwise."""
    try:
        return ENGINES[name]
    except KeyError:
        raise UnknownEngine(f"unknown engine {name!r}; one of {', '.join(ENGINES)}") from None


def liggghts_engine(name: str) -> LiggghtsEngine:
    """The LIGGGHTS engine called ``name``; UnknownEngine (naming the LIGGGHTS engines)
    otherwise, also for the reference."""
    found = ENGINES.get(name)
    if not isinstance(found, LiggghtsEngine):
        what = f"unknown engine {name!r}" if found is None else f"engine {name!r} runs no LIGGGHTS"
        raise UnknownEngine(f"{what}; one of {', '.join(LIGGGHTS_ENGINES)}")
    return found
