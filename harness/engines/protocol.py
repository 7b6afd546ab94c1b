"""What every production engine provides (:class:`ProductionEngine`) and what its run gives
(:class:`EngineRun`); the error of an unknown engine; and the case an engine is compared
in (:func:`in_dialect`)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

from harness.engines.dumps import Frame
from refmodel.case.files import with_changes
from refmodel.case.model import Case

#: ``exec:PROGRAM``: a program as the engine (harness/engines/exec_engine.py)
EXEC_PREFIX = "exec:"


class EngineRun(Protocol):
    """A finished run of a production engine."""

    #: wall time (s) of writing the inputs and running the engine
    wall_s: float
    log: str

    def frames(self) -> list[Frame]:
        """Its samples, one frame a step in step order, with the dump columns of
        harness.engines.liggghts.script.dump_columns (raises OSError, ValueError or
        IndexError on bad output)."""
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
        (harness.check.compare.mechanics_case), else None."""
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
        raises harness.engines.process.EngineError if the run fails."""
        ...


class UnknownEngine(ValueError):
    """An engine name that is not one of ENGINES."""


def in_dialect(case: Case, dialect: str) -> Case:
    """``case`` in the reference's ``dialect`` of the contact model (``contact.dialect``),
    whatever dialect the case names: an engine is compared in the dialect it speaks."""
    if case.contact.dialect == dialect:
        return case
    return with_changes(case, contact={"dialect": dialect})
