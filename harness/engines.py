"""The engines that run a case: the reference model and the production codes.

One object an engine: its name (what ``attrition check --engine`` and ``attrition
accuracy --engine`` take), a summary (their help), how its binary is found, which cases
it cannot run (``not_runnable``: its own limits, never the model's) and its run.

A production engine (:class:`ProductionEngine`, everything but the reference) is what
``attrition check`` compares with the reference: besides running a case it says where
it runs only the case's mechanics (``mechanics_only_reason``) and which case the
reference runs to compare with it (``reference_case``: the case in the engine's dialect
of the contact model).

- ``reference``: refmodel, the model itself; it runs every valid case.
- ``liggghts``: stock Debian LIGGGHTS 3.8; mechanics only (no ``history/attrition``).
- ``liggghts-attrition``: the add-on (harness/liggghts_addon), LIGGGHTS 3.8 with
  ``history/attrition``: mechanics and wear.
- ``lammps``: Debian's LAMMPS (harness/lammps), ``pair_style granular``, in the
  reference's lammps dialect: the mechanics, and the wear post-processed from LAMMPS'
  contacts (harness/postprocess.py); ``check`` only.
- ``exec:PROGRAM``: any program speaking the protocol of harness/exec_engine.py.

:func:`engine_binary` is the lookup for a reader who sets a production code beside the
reference where it is installed (the teaching notebooks): it says plainly when it is
not, and fails then with ``REQUIRE_LIGGGHTS=1``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from harness.dumps import Frame
from harness.engine import CaseRun, find_addon, find_liggghts, in_dialect, run_case_liggghts
from harness.lammps.engine import LAMMPS, LammpsEngine
from harness.limits import LIGGGHTS_3_8, LiggghtsLimits
from harness.script import ScriptOptions, addon_unsupported
from refmodel.case.model import Case
from refmodel.contact.dialect import LIGGGHTS_NAME
from refmodel.study.accuracy import REFERENCE

LIGGGHTS = "liggghts"
LIGGGHTS_ATTRITION = "liggghts-attrition"
#: the contact.dialect of LIGGGHTS (refmodel.contact.dialect.DIALECTS)
LIGGGHTS_DIALECT = LIGGGHTS_NAME
#: ``exec:PROGRAM``: a program as the engine (harness/exec_engine.py)
EXEC_PREFIX = "exec:"


@dataclass(frozen=True)
class ReferenceEngine:
    """refmodel: the model's equations, for every case the validator accepts."""

    name: str = REFERENCE
    summary: str = "the reference model (refmodel)"

    def not_runnable(self, case: Case) -> str | None:
        """None: every valid case is one the reference can compute."""
        return None


class EngineRun(Protocol):
    """A finished run of a production engine."""

    #: wall time (s) of writing the inputs and running the engine
    wall_s: float
    log: str

    def frames(self) -> list[Frame]:
        """Its samples, one frame a step in step order, with the dump columns of
        harness.compare.dump_columns (raises OSError, ValueError or IndexError on bad
        output)."""
        ...


class ProductionEngine(Protocol):
    """An engine ``attrition check`` compares with the reference."""

    @property
    def name(self) -> str: ...

    @property
    def summary(self) -> str: ...

    @property
    def where(self) -> str:
        """Where :meth:`find` looks, for a message that found nothing."""
        ...

    def find(self, explicit: str | None = None) -> str | None:
        """Its program: ``explicit``, else the engine's default; None if none is there."""
        ...

    def not_runnable(self, case: Case) -> str | None:
        """Why the engine cannot run ``case`` (its limits), else None."""
        ...

    def mechanics_only_reason(self, case: Case) -> str | None:
        """Why the engine runs and is compared on only the mechanics of ``case``
        (harness.compare.mechanics_case), else None."""
        ...

    def reference_case(self, case: Case) -> Case:
        """The case the reference runs to compare with this engine's run of ``case``."""
        ...

    def run(
        self,
        binary: str,
        case: Case,
        workdir: Path,
        timeout_s: float = 300.0,
        launcher: Sequence[str] | None = None,
    ) -> EngineRun:
        """Run ``case`` with ``binary`` in ``workdir`` (``launcher``: e.g. mpirun -np 2);
        raises harness.engine.EngineError if the run fails."""
        ...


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
        """Run ``case`` with ``binary`` in ``workdir`` (harness.engine.run_case_liggghts);
        raises LiggghtsError if LIGGGHTS fails."""
        return run_case_liggghts(binary, case, workdir, ScriptOptions(), timeout_s, launcher)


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
#: the engines that run LIGGGHTS
LIGGGHTS_ENGINES: dict[str, LiggghtsEngine] = {
    name: e for name, e in ENGINES.items() if isinstance(e, LiggghtsEngine)
}
#: the engines ``attrition check`` compares with the reference (LAMMPS: ``check`` only,
#: ``accuracy`` has no LAMMPS runner)
PRODUCTION_ENGINES: dict[str, ProductionEngine] = {**LIGGGHTS_ENGINES, LAMMPS: LammpsEngine()}


class UnknownEngine(ValueError):
    """An engine name that is not one of ENGINES."""


def engine(name: str) -> Engine:
    """The engine called ``name``; UnknownEngine (naming the known ones) otherwise."""
    try:
        return ENGINES[name]
    except KeyError:
        raise UnknownEngine(f"unknown engine {name!r}; one of {', '.join(ENGINES)}") from None


def production_engine(name: str) -> ProductionEngine:
    """The production engine called ``name``; UnknownEngine (naming them) otherwise,
    also for the reference. ``exec:PROGRAM`` is PROGRAM, described by its ``--describe``
    (harness.exec_engine.ExecEngineError, an UnknownEngine, if that fails)."""
    if name.startswith(EXEC_PREFIX):
        from harness.exec_engine import exec_engine  # it imports this module

        return exec_engine(name)
    found = PRODUCTION_ENGINES.get(name)
    if found is None:
        what = (
            "the reference is what engines are checked against"
            if name == REFERENCE
            else (f"unknown engine {name!r}")
        )
        known = ", ".join(PRODUCTION_ENGINES)
        raise UnknownEngine(f"{what}; one of {known} or {EXEC_PREFIX}PROGRAM")
    return found


def liggghts_engine(name: str) -> LiggghtsEngine:
    """The LIGGGHTS engine called ``name``; UnknownEngine (naming the LIGGGHTS engines)
    otherwise, also for the reference."""
    found = ENGINES.get(name)
    if not isinstance(found, LiggghtsEngine):
        what = f"unknown engine {name!r}" if found is None else f"engine {name!r} runs no LIGGGHTS"
        raise UnknownEngine(f"{what}; one of {', '.join(LIGGGHTS_ENGINES)}")
    return found


def engine_binary(name: str) -> tuple[ProductionEngine, str | None]:
    """The production engine ``name`` (``liggghts-attrition``, ``lammps``, ...) and its
    program, or None (after printing why) when it is not installed here; raises
    RuntimeError instead when ``REQUIRE_LIGGGHTS=1``, so that CI never skips the
    comparison unnoticed. UnknownEngine for a name that is no production engine."""
    engine = production_engine(name)
    binary = engine.find()
    if binary is None:
        message = f"{name} is not installed here (looked for {engine.where})"
        if os.environ.get("REQUIRE_LIGGGHTS") == "1":
            raise RuntimeError(f"REQUIRE_LIGGGHTS=1 but {message}")
        print(f"{message}; `make setup` installs it. Cells that need it show the reference alone.")
    return engine, binary
