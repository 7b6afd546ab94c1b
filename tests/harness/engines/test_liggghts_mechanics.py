"""The reference's mechanics against stock LIGGGHTS 3.8, step for step.

Every bundled case is run with its wear switched off (tangential ``history``, which
stock LIGGGHTS has; a few also with ``no_history``) by LIGGGHTS and by refmodel at
the same time step, through the harness's own cross-check (harness/check/compare.py):
every dumped sample of positions, velocities and spins must agree to the default
tolerances, 1e-9 of the quantity's scale for two bodies (on this machine they agree
bit for bit) and 1e-6 for assemblies over their first 4,000 steps (docs/harness.md:
simultaneous contacts are summed in another order than in LIGGGHTS' neighbour list,
and granular flow amplifies that round-off until trajectories part)."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import BUNDLED, variant

from harness.check.compare import check_case
from harness.engines.registry import production_engine

pytestmark = pytest.mark.liggghts

PARAMS = [(n, "history") for n in BUNDLED] + [
    (n, "no_history") for n in ("oblique_pp_30", "oblique_pw_45", "slide_to_roll", "hooke_pw")
]


@pytest.mark.parametrize(("name", "tangential"), PARAMS)
def test_mechanics_match_stock_liggghts(
    name: str, tangential: str, liggghts: str, tmp_path: Path
) -> None:
    case = variant(name, **{"contact.tangential": tangential, "contact.settings": {}})
    report = check_case(case, production_engine("liggghts"), liggghts, tmp_path)
    assert report.passed, report.failure_message()
    assert {q.name for q in report.quantities} >= {"x", "v", "omega"}
    assert report.samples >= 2
