"""Behaviour is what the stored digests say it is (tests/baseline/hashes.py): every
bundled case in both fixed-step modes, the converged outcomes, every bundled sweep,
``make run``'s compared quantities and the fuzz draws, recomputed and held to the
digests taken before the code was restructured (issue 20). A digest that differs is a
changed number: find why before storing a new one (``hashes.py --write``)."""

from __future__ import annotations

import hashes
import pytest
from conftest import required_engine

#: the groups that run production engines
ENGINE_GROUPS = {"report"}


@pytest.mark.parametrize("group", list(hashes.GROUPS))
def test_behaviour_is_the_stored_behaviour(group: str) -> None:
    if group in ENGINE_GROUPS:
        from harness.engines.lammps.engine import find_lammps
        from harness.engines.liggghts.engine import find_addon

        required_engine(find_addon(), "build/addon/liggghts-attrition is missing")
        required_engine(find_lammps(), "no LAMMPS binary (lmp) was found", "installs lammps")
    expected = hashes.stored()[group]
    got = hashes.compute(group)
    assert hashes.differences(expected, got) == []


def test_a_changed_number_changes_a_digest(monkeypatch: pytest.MonkeyPatch) -> None:
    """The digests see the last bit: a converged outcome one ulp off is a difference."""
    import dataclasses
    import math

    from refmodel.integrate.modes import Converged

    real = Converged.outcome

    def nudged(self, case):  # type: ignore[no-untyped-def]
        out = real(self, case)
        return dataclasses.replace(out, restitution=math.nextafter(out.restitution, math.inf))

    monkeypatch.setattr(Converged, "outcome", nudged)
    diff = hashes.differences(hashes.stored()["converged"], hashes.compute("converged"))
    assert diff and all(line.split("/")[1].startswith("outcome") for line in diff)
