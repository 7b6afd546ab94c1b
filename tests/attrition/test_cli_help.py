"""Every command's help as the terminal shows it, and messages carrying user text.

The help of every command and subcommand (found by walking the click tree of
``attrition``, so a new command is covered without a change here) is rendered with
CliRunner at a fixed terminal width and held to its source: the docstring's paragraphs,
every option's and argument's help and, in a group's help, each command's first
paragraph (the source read from the typer apps: docstrings and ``help=``).

The messages are checked as a user meets them: the installed ``attrition`` run from a
shell, with files whose names or contents look like rich markup.
"""

from __future__ import annotations

import inspect
import os
import re
import shlex
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
import typer
import typer.main
from conftest import CASES
from typer.core import TyperGroup
from typer.models import ParameterInfo, TyperInfo
from typer.testing import CliRunner
from typer.utils import get_params_from_function

from attrition.cli import app

#: terminal widths the help is rendered at: a common one and one wide enough that most
#: paragraphs fit a line (a kept source line break then stands out)
WIDTHS = (100, 200)
#: the installed command, next to this interpreter (.venv/bin/attrition)
ATTRITION = Path(sys.executable).with_name("attrition")
#: an escape sequence (colours when FORCE_COLOR or GITHUB_ACTIONS makes rich a terminal)
ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")
#: a bracketed name of a source text: [[expect]], [a-z0-9_], [default: ...]
BRACKETED = re.compile(r"\[\[[^\[\]]*\]\]|\[[^\[\]]*\]")


@dataclass
class Source:
    """One command's help as its source writes it."""

    doc: str | None
    #: its parameters' help texts
    params: list[str] = field(default_factory=list)


def _param_helps(callback: Callable[..., Any]) -> list[str]:
    params = get_params_from_function(callback)
    return [
        p.default.help
        for p in params.values()
        if isinstance(p.default, ParameterInfo) and p.default.help
    ]


def typer_sources(
    typer_app: typer.Typer, path: tuple[str, ...] = ("attrition",)
) -> dict[tuple[str, ...], Source]:
    """The source help of every command under ``typer_app``, by command path."""
    found = {path: Source(typer.main.solve_typer_info_help(TyperInfo(typer_app)))}
    for info in typer_app.registered_commands:
        assert info.callback is not None
        name = info.name or typer.main.get_command_name(info.callback.__name__)
        doc = info.help if info.help is not None else inspect.getdoc(info.callback)
        found[(*path, name)] = Source(doc, _param_helps(info.callback))
    for group in typer_app.registered_groups:
        assert group.typer_instance is not None
        if isinstance(group.name, str):  # a named group: sweep
            inner = typer_sources(group.typer_instance, (*path, group.name))
            inner[(*path, group.name)] = Source(typer.main.solve_typer_info_help(group))
        else:  # added without a name: its commands join this group's
            inner = typer_sources(group.typer_instance, path)
            del inner[path]
        found |= inner
    return found


def walk(command: object, path: tuple[str, ...]) -> Iterator[tuple[str, ...]]:
    """The path of ``command`` and of every command under it, depth first."""
    yield path
    if isinstance(command, TyperGroup):
        for name, sub in command.commands.items():
            yield from walk(sub, (*path, name))


COMMANDS = list(walk(typer.main.get_command(app), ("attrition",)))
SOURCES = typer_sources(app)


def paragraphs(text: str | None) -> list[str]:
    """``text``'s paragraphs (split at blank lines), each with its whitespace collapsed;
    the lines of a paragraph marked with click's ``\\b`` (kept as written) one by one."""
    found: list[str] = []
    for p in re.split(r"\n[ \t]*\n", inspect.cleandoc(text or "")):
        lines = p.removeprefix("\b").splitlines() if p.startswith("\b") else [p]
        found += [" ".join(line.split()) for line in lines if line.strip()]
    return found


def rendered(path: tuple[str, ...], width: int) -> list[str]:
    """The lines of ``attrition ... --help`` in a terminal ``width`` columns wide."""
    result = CliRunner().invoke(app, [*path[1:], "--help"], env={"COLUMNS": str(width)})
    assert result.exit_code == 0, result.output
    lines = ANSI.sub("", result.output).splitlines()
    # rich pads every line to the width: another width (TERMINAL_WIDTH set) would
    # make the wrap rule below check the wrong geometry
    assert max(map(len, lines)) == width, f"rendered {max(map(len, lines))} columns wide"
    return lines


def _follow(lines: list[str], start: int, x: int, text: str, width: int) -> list[str] | None:
    """``text`` rendered from column ``x`` of line ``start`` on, in the lines below
    (continuation lines: blank left of ``x``): the breaks that split a line which had
    room for the next word; None if the lines do not read ``text``."""
    problems: list[str] = []
    pos = 0
    for k in range(start, len(lines)):
        line = lines[k]
        # where text ends: the right padding of the prose, or " │" of a panel
        bound = width - 2 if line.startswith("│") else width - 1
        if k > start and line[:x].replace("│", " ").strip():
            return None  # another row, or the prose's next paragraph
        segment = " ".join(line[x:bound].split())
        rest = text[pos:]
        if not segment:
            return None
        if len(rest) <= len(segment):  # text ends on this line (typer's [default: ...] after)
            ends = segment.startswith(rest) and segment[len(rest) : len(rest) + 1] in ("", " ")
            return problems if ends else None
        if not rest.startswith(segment):
            return None
        pos += len(segment)
        if text[pos] == " ":  # a break between words (else rich folded a long word)
            pos += 1
            word = text[pos:].split(" ")[0]
            end = len(line[:bound].rstrip())
            if end + 1 + len(word) <= bound:
                problems.append(f"{line[x:end]!r} is broken before {word!r}, which fits")
    return None


def placement(lines: list[str], text: str, width: int) -> list[str] | None:
    """Where ``lines`` read ``text`` (whitespace collapsed) whole: the unforced breaks
    of the best placement (none, if one has none); None if ``text`` is nowhere whole."""
    first = text.split(" ")[0]
    best: list[str] | None = None
    for k, line in enumerate(lines):
        for hit in re.finditer(re.escape(first), line):
            x = hit.start()
            if x > 0 and line[x - 1] not in " │":
                continue  # inside a word
            problems = _follow(lines, k, x, text, width)
            if problems is not None and (best is None or len(problems) < len(best)):
                best = problems
    return best


def shown_texts(path: tuple[str, ...]) -> list[str]:
    """Every source paragraph the help of ``path`` shows: its docstring's, its
    parameters', and for a group the first paragraph of each of its commands."""
    source = SOURCES[path]
    texts = paragraphs(source.doc) + [t for p in source.params for t in paragraphs(p)]
    for sub, sub_source in SOURCES.items():
        if sub[:-1] == path and sub_source.doc:
            texts.append(paragraphs(sub_source.doc)[0])
    return texts


def test_the_walk_finds_every_command_and_its_source() -> None:
    assert set(COMMANDS) == set(SOURCES)
    for nested in (("attrition", "check"), ("attrition", "sweep", "run")):
        assert nested in COMMANDS
    assert ("attrition", "sweep", "merge") in COMMANDS
    assert all(SOURCES[p].doc for p in COMMANDS), "a command without help"


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("path", COMMANDS, ids=" ".join)
def test_help_shows_every_bracketed_name(path: tuple[str, ...], width: int) -> None:
    """Every ``[...]`` and ``[[...]]`` of the source (docstring, parameters' help)
    appears in the help as written: rich markup must not take ``[[expect]]`` or
    ``[default: ...]`` for a tag. Compared without whitespace and panel borders, so
    that where a name is wrapped does not matter."""
    flat = re.sub(r"[\s│]", "", "".join(rendered(path, width)))
    source = SOURCES[path]
    for text in [source.doc or "", *source.params]:
        for name in BRACKETED.findall(text):
            assert re.sub(r"\s", "", name) in flat, f"{name} vanished from the help"


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("path", COMMANDS, ids=" ".join)
def test_help_renders_paragraphs_whole_and_rewrapped(path: tuple[str, ...], width: int) -> None:
    """Each source paragraph (docstring, parameters, a group's commands) is rendered
    whole, and wrapped only where the terminal makes it.

    Whole: some run of lines reads the paragraph, word for word, starting at one column
    (the prose's, or the help column of a panel's row) and continuing in lines blank to
    the left of it: nothing eaten (markup, an emoji code such as ``:A:``), nothing cut
    off. Wrapped by the terminal only: rich wraps greedily, so where a line of the
    paragraph ends before the next word, that word cannot have fitted: the line's text
    end, a space and the word must pass the right edge (the prose's right padding at
    width - 1, a panel's " │" at width - 2). A break that left room is a line break the
    source kept (its docstring's wrap); a paragraph marked ``\\b`` keeps its lines, each
    checked on its own."""
    lines = rendered(path, width)
    for text in shown_texts(path):
        problems = placement(lines, text, width)
        assert problems is not None, f"not shown whole at {width} columns: {text!r}"
        assert not problems, f"at {width} columns: {problems}"


# -- messages: user text as it is ----------------------------------------------------------


def attrition(*args: str | Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``attrition ARGS`` typed into a fresh shell (the installed command)."""
    assert ATTRITION.is_file(), f"{ATTRITION} is not installed (make setup)"
    env = {k: v for k, v in os.environ.items() if k not in ("TERMINAL_WIDTH", "FORCE_COLOR")}
    # wide enough that no message wraps: the assertions read whole lines
    env["COLUMNS"] = "300"
    line = shlex.join([str(ATTRITION), *map(str, args)])
    return subprocess.run(
        ["/bin/sh", "-c", line],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=300,
        check=False,
    )


def _bad_name_case(folder: Path) -> Path:
    path = folder / "bad_name.toml"
    path.write_text((CASES / "normal_pw.toml").read_text().replace('"normal_pw"', '"Bad-Name"'))
    return path


def test_run_refuses_a_bad_name_with_its_pattern_whole(tmp_path: Path) -> None:
    case = _bad_name_case(tmp_path)
    proc = attrition("run", case, "--out", tmp_path / "out", cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "^[a-z0-9_]+$" in proc.stderr
    assert f"{case}: name: String should match pattern '^[a-z0-9_]+$'" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_check_refuses_a_bad_name_with_its_pattern_whole(
    tmp_path: Path, liggghts_attrition: str
) -> None:
    # the engine is found before the case is read: the add-on must be there
    proc = attrition("check", _bad_name_case(tmp_path), cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "name: String should match pattern '^[a-z0-9_]+$'" in proc.stderr


def test_a_path_and_a_message_that_look_like_markup_print_as_they_are(tmp_path: Path) -> None:
    folder = tmp_path / "cases[red]"
    folder.mkdir()
    case = folder / "x[bold]:a:.toml"  # a tag and an emoji code rich would render
    text = (CASES / "normal_pw.toml").read_text()
    case.write_text(text.replace("[[particles]]\ntype = 1", "[[particles]]\ntype = 3"))
    want = f"{case}: particles[0].type: type 3 has no [materials] entry"
    proc = attrition("run", case, cwd=tmp_path)
    assert proc.returncode == 2 and want in proc.stderr, proc.stderr
    # the same refusal from sweep (refmodel.console.fail)
    proc = attrition("sweep", case, "--vary", "impact.speed=1,2", cwd=tmp_path)
    assert proc.returncode == 2 and f"error: {want}" in proc.stderr, proc.stderr
    # a value the user typed, quoted back
    proc = attrition("sweep", "normal_pw", "--vary", "impact.speed=[red]:a:", cwd=tmp_path)
    assert proc.returncode == 2 and "'[red]:a:' is not a list of numbers" in proc.stderr


def test_an_output_folder_that_looks_like_markup_is_printed_as_it_is(tmp_path: Path) -> None:
    # "wrote ..." is a plain string, printed as it is by the console itself
    out = tmp_path / "out[red]" / "run[bold]:a:"
    proc = attrition("run", CASES / "normal_pw.toml", "--out", out, "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert f"wrote {out / 'summary.json'}" in proc.stdout
