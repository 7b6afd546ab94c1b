"""Shared helpers: bundled cases as dicts, variants of them, and runs."""

from __future__ import annotations

import copy
import functools
import os
import tomllib
from pathlib import Path
from typing import Any

import pytest

from refmodel.case import Case, parse_case
from refmodel.integrate import Result, run_case

ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "cases"


def case_dict(name: str) -> dict[str, Any]:
    """A bundled case as a plain mapping, to be varied by a test."""
    with open(CASES / f"{name}.toml", "rb") as fh:
        return tomllib.load(fh)


def variant(name: str, **changes: Any) -> Case:
    """A bundled case with dotted-path changes, e.g. ``**{"contact.settings.useForceLimit": "on"}``.

    A path ending in ``[k]`` indexes a list; the value ``None`` deletes the key."""
    data = copy.deepcopy(case_dict(name))
    for path, value in changes.items():
        node: Any = data
        parts = path.split(".")
        for part in parts[:-1]:
            node = _step(node, part)
        last = parts[-1]
        if value is None:
            del node[last]
        else:
            node[last] = value
    return parse_case(data, name)


def _step(node: Any, part: str) -> Any:
    if part.endswith("]"):
        key, index = part[:-1].split("[")
        return node[key][int(index)]
    return node.setdefault(part, {})


@functools.cache
def run_named(name: str) -> Result:
    """A bundled case, run once per test process (tests only read the result)."""
    return run_case(variant(name), diagnostics=True)


def _required(binary: str | None, missing: str) -> str:
    """``binary``; if absent, a failure with REQUIRE_LIGGGHTS=1 (as in CI), else a skip."""
    if binary is None:
        if os.environ.get("REQUIRE_LIGGGHTS") == "1":
            pytest.fail(f"REQUIRE_LIGGGHTS=1 but {missing}; make setup installs and builds it")
        pytest.skip(f"{missing} (set REQUIRE_LIGGGHTS=1 to make this a failure)")
    return binary


@pytest.fixture(scope="session")
def liggghts() -> str:
    """The stock LIGGGHTS binary."""
    from harness.engine import find_liggghts

    return _required(find_liggghts(), "no LIGGGHTS binary was found")


@pytest.fixture(scope="session")
def liggghts_attrition() -> str:
    """The add-on launcher built by make setup (build/addon/liggghts-attrition)."""
    from harness.engine import find_addon

    return _required(find_addon(), "build/addon/liggghts-attrition is missing")
