"""The planted defects of ``make mutants`` (tests/mutants/*.toml, run by
tests/mutants/run.py) cannot rot unseen: every entry is well-formed, its ``old`` text is
in its file exactly once (a change to the code that moves it fails here, not at the next
``make mutants``), its name is its own, and each test it names is one pytest collects.
Running the mutants themselves is ``make mutants``' job (minutes, not for ``make test``)."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest
from conftest import ROOT

HERE = Path(__file__).resolve().parent


def _runner() -> ModuleType:
    spec = importlib.util.spec_from_file_location("mutants_run", HERE / "run.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve their module by name
    spec.loader.exec_module(module)
    return module


run = _runner()


def test_every_mutant_is_well_formed() -> None:
    mutants = run.load()
    assert mutants, "no [[mutant]] in tests/mutants/*.toml"
    assert run.problems(mutants) == []


def test_each_named_test_is_collected() -> None:
    """Each node id of a mutant's ``tests`` is a test pytest collects (a file, a test,
    or a test whose parametrisations are all meant)."""
    nodes = sorted({t for m in run.load() for t in m.tests})
    files = sorted({n.split("::", 1)[0] for n in nodes})
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-o", "addopts=", "--collect-only", "-q"]
        + ["-p", "no:cacheprovider", *files],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    collected = {line.strip() for line in proc.stdout.splitlines() if "::" in line}

    def found(node: str) -> bool:
        return node in collected or any(
            c.startswith(node + "[") or c.startswith(node + "::") for c in collected
        )

    assert [n for n in nodes if not found(n)] == []


def test_a_moved_text_is_found(tmp_path: Path) -> None:
    """The checks above can fail: an ``old`` that is absent, or there twice, a name used
    twice and a test file that does not exist are each reported."""
    (tmp_path / "a.py").write_text("x = 1\nx = 1\ny = 2\n")
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "test_a.py").write_text("def test_a(): pass\n")
    (tmp_path / "m.toml").write_text(
        "\n".join(
            f'[[mutant]]\nname = "{name}"\nfile = "a.py"\nold = "{old}"\nnew = "z"\n'
            f'tests = ["{test}"]\nwhy = "-"\n'
            for name, old, test in (
                ("absent", "w = 3", "tests/test_a.py::test_a"),
                ("twice", "x = 1", "tests/test_a.py::test_a"),
                ("fine", "y = 2", "tests/test_b.py::test_b"),
                ("fine", "y = 2", "tests/test_a.py::test_a"),
            )
        )
    )
    found = run.problems(run.load(tmp_path), root=tmp_path)
    assert len(found) == 4, found
    assert "old occurs 0 times" in found[0] and "old occurs 2 times" in found[1]
    assert "tests/test_b.py" in found[2] and "also used" in found[3]


def test_a_mutant_is_planted_once() -> None:
    m = run.Mutant("n", "f.py", "a", "b", ("t",), "-", "m.toml")
    assert run.mutate("xa", m) == "xb"
    with pytest.raises(ValueError, match="2 times"):
        run.mutate("aa", m)


def test_every_cpp_mutant_builds_the_addon_in_its_copy() -> None:
    """A mutant of C++ (or of the add-on's CMakeLists) is one whose copy builds the
    add-on: run against the original's build/ it would pass its guard unmutated and
    survive (the species-mass mutant of issue21.toml did, pytest exit 0)."""
    mutants = run.load()
    cpp = [m for m in mutants if m.file.endswith((".h", ".cpp", "CMakeLists.txt"))]
    assert cpp, "no C++ mutant: this test would prove nothing"
    assert [m.name for m in cpp if not run.needs_addon(m)] == []
    assert not any(run.needs_addon(m) for m in mutants if m.file.endswith(".py"))


def test_the_copys_addon_is_the_one_its_tests_find(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The environment a C++ mutant's tests run in names the copy's add-on, and the
    harness' find_addon takes it before the checkout's build/addon."""
    from harness.engines.liggghts.engine import ADDON_BUILT, find_addon

    binary = tmp_path / "build" / "addon" / "liggghts-attrition"
    binary.parent.mkdir(parents=True)
    binary.write_text("#!/bin/sh\n")
    binary.chmod(0o755)
    env = run.environment(tmp_path, binary)
    assert env["LIGGGHTS_ATTRITION"] == str(binary)
    # a Python mutant's copy keeps whatever add-on this environment names
    assert run.environment(tmp_path).get("LIGGGHTS_ATTRITION") == os.environ.get(
        "LIGGGHTS_ATTRITION"
    )
    monkeypatch.setenv("LIGGGHTS_ATTRITION", env["LIGGGHTS_ATTRITION"])
    assert find_addon() == str(binary) != str(ADDON_BUILT)
    assert run.ADDON_BINARY.as_posix() == ADDON_BUILT.relative_to(ROOT).as_posix()
