"""``stream_on_layer``'s ``[check]`` bound on the state (docs/harness.md, "Chaos and the
bound of an assembly"): an engine that sums a particle's contacts in its own order
differs from the reference by one rounding at the first multi-contact sums, which the
stream's impacts amplify. The reference against itself with its bodies in another
order is such an engine; its difference must have the explained size: exactly 0
before the first multi-contact sums, grown by many decades over the horizon, and
inside the band the case's bound was derived from (12 random orders, log10-normal,
mean +- 4 sd; the upper end is the case's ``[check]``)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import CASES

from harness.check.compare import _scale, mechanics_case, shortened
from harness.engines.protocol import in_dialect
from refmodel.case.files import load_case
from refmodel.case.model import Case
from refmodel.contact.dialect import LAMMPS_NAME
from refmodel.integrate.results import Samples
from refmodel.integrate.runner import run_case

#: the lower end of the band (mean - 4 sd of log10 over the 12 orders of the derivation);
#: the upper end is the case's [check]
LOWER = {"x": 1.7e-9, "v": 1.5e-8, "omega": 3.3e-8}
#: the last sample with no multi-contact sum yet (the stream is still falling)
QUIET_UNTIL = 800


def _state(s: Samples) -> dict[str, list[np.ndarray]]:
    return {"x": s.x, "v": s.v, "omega": s.omega}


def _in_order(case: Case, order: np.ndarray) -> Case:
    """``case`` with its bodies listed in ``order`` (the same scene, its sums reordered)."""
    data = case.model_dump(by_alias=True, mode="json")
    bodies = [p.model_dump(by_alias=True, mode="json") for p in case.bodies]
    data["particles"] = [bodies[k] for k in order]
    data["particle_blocks"] = []
    return Case.model_validate(data)


@pytest.fixture(scope="module")
def case() -> Case:
    """stream_on_layer as the LAMMPS check runs it: its first 4000 steps, the mechanics,
    in the lammps dialect (the more chaotic of the two: the bound holds for both)."""
    shortened_case, _ = shortened(load_case(CASES / "stream_on_layer.toml"))
    return in_dialect(mechanics_case(shortened_case), LAMMPS_NAME)


@pytest.mark.parametrize("draw", [0, 1])
def test_another_summation_order_differs_by_the_explained_size(case: Case, draw: int) -> None:
    base = run_case(case).samples
    rng = np.random.default_rng(1)  # the derivation's sequence of orders
    for _ in range(draw + 1):
        order = rng.permutation(len(case.bodies))
    other = run_case(_in_order(case, order)).samples
    back = np.argsort(order)
    a, b = _state(base), _state(other)
    for q in ("x", "v", "omega"):
        scale = _scale(q, a[q])
        errors = [float(np.max(np.abs(a[q][n] - b[q][n][back]))) / scale for n in range(len(a[q]))]
        quiet = [e for e, step in zip(errors, base.step, strict=True) if step <= QUIET_UNTIL]
        assert max(quiet) == 0.0, q  # one-contact sums: the same bits in any order
        worst = max(errors)
        # measured over the derivation's 12 orders: x 4.1e-9 ... 3.9e-8, v 3.6e-8 ... 3.4e-7,
        # omega 7.6e-8 ... 7.1e-7; the first difference is one rounding, 1e-16
        assert LOWER[q] <= worst <= case.check[q], (q, worst)
        assert worst >= 1e6 * min(e for e in errors if e > 0.0), q  # chaos amplified it
