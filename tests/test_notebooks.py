"""The teaching notebooks (notebooks/, issue 13): each runs in a fresh kernel without an
error within its time, and has the parts every notebook must have.

The conventions the structure tests hold a notebook to (jupytext percent format):

- a markdown cell with a ``## Learning goals`` heading;
- at least two plots: ``image/png`` outputs once executed;
- at least one exercise: a markdown cell with a heading ``### Exercise ...``, then a code
  cell (the worked answer a student replaces), then a code cell whose first line starts
  with ``# check``, holding ``assert`` statements;
- closing assertions: the last code cell holds ``assert`` statements, under a markdown
  heading ``## Closing assertions``. They hold the runs against closed forms or the
  converged mode; the notebooks are kept without outputs, so nothing saved is compared.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import jupytext
import nbformat
import pytest

from notebooks.execute import (
    THREAD_VARIABLES,
    TIME_LIMIT_S,
    execute,
    notebook_paths,
    to_html,
)

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = notebook_paths()
IDS = [p.stem for p in NOTEBOOKS]

_EXERCISE = re.compile(r"^#{2,4}\s*Exercise\b", re.MULTILINE)
_ASSERT = re.compile(r"^\s*assert\b", re.MULTILINE)


@pytest.fixture(params=NOTEBOOKS, ids=IDS)
def source(request: pytest.FixtureRequest) -> nbformat.NotebookNode:
    """Each notebook as jupytext reads it (no outputs)."""
    return jupytext.read(request.param)


def test_there_are_notebooks() -> None:
    assert NOTEBOOKS, "no notebooks/NN_*.py"


def test_no_ipynb_tracked() -> None:
    tracked = subprocess.run(
        ["git", "ls-files", "*.ipynb"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    assert tracked == [], f"notebooks are kept as jupytext .py only; tracked: {tracked}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_runs_with_plots_within_time_limit(path: Path) -> None:
    """Executed once (so in one worker): no cell fails (execute raises), within the
    time limit, with at least two plots, and its HTML loads nothing remote."""
    done = execute(path)
    assert done.seconds < TIME_LIMIT_S, f"{path.name}: {done.seconds:.1f} s"
    images = sum(
        "image/png" in out.get("data", {}) for c in _code(done.notebook) for out in c.outputs
    )
    assert images >= 2, f"{path.name}: {images} plots"
    html = to_html(done.notebook)
    remote = re.findall(r"""(?:src|href)\s*=\s*["'](?:https?:)?//[^"']+""", html)
    assert remote == [], remote
    assert html.count("data:image/png;base64,") >= 2  # the plots are embedded


def test_kernel_is_isolated_and_single_threaded(tmp_path: Path) -> None:
    """The kernel runs this interpreter, in the temporary Jupyter directories, with one
    thread and the headless inline backend."""
    probe = nbformat.v4.new_notebook()
    probe.cells = [
        nbformat.v4.new_code_cell(
            "import os, sys, matplotlib\n"
            "print(sys.executable)\n"
            f"print([os.environ[n] for n in {list(THREAD_VARIABLES)!r}])\n"
            "print(os.environ['JUPYTER_DATA_DIR'], os.environ['IPYTHONDIR'])\n"
            "print(matplotlib.get_backend())"
        )
    ]
    path = tmp_path / "probe.ipynb"
    nbformat.write(probe, path)
    lines = execute(path).notebook.cells[0].outputs[0]["text"].splitlines()
    assert lines[0] == sys.executable
    assert lines[1] == str(["1"] * len(THREAD_VARIABLES))
    assert all("attrition-nb-" in d for d in lines[2].split())
    assert "inline" in lines[3]


def _code(nb: nbformat.NotebookNode) -> list[nbformat.NotebookNode]:
    return [c for c in nb.cells if c.cell_type == "code"]


def test_has_learning_goals(source: nbformat.NotebookNode) -> None:
    assert any(
        c.cell_type == "markdown" and re.search(r"^##\s*Learning goals", c.source, re.M)
        for c in source.cells
    )


def test_has_exercises_with_checks(source: nbformat.NotebookNode) -> None:
    cells = source.cells
    found = 0
    for k, cell in enumerate(cells):
        if cell.cell_type != "markdown" or not _EXERCISE.search(cell.source):
            continue
        following = [c for c in cells[k + 1 :] if c.cell_type == "code"][:2]
        assert len(following) == 2, f"exercise at cell {k}: needs an answer and a check cell"
        answer, check = following
        assert not answer.source.startswith("# check"), f"exercise at cell {k}: no answer cell"
        assert check.source.startswith("# check"), f"exercise at cell {k}: no # check cell"
        assert _ASSERT.search(check.source), f"exercise at cell {k}: its check asserts nothing"
        found += 1
    assert 1 <= found <= 3, f"{found} exercises (one to three)"


def test_closes_with_assertions(source: nbformat.NotebookNode) -> None:
    cells = source.cells
    last = _code(source)[-1]
    assert len(_ASSERT.findall(last.source)) >= 2
    k = cells.index(last)
    heading = [c for c in cells[:k] if c.cell_type == "markdown"][-1]
    assert re.search(r"^##\s*Closing assertions", heading.source, re.M)
