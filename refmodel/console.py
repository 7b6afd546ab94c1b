"""What every package's commands share (refmodel/cli.py, harness/cli/, service/cli.py
and attrition/cli.py): the typer app that renders help as written (Commands), the
consoles that print messages as they are, and the helpers that style and print with
them."""

from __future__ import annotations

import inspect
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, ProgressColumn, TextColumn, TimeRemainingColumn
from rich.text import Text
from typer.core import HAS_RICH, TyperArgument, TyperCommand, TyperGroup, TyperOption
from typer.models import CommandFunctionType

from refmodel.case.errors import CaseError
from refmodel.case.files import load_case
from refmodel.case.model import Case
from refmodel.study.sweep.expect import CONVERGED

T = TypeVar("T")

# -- help text: paragraphs, shown as written ----------------------------------------------

#: what rich reads as an emoji code (rich/_emoji_replace.py): ``:name:``, no space inside
_EMOJI_CODE = re.compile(r":\S*?:")


def _as_written(text: str) -> str:
    """Rich markup that renders as ``text`` itself: brackets escaped (``[[expect]]``,
    ``[a-z0-9_]``, ``[default: ...]``), and every ``:name:`` split by an empty tag after
    its first colon, because rich turns an emoji's name between colons into the emoji
    (the ``:A:`` of ``loguniform:A:B:N`` into a letter A in a red square) and has no
    escape for that."""
    cuts, pos = [0], 0
    while (code := _EMOJI_CODE.search(text, pos)) is not None:
        cuts.append(code.start() + 1)
        pos = code.end() - 1  # a code's closing colon may open the next one
    cuts.append(len(text))
    return "[none][/none]".join(escape(text[a:b]) for a, b in zip(cuts, cuts[1:], strict=False))


def help_text(text: str | None, markup: bool, option: bool = False) -> str | None:
    """``text`` (a docstring, or an ``option``'s help) as typer should get it: one line a
    paragraph, since a docstring's line breaks are where its source wraps, not where the
    reader's terminal does (typer keeps them in the commands list and in every paragraph
    but the first). A paragraph that starts with click's ``\\b`` keeps its lines (a list,
    an example). With ``markup`` (typer renders rich markup): every line as written
    (_as_written), never read as markup."""
    if not text:
        return text
    paragraphs = []
    for k, paragraph in enumerate(re.split(r"\n[ \t]*\n", inspect.cleandoc(text))):
        if paragraph.startswith("\b"):
            lines = [line.rstrip() for line in paragraph[1:].lstrip("\n").splitlines()]
            # typer keeps the lines behind the marker in an option's help and in a
            # command's first paragraph; the other paragraphs it prints as they are (and
            # the marker as an empty line); click (no markup) reads it everywhere
            marker = not markup or option or k == 0
        else:
            lines = [" ".join(line.strip() for line in paragraph.splitlines())]
            marker = False
        body = "\n".join(map(_as_written, lines) if markup else lines)
        paragraphs.append("\b\n" + body if marker else body)
    return "\n\n".join(paragraphs)


class _HelpAsWritten:
    """Rewrites a typer command's help, short help, epilog and parameters' help with
    help_text when it is built; typer then renders paragraphs, and brackets as written."""

    help: str | None
    short_help: str | None
    epilog: str | None
    params: list[Any]
    rich_markup_mode: Any

    def _rewrite_help(self) -> None:
        # as typer decides at render time: rich markup unless rich is off or the mode is not
        markup = HAS_RICH and self.rich_markup_mode == "rich"
        self.help = help_text(self.help, markup)
        self.short_help = help_text(self.short_help, markup)
        self.epilog = help_text(self.epilog, markup)
        for param in self.params:
            if isinstance(param, TyperOption | TyperArgument):
                param.help = help_text(param.help, markup, option=True)


class HelpCommand(_HelpAsWritten, TyperCommand):
    """A command whose help typer renders as written (_HelpAsWritten)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._rewrite_help()


class HelpGroup(_HelpAsWritten, TyperGroup):
    """A group of commands whose own help typer renders as written (_HelpAsWritten);
    its commands are HelpCommand or HelpGroup (Commands builds them so)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._rewrite_help()


class Commands(typer.Typer):
    """The typer app of every package's commands (and of ``attrition`` itself): groups
    are HelpGroup and commands HelpCommand (a ``cls`` given must derive from them), so
    that every help is rendered the same way, as written."""

    def __init__(self, *, cls: type[HelpGroup] = HelpGroup, **kwargs: Any) -> None:
        super().__init__(cls=cls, **kwargs)

    def command(
        self, name: str | None = None, *, cls: type[TyperCommand] | None = None, **kwargs: Any
    ) -> Callable[[CommandFunctionType], CommandFunctionType]:
        return super().command(name, cls=cls or HelpCommand, **kwargs)


# -- the consoles: what a message carries is shown as it is -----------------------------

#: stdout and stderr of every command; no markup and no emoji codes, so that an error's
#: text, a case's name, a path or a value prints as it is (a case name's pattern
#: ``^[a-z0-9_]+$``, ``[materials]``); our own styling is Text (error, warning, verdict)
console = Console(markup=False, emoji=False)
err_console = Console(stderr=True, markup=False, emoji=False)


def error(message: object, label: str = "error:", soft_wrap: bool = False) -> None:
    """``label message`` on stderr, the label in red."""
    err_console.print(Text.assemble((label, "red"), " ", str(message)), soft_wrap=soft_wrap)


def warning(message: object, to: Console = err_console) -> None:
    """``warning: message`` on ``to`` (stderr), the label in yellow."""
    to.print(Text.assemble(("warning:", "yellow"), " ", str(message)), soft_wrap=True)


def verdict(passed: bool) -> Text:
    """pass in green or FAIL in red."""
    return Text("pass", style="green") if passed else Text("FAIL", style="red")


def table_title(*parts: str | Text) -> Text:
    """A table's title from plain and styled parts, in the style rich gives a str title."""
    return Text.assemble(*parts, style="table.title")


def description_column() -> TextColumn:
    """A progress bar's column of its task's description (case names, statuses), as it is."""
    return TextColumn("{task.description}", markup=False)


def progress_bar(title: str, unit: str, quiet: bool, last: ProgressColumn) -> Progress:
    """A progress bar on stderr, gone when done: ``title``, the bar, done/total ``unit``."""
    # a column's text is a format string: a title's braces (a file's name) stay braces
    literal = title.replace("{", "{{").replace("}", "}}")
    return Progress(
        TextColumn(literal, style="bold", markup=False),
        BarColumn(),
        TextColumn(f"{{task.completed}}/{{task.total}} {unit}"),
        last,
        console=err_console,
        disable=quiet,
        transient=True,
    )


def load_or_exit(path: Path) -> Case:
    """The case in ``path``; if it is invalid, its errors on stderr and exit status 2."""
    try:
        return load_case(path)
    except CaseError as err:
        err_console.print(Text.assemble(("invalid case", "red"), "\n", str(err)))
        raise typer.Exit(2) from None


def with_steps(title: str, quiet: bool, work: Callable[[Callable[[int, int], None]], T]) -> T:
    """``work(tick)`` under a progress bar of steps that ``tick(step, steps)`` moves."""
    with progress_bar(title, "steps", quiet, TimeRemainingColumn()) as bar:
        task = bar.add_task("run")
        return work(lambda step, steps: bar.update(task, completed=step, total=steps))


def fail(message: object, soft_wrap: bool = False) -> typer.Exit:
    """``error: message`` on stderr, and the exit (status 2, bad arguments) to raise."""
    error(message, soft_wrap=soft_wrap)
    return typer.Exit(2)


def print_expectations(records: list[dict[str, Any]]) -> int:
    """One line a sweep [[expect]] entry (refmodel.study.sweep.expect); how many fail."""
    for r in records:
        of = f" of particle {r['particle']}" if "particle" in r else ""
        worst = (
            f", worst {r['worst']:.2g} of the allowed error (member {r['worst_member']})"
            if r["applied"]
            else ""
        )
        few = f", needs {r['at_least']}" if r["applied"] + r["unavailable"] < r["at_least"] else ""
        mute = f", {r['unavailable']} not given by the engine" if r["unavailable"] else ""
        first = f"; first failure {r['first_failure']}" if r["first_failure"] else ""
        held_to = r.get("closed_form", CONVERGED)
        console.print(
            Text.assemble(
                verdict(r["passed"]),
                f" {r['quantity']}{of} = {held_to}: {r['applied']} members"
                f"{mute}{few}{worst}{first}",
            ),
            soft_wrap=True,
        )
    return sum(not r["passed"] for r in records)
