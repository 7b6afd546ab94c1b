"""What the notebooks share that is not the kit's own API: finding a production engine.

A notebook that sets a production code (LIGGGHTS, LAMMPS) beside the reference asks for
it here. Where the engine is missing it says so plainly and the notebook goes on with
the reference alone; with ``REQUIRE_LIGGGHTS=1`` (as in CI) a missing engine is an
error instead, so the comparison can never be skipped there unnoticed.
"""

from __future__ import annotations

import os

from harness.engines import ProductionEngine, production_engine


def engine_binary(name: str) -> tuple[ProductionEngine, str | None]:
    """The production engine ``name`` (``liggghts-attrition``, ``lammps``, ...) and its
    program, or None (after printing why) when it is not installed here; raises
    RuntimeError instead when ``REQUIRE_LIGGGHTS=1``."""
    engine = production_engine(name)
    binary = engine.find()
    if binary is None:
        message = f"{name} is not installed here (looked for {engine.where})"
        if os.environ.get("REQUIRE_LIGGGHTS") == "1":
            raise RuntimeError(f"REQUIRE_LIGGGHTS=1 but {message}")
        print(f"{message}; `make setup` installs it. Cells that need it show the reference alone.")
    return engine, binary
