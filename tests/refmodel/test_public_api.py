"""The public API (refmodel/__init__.py): its docstring's example runs as written, and
every name of ``__all__`` is there."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import refmodel


def test_every_public_name_is_there() -> None:
    missing = [name for name in refmodel.__all__ if not hasattr(refmodel, name)]
    assert missing == []


def test_the_docstring_example_runs(tmp_path: Path) -> None:
    block = re.search(r"::\n\n((?:    .*\n|\n)+)", refmodel.__doc__ or "")
    assert block is not None
    code = "\n".join(line[4:] for line in block.group(1).splitlines())
    names: dict[str, object] = {"out": str(tmp_path)}
    exec(compile(code, "refmodel.__doc__", "exec"), names)
    assert (tmp_path / "angles" / "sweep.csv").exists()
    outcome, exact = names["outcome"], names["exact"]
    assert isinstance(outcome, refmodel.ContactOutcome)
    assert isinstance(exact, refmodel.ContactOutcome)
    # the case's step resolves the contact to 4.7e-5 of the converged restitution
    assert outcome.restitution == pytest.approx(exact.restitution, rel=1e-4)
    assert exact.restitution == pytest.approx(0.7, rel=1e-12)  # its coefficientRestitution
    # Ghadiri & Zhang by hand: alpha_e u^2 rho d
    assert names["xi"] == pytest.approx(1e-9 * 2.0**2 * 2500.0 * 1e-3, rel=1e-15)
