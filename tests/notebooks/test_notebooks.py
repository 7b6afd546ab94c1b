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
  converged mode; the notebooks are kept without outputs, so nothing saved is compared;
- imports of installed packages only (refmodel, harness, numpy, ...), nothing of the
  ``notebooks/`` folder: ``make lab`` runs the kernel in ``notebooks/`` with no
  ``PYTHONPATH``, where there is no package ``notebooks``. The notebooks are executed
  the same way (notebooks/execute.py), so such an import fails here too.
"""

from __future__ import annotations

import ast
import copy
import functools
import io
import json
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import jupytext
import nbformat
import numpy as np
import pytest

from notebooks.execute import (
    KERNEL_CWD,
    THREAD_VARIABLES,
    TIME_LIMIT_S,
    Executed,
    execute,
    index_html,
    kernel_env,
    launch_env,
    notebook_paths,
    to_html,
)

ROOT = Path(__file__).resolve().parents[2]
FOLDER = ROOT / "notebooks"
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
    done = _executed(path)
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


def test_kernel_runs_as_make_lab_does(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The kernel runs in notebooks/ (JupyterLab's --notebook-dir) with no PYTHONPATH,
    even when the caller has one holding the checkout's root: the package ``notebooks``
    cannot be imported there, the installed ones can."""
    assert KERNEL_CWD == FOLDER
    assert "PYTHONPATH" not in kernel_env()
    assert launch_env({"PYTHONPATH": str(ROOT), "HOME": "/h"}) == {"HOME": "/h"}
    monkeypatch.setenv("PYTHONPATH", str(ROOT))  # as a shell or a test runner might
    probe = nbformat.v4.new_notebook()
    probe.cells = [
        nbformat.v4.new_code_cell(
            "import importlib.util, json, os, sys\n"
            "found = lambda name: importlib.util.find_spec(name) is not None\n"
            "print(json.dumps({\n"
            "    'cwd': os.getcwd(),\n"
            "    'pythonpath': os.environ.get('PYTHONPATH'),\n"
            "    'path': sys.path,\n"
            "    'notebooks': found('notebooks'),\n"
            "    'installed': [found(n) for n in ('refmodel', 'harness', 'service', 'numpy')],\n"
            "}))"
        )
    ]
    path = tmp_path / "probe.ipynb"
    nbformat.write(probe, path)
    seen = json.loads(execute(path).notebook.cells[0].outputs[0]["text"])
    cwd = Path(seen["cwd"])
    assert cwd == FOLDER
    assert seen["pythonpath"] is None
    # relative entries ('' is the working directory) are relative to the kernel's
    assert ROOT not in {(cwd / entry).resolve() for entry in seen["path"]}, seen["path"]
    assert seen["notebooks"] is False
    assert seen["installed"] == [True] * 4


def _local_modules() -> set[str]:
    """The names under which something of notebooks/ could be imported: ``notebooks``
    itself and each module and package in the folder (the kernel's working directory,
    so on its sys.path under make lab)."""
    names = {"notebooks"}
    for entry in FOLDER.iterdir():
        if entry.suffix == ".py":
            names.add(entry.stem)
        elif entry.is_dir() and not entry.name.startswith((".", "__")):
            names.add(entry.name)
    return names


def _local_imports(source: str, local: set[str]) -> list[str]:
    """The imports in ``source`` (a notebook's jupytext .py, anywhere in it) of a name
    in ``local`` or relative ones (a notebook is in no package), as ``line: module``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            modules = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            modules = ["." * node.level + (node.module or "")]
        else:
            continue
        found += [
            f"{node.lineno}: {m}" for m in modules if m.startswith(".") or m.split(".")[0] in local
        ]
    return found


def test_local_imports_are_found() -> None:
    source = (
        "import numpy as np\nfrom harness import engine_binary\n"
        "from notebooks.support import engine_binary\nimport mathml, refmodel\n"
        "def f():\n    from . import execute\n    import notebooks.execute as e\n"
    )
    found = _local_imports(source, {"notebooks", "mathml", "execute"})
    assert found == ["3: notebooks.support", "4: mathml", "6: .", "7: notebooks.execute"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_imports_only_installed_packages(path: Path) -> None:
    """Nothing of notebooks/ as a package or a module: under make lab there is no
    package ``notebooks``, and the folder's tools are not the kit's API."""
    found = _local_imports(path.read_text(encoding="utf-8"), _local_modules())
    assert found == [], f"{path.name} imports from the notebooks folder: {found}"


#: the kit's libraries, whose public names (``__all__`` of the package) a notebook uses
#: (the service's public face is its HTTP API: a notebook builds its app, service.app)
KIT = ("refmodel", "harness")


def _kit_imports(source: str) -> list[str]:
    """The imports of ``source`` that reach past a kit package's public API: a submodule
    imported, or a name its ``__all__`` does not hold (``line: module.name``)."""
    import importlib

    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] in KIT and "." in a.name:
                    found.append(f"{node.lineno}: {a.name}")
        elif isinstance(node, ast.ImportFrom) and node.module:
            top = node.module.split(".")[0]
            if top not in KIT:
                continue
            if node.module != top:
                found.append(f"{node.lineno}: {node.module}")
                continue
            public = set(importlib.import_module(top).__all__)
            found += [f"{node.lineno}: {top}.{a.name}" for a in node.names if a.name not in public]
    return found


def test_public_imports_are_found() -> None:
    source = (
        "from refmodel import run_case, Stepper\nfrom refmodel.case.files import load_case\n"
        "import refmodel\nimport harness.check.compare\nfrom harness import check_case\n"
    )
    assert _kit_imports(source) == [
        "1: refmodel.Stepper",
        "2: refmodel.case.files",
        "4: harness.check.compare",
    ]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_uses_only_the_public_api(path: Path) -> None:
    """A notebook teaches with what refmodel and harness export at their top
    (refmodel/__init__.py, harness/__init__.py), never a module inside them."""
    found = _kit_imports(path.read_text(encoding="utf-8"))
    assert found == [], f"{path.name} reaches past the public API: {found}"


@functools.cache
def _executed(path: Path) -> Executed:
    """One execution a notebook a worker, shared by the tests that need it run."""
    return execute(path)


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


# -- make notebooks' HTML in headless Chromium ----------------------------------------

#: a markdown cell of math put before the notebook's own cells; the notebooks write
#: their formulas in Unicode, and this holds TeX to what MathML must look like
PROBE = r"""## Math probe

Inline, the contact time $t_c \propto v^{-1/5}$; displayed, the Hertz force

$$F_n = \frac{4}{3} E^* \sqrt{R^*}\, \delta^{3/2}$$

and no math in `$HOME` or in \$5.
"""

#: what the page shows, measured by the browser: each image decoded, with its size on
#: screen; each <math> laid out by the MathML engine, with the boxes that show it is
#: (a fraction's numerator above its denominator, a superscript raised above its base)
MEASURE = """
const done = arguments[arguments.length - 1];
const box = (el) => { const r = el.getBoundingClientRect();
  return {x: r.x + scrollX, y: r.y + scrollY, width: r.width, height: r.height}; };
const imgs = [...document.images];
Promise.allSettled(imgs.map((i) => i.decode())).then(() => done({
  images: imgs.map((i) => ({complete: i.complete, natural: i.naturalWidth, box: box(i)})),
  maths: [...document.querySelectorAll("math")].map((m) => ({
    mathml: m instanceof MathMLElement, display: m.getAttribute("display"), box: box(m),
    ink: box(m.firstElementChild)})),
  fraction: [...(document.querySelector("mfrac")?.children ?? [])].map(box),
  power: [...(document.querySelector("math[display=inline] msup")?.children ?? [])].map(box),
  text: document.body.innerText,
  resources: performance.getEntriesByType("resource").map((e) => e.name),
})).catch((e) => done({error: String(e)}));
"""


def _ink(image: Any, box: dict[str, float] | None = None, scale: float = 1.0) -> tuple[float, int]:
    """The share of the pixels within ``box`` (CSS px; None: all) that are not the
    page's white, and the number of colours there, in the screenshot ``image`` (a PIL
    image) taken at ``scale`` device px a CSS px."""
    if box is not None:
        corners = (box["x"], box["y"], box["x"] + box["width"], box["y"] + box["height"])
        image = image.crop(tuple(round(v * scale) for v in corners))
    pixels = np.asarray(image.convert("RGB")).reshape(-1, 3)
    inked = float(np.mean(pixels.min(axis=1) < 200)) if len(pixels) else 0.0
    return inked, len(np.unique(pixels, axis=0))


def test_html_shows_plots_and_math_in_chromium(browser: Any, tmp_path: Path) -> None:
    """make notebooks' HTML of 01_hertz_impact, a math probe added, opened from a file in
    headless Chromium: its plots decoded and on screen, its math rendered as MathML,
    nothing fetched, no console error, and a screenshot that shows them."""
    from PIL import Image

    done = _executed(ROOT / "notebooks" / "01_hertz_impact.py")
    nb = copy.deepcopy(done.notebook)
    nb.cells.insert(0, nbformat.v4.new_markdown_cell(PROBE))
    page = tmp_path / "01_hertz_impact.html"
    page.write_text(to_html(nb), encoding="utf-8")
    browser.get(page.as_uri())
    seen = browser.execute_async_script(MEASURE)
    assert "error" not in seen, seen.get("error")

    plots = sum(
        "image/png" in out.get("data", {}) for c in _code(done.notebook) for out in c.outputs
    )
    assert len(seen["images"]) == plots >= 2
    for k, img in enumerate(seen["images"]):
        assert img["complete"] and img["natural"] > 0, f"image {k} not decoded"
        assert img["box"]["width"] > 100 and img["box"]["height"] > 100, (k, img["box"])

    assert [m["display"] for m in seen["maths"]] == ["inline", "block"]
    for m in seen["maths"]:
        assert m["mathml"] and m["box"]["width"] > 0 and m["box"]["height"] > 0, m
    assert len(seen["fraction"]) == 2 and len(seen["power"]) == 2, (seen["fraction"], seen["power"])
    numerator, denominator = seen["fraction"]
    assert numerator["y"] + numerator["height"] <= denominator["y"] + 1  # stacked
    base, exponent = seen["power"]
    assert exponent["y"] < base["y"] and exponent["x"] >= base["x"] + base["width"] - 1
    assert "$HOME" in seen["text"] and "$5" in seen["text"]
    assert "\\frac" not in seen["text"] and "$$" not in seen["text"]  # no TeX left as text

    assert all(url.startswith("data:") for url in seen["resources"]), seen["resources"]
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert errors == []

    # a screenshot from the top to below the first plot (the window made that tall, as
    # wide as before), with ink where the page put the math and the plot; then one of
    # each further plot (Selenium scrolls to it)
    first = seen["images"][0]["box"]
    frame = browser.execute_script("return outerHeight - innerHeight")
    browser.set_window_size(1280, round(first["y"] + first["height"]) + 40 + frame)
    seen = browser.execute_async_script(MEASURE)  # the boxes again, should they have moved
    png = browser.get_screenshot_as_png()
    (tmp_path / "01_hertz_impact.png").write_bytes(png)
    image = Image.open(io.BytesIO(png))
    scale = image.width / browser.execute_script("return innerWidth")
    assert image.height >= (first["y"] + first["height"]) * scale, image.size
    inked, colours = _ink(image, seen["images"][0]["box"], scale)
    assert inked > 0.01 and colours > 8, (inked, colours)  # a plot, not a blank
    for m in seen["maths"]:
        inked, _ = _ink(image, m["ink"], scale)  # its mrow: a display <math> is page-wide
        assert inked > 0.05, (m["ink"], inked)  # glyphs painted
    for k, element in enumerate(browser.find_elements("css selector", "img")[1:], start=1):
        inked, colours = _ink(Image.open(io.BytesIO(element.screenshot_as_png)))
        assert inked > 0.01 and colours > 8, (k, inked, colours)


def test_index_links_each_notebook_with_its_time(tmp_path: Path) -> None:
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("# A <title>\n\ntext")]
    runs = [
        Executed(Path("01_first.py"), nb, 1.24),
        Executed(Path("02_second.py"), nbformat.v4.new_notebook(), 30.0),
    ]
    page = index_html(runs)
    links = re.findall(r'<a href="([^"]+)">', page)
    assert links == ["01_first.html", "02_second.html"]
    assert "A &lt;title&gt;" in page and "1.2 s" in page and "30.0 s" in page
    assert "total 31.2 s" in page
    assert re.search(r"<script\b|(?:src|href)=\"(?:https?:)?//", page) is None
