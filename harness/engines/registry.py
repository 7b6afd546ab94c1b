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
- ``liggghts-attrition``: the add-on (harness/engines/liggghts/addon/), LIGGGHTS 3.8 with
  ``history/attrition``: mechanics and wear.
- ``lammps``: Debian's LAMMPS (harness/engines/lammps/), ``pair_style granular``, in the
  reference's lammps dialect: the mechanics, and the wear post-processed from LAMMPS'
  contacts (harness/engines/postprocess.py); ``check`` only.
- ``exec:PROGRAM``: any program speaking the protocol of harness/engines/exec_engine.py.

:func:`engine_binary` is the lookup for a reader who sets a production code beside the
reference where it is installed (the teaching notebooks): it says plainly when it is
not, and fails then with ``REQUIRE_LIGGGHTS=1``."""

from __future__ import annotations

import os

from harness.engines.exec_engine import exec_engine
from harness.engines.lammps.engine import LAMMPS, LammpsEngine
from harness.engines.liggghts.engine import (
    LIGGGHTS,
    LIGGGHTS_ATTRITION,
    LiggghtsEngine,
)
from harness.engines.protocol import EXEC_PREFIX, ProductionEngine, UnknownEngine
from harness.engines.reference import ReferenceEngine
from refmodel.study.accuracy import REFERENCE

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


def engine(name: str) -> Engine:
    """The engine called ``name``; UnknownEngine (naming the known ones) otherwise."""
    try:
        return ENGINES[name]
    except KeyError:
        raise UnknownEngine(f"unknown engine {name!r}; one of {', '.join(ENGINES)}") from None


def production_engine(name: str) -> ProductionEngine:
    """The production engine called ``name``; UnknownEngine (naming them) otherwise,
    also for the reference. ``exec:PROGRAM`` is PROGRAM, described by its ``--describe``
    (harness.engines.exec_engine.ExecEngineError, an UnknownEngine, if that fails)."""
    if name.startswith(EXEC_PREFIX):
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
