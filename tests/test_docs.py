"""The docs name only what exists: every path and every module of the kit that a
Markdown page under docs/, the README or another README of the repository puts in
backticks is there. A path is checked when its first part is a top-level entry of the
repository (``refmodel/case/model.py``, ``tests/``, ``cases/sweeps/*.toml``, ``x.py::name``
too); generated folders (``out/``, ``build/``) and other projects' files
(``src/GRANULAR/pair_granular.cpp``, ``/usr/bin/lmp``) are not. A dotted name of the
kit's packages (``refmodel.integrate.runner.run_case``) must import: a module, then
attributes of it."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest
from conftest import ROOT

#: the pages read: every Markdown file under docs/, and the READMEs
PAGES = sorted(
    {*(ROOT / "docs").rglob("*.md"), *ROOT.glob("*.md"), *ROOT.glob("*/README.md")}
    | set((ROOT / "harness").rglob("README.md"))
)
#: the kit's packages, whose dotted names are checked
PACKAGES = ("refmodel", "harness", "service", "attrition", "bench", "notebooks")
#: top-level folders that hold what a run writes, not what the repository holds
GENERATED = ("out", "build", ".venv")
#: names that look like paths of the repository and are not: LIGGGHTS' fix styles
STYLES = {"attrition/step"}
#: file endings: ``attrition.png`` is a file a run writes, not a module of ``attrition``
FILE_ENDINGS = ("png", "json", "csv", "md", "toml", "py", "txt", "html", "ipynb", "xml")
CODE_SPAN = re.compile(r"`([^`\n]+)`")
DOTTED = re.compile(r"^(?:" + "|".join(PACKAGES) + r")(?:\.[A-Za-z_][A-Za-z0-9_]*)+$")
PATHLIKE = re.compile(r"^[A-Za-z0-9_.*/<>\[\]-]+(?:::[A-Za-z0-9_\[\]-]+)?$")


def _repository_entries() -> set[str]:
    return {p.name for p in ROOT.iterdir() if not p.name.startswith(".")} - set(GENERATED)


def named_paths(text: str) -> list[str]:
    """The paths of the repository that ``text`` names in backticks."""
    entries = _repository_entries()
    found = []
    for span in CODE_SPAN.findall(text):
        span = span.strip().rstrip(".,;:")
        if "/" not in span or not PATHLIKE.match(span) or span.startswith("/") or span in STYLES:
            continue
        if span.split("/")[0] in entries:
            found.append(span)
    return found


def named_modules(text: str) -> list[str]:
    """The dotted names of the kit's packages that ``text`` puts in backticks."""
    spans = (span.strip() for span in CODE_SPAN.findall(text))
    return [s for s in spans if DOTTED.match(s) and s.rsplit(".", 1)[1] not in FILE_ENDINGS]


def exists(path: str) -> bool:
    """Whether the repository holds ``path``: a file or folder, a glob that matches
    (``<name>`` is any name), or ``FILE::name`` a file that defines ``name``."""
    path, _, name = path.partition("::")
    pattern = re.sub(r"<[^>]*>", "*", path.rstrip("/"))
    matches = list(ROOT.glob(pattern)) if any(c in pattern for c in "*[") else [ROOT / pattern]
    matches = [m for m in matches if m.exists()]
    if not matches or not name:
        return bool(matches)
    return any(re.search(rf"\b(def|class) {re.escape(name)}\b", m.read_text()) for m in matches)


def imports(dotted: str) -> bool:
    """Whether ``dotted`` is a module of the kit, or a module and attributes of it."""
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for attr in parts[k:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_path_a_page_names_exists(page: Path) -> None:
    text = page.read_text(encoding="utf-8")
    missing = sorted({p for p in named_paths(text) if not exists(p)})
    assert not missing, f"{page.relative_to(ROOT)} names what is not there: {missing}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_module_a_page_names_imports(page: Path) -> None:
    text = page.read_text(encoding="utf-8")
    missing = sorted({m for m in named_modules(text) if not imports(m)})
    assert not missing, f"{page.relative_to(ROOT)} names modules that do not import: {missing}"


def test_the_checks_see_what_is_missing() -> None:
    text = (
        "`refmodel/case/model.py` `refmodel/case.py` `cases/sweeps/*.toml` `cases/nope/*.toml` "
        "`out/report/report.json` `src/GRANULAR/pair_granular.cpp` `tests/conftest.py::variant` "
        "`tests/conftest.py::nothing_of_that_name` `refmodel.integrate.runner.run_case` "
        "`refmodel.integrate.run_case` `refmodel.modes`"
    )
    paths = named_paths(text)
    assert "out/report/report.json" not in paths and "src/GRANULAR/pair_granular.cpp" not in paths
    assert [p for p in paths if not exists(p)] == [
        "refmodel/case.py",
        "cases/nope/*.toml",
        "tests/conftest.py::nothing_of_that_name",
    ]
    assert [m for m in named_modules(text) if not imports(m)] == [
        "refmodel.integrate.run_case",
        "refmodel.modes",
    ]
