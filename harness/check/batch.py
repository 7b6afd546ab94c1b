"""Choosing the engine, sharding and running many cross-checks (``attrition check``)."""

from __future__ import annotations

import shutil
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from harness.check.compare import CaseReport, check_case, has_attrition
from harness.engines.liggghts.engine import LIGGGHTS, LiggghtsEngine
from harness.engines.process import run_folder
from harness.engines.protocol import EXEC_PREFIX, ProductionEngine, UnknownEngine
from harness.engines.registry import LIGGGHTS_ENGINES, production_engine
from refmodel.case.model import Case


class CheckSetupError(ValueError):
    """Bad arguments of a cross-check (no binary, a bad shard ...): exit status 2."""


@dataclass(frozen=True)
class EngineChoice:
    engine: ProductionEngine
    binary: str
    #: a note for the user (e.g. why only the mechanics are checked), else None
    note: str | None = None


def choose_engine(engine: str, liggghts: str | None) -> EngineChoice:
    """The production engine named ``engine`` and the binary to use (``liggghts``, the
    ``--binary`` given, else the engine's own). For LIGGGHTS: with an explicit binary
    that lacks ``history/attrition``, or without the add-on, only the mechanics can be
    checked (the stock engine)."""
    try:
        chosen = production_engine(engine)
    except UnknownEngine as err:
        # the reference too: check compares a production engine with it
        raise CheckSetupError(f"--engine: {err}") from None
    if liggghts is not None and engine.startswith(EXEC_PREFIX):
        raise CheckSetupError(f"--binary: {engine} names its program; no --binary with it")
    if not isinstance(chosen, LiggghtsEngine):
        found = chosen.find(liggghts)
        if found is None:
            given = f"--binary {liggghts}: not an executable file" if liggghts else None
            raise CheckSetupError(given or f"no binary found for {chosen.name}: {chosen.where}")
        return EngineChoice(chosen, found)
    stock = LIGGGHTS_ENGINES[LIGGGHTS]
    if liggghts is not None:
        binary = shutil.which(liggghts)
        if binary is None:
            raise CheckSetupError(f"--binary {liggghts}: not an executable file")
        if chosen.wear and not has_attrition(binary):
            return EngineChoice(
                stock,
                binary,
                f"{liggghts} does not list tangential history/attrition (nor accepts it): "
                f"only the mechanics can be checked; using the stock engine '{LIGGGHTS}'",
            )
        return EngineChoice(chosen, binary)
    found = chosen.find()
    if found is not None:
        return EngineChoice(chosen, found)
    missing = f"no binary found for {chosen.name}: {chosen.where}"
    if chosen is stock:
        raise CheckSetupError(f"{missing}; or use --binary")
    fallback = stock.find()
    if fallback is None:
        raise CheckSetupError(f"{missing}; nor for {stock.name}: {stock.where}; or use --binary")
    return EngineChoice(
        stock,
        fallback,
        f"{missing}, so only the mechanics can be checked; using the stock engine {fallback}",
    )


def parse_shard(text: str) -> tuple[int, int]:
    """``K/N`` (1 <= K <= N) as (K, N)."""
    parts = text.split("/")
    try:
        k, n = (int(p) for p in parts)
    except ValueError:
        raise CheckSetupError(f"--shard {text!r}: expected K/N, e.g. 2/3") from None
    if not 1 <= k <= n:
        raise CheckSetupError(f"--shard {text!r}: need 1 <= K <= N")
    return k, n


def shard(items: Sequence[Case], k: int, n: int) -> list[Case]:
    """Every N-th item starting with the K-th (1-based)."""
    return list(items[k - 1 :: n])


def _check_one(
    case: Case,
    engine: ProductionEngine,
    binary: str,
    workroot: str | None,
    np: int,
    allow_unresolved: bool = False,
) -> CaseReport:
    root = Path(workroot) if workroot is not None else None
    with run_folder(root, case.name, "check") as workdir:
        return check_case(case, engine, binary, workdir, np, allow_unresolved=allow_unresolved)


def run_checks(
    cases: Sequence[Case],
    choice: EngineChoice,
    np: int = 1,
    jobs: int = 1,
    workroot: Path | None = None,
    done: Callable[[CaseReport], None] | None = None,
    allow_unresolved: bool = False,
) -> list[CaseReport]:
    """Check every case (``jobs`` at a time in a process pool); reports in case order.
    ``done(report)`` is called as each case finishes. ``allow_unresolved``: see
    harness.check.compare.check_case."""
    root = str(workroot) if workroot is not None else None
    reports: dict[str, CaseReport] = {}
    if jobs <= 1 or len(cases) <= 1:
        for case in cases:
            reports[case.name] = _check_one(
                case, choice.engine, choice.binary, root, np, allow_unresolved
            )
            if done is not None:
                done(reports[case.name])
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = [
                pool.submit(
                    _check_one, case, choice.engine, choice.binary, root, np, allow_unresolved
                )
                for case in cases
            ]
            for future in as_completed(futures):
                report = future.result()
                reports[report.case] = report
                if done is not None:
                    done(report)
    return [reports[c.name] for c in cases]
