"""Every reading R1..R17 of docs/model.md is held by a test marked with it, e.g.
``@pytest.mark.rule("R5")``; every mark names a reading that exists; and the tests
docs/model.md names exist (those named under a reading carry its mark).

This is a static scan: the readings are the ``### Rn.`` headings of docs/model.md and
the marks are read from the test files with ``ast``. The answer is then the same
whether the suite runs whole, in part (``-k``, one file) or spread over workers
(``-n 2``): a collection hook would see only the tests its own process collected. A
mark must be written ``pytest.mark.rule("R1", ...)`` with string literals (on a test,
a class, ``pytestmark`` or a ``pytest.param``), so that the scan sees every one."""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from typing import TypeGuard

import pytest
from conftest import ROOT

MODEL = ROOT / "docs" / "model.md"
TESTS = ROOT / "tests"
HEADING = re.compile(r"^### (R\d+)\. ", re.M)


@dataclass(frozen=True)
class Mark:
    """One ``pytest.mark.rule(...)`` in a test file."""

    where: str  # file:line
    test: str | None  # the test function it marks; None for a module or class mark
    readings: tuple[str, ...]
    problem: str | None = None  # why the scan cannot read it, if it cannot


def readings(text: str) -> dict[str, str]:
    """Each reading's name (``R1``) and its section of docs/model.md: from its
    ``### Rn.`` heading to the next heading."""
    found: dict[str, str] = {}
    for match in HEADING.finditer(text):
        rest = text[match.end() :]
        end = re.search(r"^#{1,3} ", rest, re.M)
        found[match.group(1)] = rest[: end.start() if end else len(rest)]
    return found


def _is_rule(node: ast.AST) -> TypeGuard[ast.Attribute]:
    """``pytest.mark.rule`` or ``mark.rule`` (the attribute, called or not)."""
    return (
        isinstance(node, ast.Attribute)
        and node.attr == "rule"
        and ast.unparse(node.value) in ("pytest.mark", "mark")
    )


def marks_in(source: str, name: str) -> list[Mark]:
    """Every rule mark in one test file's ``source``; ``name`` labels them."""
    tree = ast.parse(source)
    owner: dict[int, str] = {}  # id of a node inside a test's decorators -> the test
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            for deco in node.decorator_list:
                for sub in ast.walk(deco):
                    owner[id(sub)] = node.name
    calls = {id(n.func): n for n in ast.walk(tree) if isinstance(n, ast.Call)}
    found = []
    for node in ast.walk(tree):
        if not _is_rule(node):
            continue
        where = f"{name}:{node.lineno}"
        call = calls.get(id(node))
        if call is None:
            found.append(Mark(where, None, (), "pytest.mark.rule used without a call"))
            continue
        args = [a.value if isinstance(a, ast.Constant) else None for a in call.args]
        if call.keywords or not args or not all(isinstance(a, str) for a in args):
            found.append(Mark(where, None, (), "arguments must be string literals"))
            continue
        found.append(Mark(where, owner.get(id(call)), tuple(str(a) for a in args)))
    return found


def all_marks() -> list[Mark]:
    return [
        m
        for path in sorted(TESTS.rglob("test_*.py"))
        for m in marks_in(path.read_text(encoding="utf-8"), path.name)
    ]


def defined_tests() -> dict[str, set[str]]:
    """Test function name -> the files that define one of that name."""
    names: dict[str, set[str]] = {}
    for path in sorted(TESTS.rglob("test_*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef) and node.name.startswith("test_"):
                names.setdefault(node.name, set()).add(path.name)
    return names


def unmarked(names: dict[str, str], marks: list[Mark]) -> list[str]:
    """The readings no mark names."""
    marked = {r for m in marks for r in m.readings}
    return [r for r in names if r not in marked]


def unknown(names: dict[str, str], marks: list[Mark]) -> list[str]:
    """Marks the scan cannot read, or that name a reading docs/model.md does not have."""
    bad = [f"{m.where}: {m.problem}" for m in marks if m.problem]
    bad += [
        f"{m.where}: {r} is not a reading of docs/model.md"
        for m in marks
        for r in m.readings
        if r not in names
    ]
    return bad


def named_tests(section: str) -> list[str]:
    """The test functions a section of docs/model.md names in backticks."""
    spans = re.findall(r"`([^`]+)`", section)
    return [m.group(1) for s in spans if (m := re.fullmatch(r"(?:\S+::)?(test_\w+)", s))]


# -- the checks on the real suite ------------------------------------------------------


def test_the_readings_are_r1_to_r17() -> None:
    names = list(readings(MODEL.read_text(encoding="utf-8")))
    assert names == [f"R{k}" for k in range(1, len(names) + 1)], names
    assert len(names) >= 17


def test_every_reading_has_a_marked_test() -> None:
    names = readings(MODEL.read_text(encoding="utf-8"))
    marks = all_marks()
    assert unmarked(names, marks) == [], "readings without a test marked pytest.mark.rule"
    # and the marks are on tests (a module's or class's mark is its tests')
    defined = defined_tests()
    for m in marks:
        assert m.test is None or m.test in defined, m


def test_every_mark_names_a_reading() -> None:
    names = readings(MODEL.read_text(encoding="utf-8"))
    assert unknown(names, all_marks()) == []


def test_the_tests_docs_model_names_exist_and_carry_their_reading() -> None:
    text = MODEL.read_text(encoding="utf-8")
    defined = defined_tests()
    for name in named_tests(text):
        assert name in defined, f"docs/model.md names {name}, which no test file defines"
    for path in re.findall(r"`(tests/[\w/]+\.py)(?:::\w+)?`", text):
        assert (ROOT / path).is_file(), f"docs/model.md names {path}, which does not exist"
    marked: dict[str, set[str]] = {}
    for m in all_marks():
        if m.test is not None:
            marked.setdefault(m.test, set()).update(m.readings)
    for reading, section in readings(text).items():
        for name in named_tests(section):
            assert reading in marked.get(name, set()), (
                f'docs/model.md names {name} under {reading}; mark it pytest.mark.rule("{reading}")'
            )


# -- the checks themselves, on made-up documents and test files --------------------------

DOC = """# Model
### R1. One
Test: `test_one`.
### R2. Two
Tests: `tests/test_x.py::test_two`, `test_one`.
### R3. Three
## Other
`test_not_under_a_reading`
"""

SOURCE = """
import pytest
from pytest import mark

pytestmark = pytest.mark.rule("R3")

@pytest.mark.rule("R1", "R2")
def test_one(): ...

@pytest.mark.parametrize("x", [pytest.param(1, marks=mark.rule("R9"))])
def test_two(x): ...

NAMES = ("R2",)

@pytest.mark.rule(*NAMES)
def test_three(): ...

rule = pytest.mark.rule
"""


def test_the_scan_reads_headings_sections_and_named_tests() -> None:
    found = readings(DOC)
    assert list(found) == ["R1", "R2", "R3"]
    assert named_tests(found["R1"]) == ["test_one"]
    assert named_tests(found["R2"]) == ["test_two", "test_one"]
    assert named_tests(found["R3"]) == []  # the section ends at the next heading


def test_the_scan_finds_every_kind_of_mark_and_refuses_what_it_cannot_read() -> None:
    marks = marks_in(SOURCE, "t.py")
    readable = [(m.test, m.readings) for m in marks if m.problem is None]
    assert sorted(readable, key=str) == sorted(
        [(None, ("R3",)), ("test_one", ("R1", "R2")), ("test_two", ("R9",))], key=str
    )
    problems = sorted(m.problem for m in marks if m.problem)
    assert problems == ["arguments must be string literals", "pytest.mark.rule used without a call"]


@pytest.mark.parametrize(
    ("source", "missing", "bad"),
    [
        ('@pytest.mark.rule("R1", "R2", "R3")\ndef test_a(): ...', [], []),
        ('@pytest.mark.rule("R1", "R3")\ndef test_a(): ...', ["R2"], []),
        ('@pytest.mark.rule("R1", "R2", "R3", "R4")\ndef test_a(): ...', [], ["R4"]),
        ('@pytest.mark.rule("R1", "R2", "R3", "r3")\ndef test_a(): ...', [], ["r3"]),
        ("def test_a(): ...", ["R1", "R2", "R3"], []),
    ],
    ids=["all-marked", "one-missing", "unknown-reading", "misspelt-reading", "no-marks"],
)
def test_the_checks_fail_on_a_missing_or_unknown_reading(
    source: str, missing: list[str], bad: list[str]
) -> None:
    names = readings(DOC)
    marks = marks_in("import pytest\n" + source, "t.py")
    assert unmarked(names, marks) == missing
    problems = unknown(names, marks)
    assert len(problems) == len(bad)
    for name, problem in zip(bad, problems, strict=True):
        assert f"{name} is not a reading" in problem
