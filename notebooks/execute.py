"""Execute the teaching notebooks (``notebooks/NN_*.py``, jupytext percent format).

Each notebook runs in a fresh kernel of this interpreter, whose kernelspec is written
into a temporary, isolated set of Jupyter and IPython directories (nothing of the
user's own Jupyter set-up is read or written), with one thread for the numerical
libraries and matplotlib's inline backend (headless: it renders with Agg and sends PNGs).
It runs as under ``make lab``: in ``notebooks/`` and without ``PYTHONPATH``, so a
notebook imports only what is installed in the venv (refmodel, harness, numpy, ...).

``python -m notebooks.execute OUT`` writes each notebook executed as ``.ipynb`` and as
HTML into OUT, and an ``index.html`` linking them (``make notebooks``). The HTML loads
nothing remote and runs no script: plots are embedded PNGs, the markdown's TeX math is
MathML (``notebooks/mathml.py``), which the browser renders itself, and nbconvert's
script tags for MathJax, require.js and mermaid are left out.
"""

from __future__ import annotations

import html
import json
import os
import sys
import tempfile
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import jupytext
import nbformat
from nbclient import NotebookClient
from traitlets.config import Config

NOTEBOOKS = Path(__file__).resolve().parent
ROOT = NOTEBOOKS.parent
#: the kernel's working directory: JupyterLab's (``make lab``, --notebook-dir=notebooks)
KERNEL_CWD = NOTEBOOKS
KERNEL = "attrition-kit"
#: the time a notebook may take, s (issue 13: at most 60 s on 2 cores)
TIME_LIMIT_S = 60.0
#: the numerical libraries' thread pools, held to one thread
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMEXPR_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
)


def notebook_paths() -> list[Path]:
    """The notebooks, in their order: ``NN_name.py``."""
    return sorted(NOTEBOOKS.glob("[0-9][0-9]_*.py"))


def kernel_env() -> dict[str, str]:
    """The variables the kernelspec sets for the kernel, over those it inherits."""
    env = {name: "1" for name in THREAD_VARIABLES}
    env["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
    return env


def launch_env(parent: Mapping[str, str]) -> dict[str, str]:
    """The environment the kernel is started with: ``parent``'s without ``PYTHONPATH``.

    ``make lab`` sets none, so a notebook there imports only the venv's packages; one
    inherited here (the caller's shell, a test runner) could put the checkout's root on
    the kernel's path and let ``import notebooks...`` pass here and fail there."""
    return {name: value for name, value in parent.items() if name != "PYTHONPATH"}


@contextmanager
def isolated_jupyter() -> Iterator[None]:
    """Point Jupyter and IPython at a fresh temporary directory holding one kernelspec
    (``KERNEL``: this interpreter); the environment is restored after."""
    names = (
        "JUPYTER_PATH",
        "JUPYTER_DATA_DIR",
        "JUPYTER_CONFIG_DIR",
        "JUPYTER_RUNTIME_DIR",
        "IPYTHONDIR",
        "JUPYTER_PLATFORM_DIRS",
    )
    saved = {name: os.environ.get(name) for name in names}
    with tempfile.TemporaryDirectory(prefix="attrition-nb-") as tmp:
        base = Path(tmp)
        dirs = {
            "JUPYTER_PATH": base / "path",
            "JUPYTER_DATA_DIR": base / "data",
            "JUPYTER_CONFIG_DIR": base / "config",
            "JUPYTER_RUNTIME_DIR": base / "runtime",
            "IPYTHONDIR": base / "ipython",
        }
        for d in dirs.values():
            d.mkdir()
        # JUPYTER_PATH is searched first; in a venv the venv's own share/jupyter comes
        # before JUPYTER_DATA_DIR (`make lab` installs a kernelspec of this name there)
        spec = dirs["JUPYTER_PATH"] / "kernels" / KERNEL
        spec.mkdir(parents=True)
        (spec / "kernel.json").write_text(
            json.dumps(
                {
                    "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
                    "display_name": "attrition-kit",
                    "language": "python",
                    "env": kernel_env(),
                }
            )
        )
        try:
            os.environ.update({name: str(d) for name, d in dirs.items()})
            os.environ.pop("JUPYTER_PLATFORM_DIRS", None)
            yield
        finally:
            for name, value in saved.items():
                if value is None:
                    os.environ.pop(name, None)
                else:
                    os.environ[name] = value


@dataclass
class Executed:
    path: Path
    notebook: nbformat.NotebookNode
    seconds: float  # wall time of the execution, kernel start included


def execute(path: Path, timeout: float = TIME_LIMIT_S) -> Executed:
    """Read ``path`` with jupytext and run it in a fresh kernel, as ``make lab`` does
    (in KERNEL_CWD, no PYTHONPATH: :func:`launch_env`); raises nbclient's
    CellExecutionError on the first cell that fails, and nbclient's timeout error when a
    cell runs beyond ``timeout`` s."""
    nb = jupytext.read(path)
    with isolated_jupyter():
        runtime = Path(os.environ["JUPYTER_RUNTIME_DIR"])
        client = NotebookClient(
            nb,
            kernel_name=KERNEL,
            timeout=int(timeout),
            resources={"metadata": {"path": str(KERNEL_CWD)}},
            # Unix sockets in this run's own temporary directory, not TCP on localhost
            # (and not the default ./kernel-ipc-N, which parallel runs would share)
            config=Config({"KernelManager": {"transport": "ipc", "ip": str(runtime / "kernel")}}),
        )
        start = time.perf_counter()
        # within isolated_jupyter: the kernel inherits its Jupyter and IPython directories
        client.execute(env=launch_env(os.environ))
        seconds = time.perf_counter() - start
    return Executed(path, nb, seconds)


#: nbconvert's lab template without its script tags (MathJax, require.js, mermaid), the
#: only places it uses a CDN's URL
OFFLINE_TEMPLATE = """{%- extends 'lab/index.html.j2' -%}
{%- block html_head_js_requirejs -%}{%- endblock html_head_js_requirejs -%}
{%- block html_head_js_mathjax -%}{%- endblock html_head_js_mathjax -%}
{%- block html_head_js_mermaidjs -%}{%- endblock html_head_js_mermaidjs -%}
"""


def to_html(nb: nbformat.NotebookNode) -> str:
    """The executed notebook as one self-contained HTML page: images embedded, math as
    MathML, nothing remote loaded."""
    from notebooks.mathml import MathMLExporter

    exporter = MathMLExporter(template_name="lab")
    exporter.raw_template = OFFLINE_TEMPLATE
    body, _ = exporter.from_notebook_node(nb)
    return body


def index_html(done: list[Executed]) -> str:
    """A page linking each executed notebook's HTML (``NN_name.html``, beside it), with
    its title (its first heading) and its run time."""
    rows = "\n".join(
        f'<tr><td><a href="{html.escape(e.path.stem)}.html">{html.escape(e.path.stem)}</a></td>'
        f"<td>{html.escape(_title(e.notebook))}</td><td>{e.seconds:.1f} s</td></tr>"
        for e in done
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>attrition-kit notebooks</title>
<style>body {{ font-family: sans-serif; margin: 2em; }} td, th {{ padding: 0.3em 1em;
text-align: left; }} td:last-child {{ text-align: right; }}</style></head>
<body><h1>attrition-kit teaching notebooks</h1>
<table><thead><tr><th>notebook</th><th>title</th><th>run time</th></tr></thead>
<tbody>
{rows}
</tbody></table>
<p>Executed in a fresh kernel each; total {sum(e.seconds for e in done):.1f} s.</p>
</body></html>
"""


def _title(nb: nbformat.NotebookNode) -> str:
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("#"):
                    return line.lstrip("#").strip()
    return ""


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else ROOT / "out" / "notebooks"
    out.mkdir(parents=True, exist_ok=True)
    paths = notebook_paths()
    done = []
    for k, path in enumerate(paths, start=1):
        print(f"[{k}/{len(paths)}] {path.name} ...", end=" ", flush=True)
        run = execute(path)
        nbformat.write(run.notebook, out / f"{path.stem}.ipynb")
        (out / f"{path.stem}.html").write_text(to_html(run.notebook), encoding="utf-8")
        print(f"{run.seconds:.1f} s -> {out / path.stem}.{{ipynb,html}}", flush=True)
        done.append(run)
    (out / "index.html").write_text(index_html(done), encoding="utf-8")
    print(f"{out / 'index.html'}: {len(done)} notebooks, {sum(e.seconds for e in done):.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
