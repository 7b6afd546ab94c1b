"""Packages name only what they use. The layering of the wings is a contract that
``lint-imports`` checks (pyproject.toml [tool.importlinter], ``make lint``): here, that
each contract breaks on the import it forbids, and that the import graph has no cycle.
Beside it, what a fresh interpreter loads: refmodel neither harness nor service, its
model modules no CLI or plotting library, harness no service; and each package owns its
commands, joined by attrition/cli.py. Every import check runs in a fresh interpreter,
so that what other tests imported does not count."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from conftest import ROOT
from typer.testing import CliRunner

#: libraries of a command line (typer brings click) and of plots
CLI_LIBRARIES = ("typer", "click", "rich")
PLOT_LIBRARIES = ("matplotlib",)
#: every command of ``attrition``, and the package that owns it
COMMANDS = {
    "run": "refmodel",
    "advise": "refmodel",
    "run-all": "refmodel",
    "cases": "refmodel",
    "expect": "refmodel",
    "sweep": "refmodel",  # a group: sweep [run] and sweep merge
    "check": "harness",
    "accuracy": "harness",
    "codes": "harness",
    "fuzz": "harness",
    "postprocess": "harness",
    "serve": "service",
}


def modules(package: str) -> list[str]:
    """Every module of ``package`` in the checkout, as dotted names."""
    found = []
    for path in sorted((ROOT / package).rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        found.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return found


def imported_by(names: list[str]) -> set[str]:
    """The top-level packages in sys.modules after a fresh interpreter imports ``names``."""
    code = (
        "import importlib, json, sys\n"
        f"for name in {names!r}:\n"
        "    importlib.import_module(name)\n"
        "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return set(json.loads(proc.stdout))


#: the packages of the import graph (the wings' contracts: pyproject.toml [tool.importlinter])
PACKAGES = ("refmodel", "harness", "service", "attrition", "bench")


def import_cycles() -> list[list[str]]:
    """The cycles of the import graph of PACKAGES, as grimp builds it (every import,
    in a function too), each as its modules (strongly connected components)."""
    import grimp

    graph = grimp.build_graph(*PACKAGES)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(module: str) -> None:  # Tarjan's algorithm
        index[module] = low[module] = len(index)
        stack.append(module)
        on_stack.add(module)
        for other in graph.find_modules_directly_imported_by(module):
            if other not in index:
                visit(other)
                low[module] = min(low[module], low[other])
            elif other in on_stack:
                low[module] = min(low[module], index[other])
        if low[module] == index[module]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == module:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for module in sorted(graph.modules):
        if module not in index:
            visit(module)
    return cycles


def test_the_import_graph_has_no_cycles() -> None:
    assert import_cycles() == []


def _lint_imports(tree: Path) -> subprocess.CompletedProcess[str]:
    """``lint-imports`` of the copy of the checkout in ``tree``, with its contracts."""
    command = [str(Path(sys.executable).with_name("lint-imports")), "--no-logo", "--no-cache"]
    env = {**os.environ, "COLUMNS": "300"}  # a contract's name on one line
    return subprocess.run(
        command, cwd=tree, env=env, capture_output=True, text=True, timeout=300, check=False
    )


def _contract_names() -> dict[str, str]:
    with open(ROOT / "pyproject.toml", "rb") as fh:
        contracts = tomllib.load(fh)["tool"]["importlinter"]["contracts"]
    return {c["id"]: c["name"] for c in contracts}


def _copy_of_the_code(tmp_path: Path) -> Path:
    tree = tmp_path / "tree"
    for name in PACKAGES:
        shutil.copytree(ROOT / name, tree / name, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy2(ROOT / "pyproject.toml", tree / "pyproject.toml")
    return tree


@pytest.mark.parametrize(
    ("module", "planted", "contract"),
    [
        # a wing importing one above it, even inside a function
        ("refmodel/contact/base.py", "from refmodel.study import sweep", "refmodel-wings"),
        ("refmodel/case/scene.py", "from refmodel.integrate import stepper", "refmodel-wings"),
        ("harness/engines/dumps.py", "from harness.check import compare", "harness-wings"),
        ("refmodel/wear/laws.py", "import harness.engines.registry", "refmodel-alone"),
        ("refmodel/case/files.py", "import notebooks.execute", "refmodel-alone"),
        ("service/app.py", "import harness", "harness-service"),
        ("refmodel/integrate/output.py", "import rich", "model-no-cli"),
    ],
)
def test_lint_imports_fails_on_an_import_against_the_layers(
    tmp_path: Path, module: str, planted: str, contract: str
) -> None:
    """The contracts hold the code as it is, and each breaks on the import it forbids,
    planted in a copy of the code: at module level, and inside a function."""
    tree = _copy_of_the_code(tmp_path)
    assert _lint_imports(tree).returncode == 0
    path = tree / module
    original = path.read_text()
    for where in ("top", "function"):
        if where == "top":
            path.write_text(f"{planted}  # noqa\n{original}")
        else:
            path.write_text(f"{original}\n\ndef _planted() -> None:\n    {planted}  # noqa\n")
        done = _lint_imports(tree)
        assert done.returncode == 1, (where, done.stdout)
        broken = [line for line in done.stdout.splitlines() if line.endswith(" BROKEN")]
        assert f"{_contract_names()[contract]} BROKEN" in broken, (where, done.stdout)
        assert module.removesuffix(".py").replace("/", ".") in done.stdout


def test_the_packages_are_found() -> None:
    assert {"refmodel.case", "refmodel.cli", "refmodel.contact"} <= set(modules("refmodel"))
    assert {"harness.engines", "harness.cli"} <= set(modules("harness"))


def test_refmodel_imports_neither_harness_nor_service() -> None:
    loaded = imported_by(modules("refmodel"))
    assert "refmodel" in loaded
    assert not loaded & {"harness", "service", "attrition"}


def test_refmodel_model_modules_import_no_cli_or_plotting_library() -> None:
    # plots import matplotlib inside the function that draws them; the commands and
    # the console helpers they share are the modules that use the CLI libraries
    model = [m for m in modules("refmodel") if m not in ("refmodel.cli", "refmodel.console")]
    loaded = imported_by(model)
    assert not loaded & {*CLI_LIBRARIES, *PLOT_LIBRARIES}, loaded & {
        *CLI_LIBRARIES,
        *PLOT_LIBRARIES,
    }


def test_harness_imports_no_service() -> None:
    loaded = imported_by(modules("harness"))
    assert "harness" in loaded
    assert not loaded & {"service", "attrition"}


def test_harness_modules_but_its_commands_import_no_cli_or_plotting_library() -> None:
    commands = [m for m in modules("harness") if m == "harness.cli" or m.startswith("harness.cli.")]
    loaded = imported_by([m for m in modules("harness") if m not in commands])
    assert not loaded & {*CLI_LIBRARIES, *PLOT_LIBRARIES}


def test_service_imports_no_harness() -> None:
    loaded = imported_by(modules("service"))
    assert not loaded & {"harness", "attrition"}


@pytest.mark.parametrize("package", ["refmodel", "harness", "service"])
def test_each_package_owns_its_commands(package: str) -> None:
    import importlib

    app = importlib.import_module(f"{package}.cli").app
    owned = {c.name for c in app.registered_commands} | {g.name for g in app.registered_groups}
    assert owned == {c for c, p in COMMANDS.items() if p == package}


def test_the_entry_point_has_every_command_once() -> None:
    from attrition.cli import app

    res = CliRunner().invoke(app, ["--help"])
    assert res.exit_code == 0, res.output
    # a command's row starts with its name; its help's wrapped lines with spaces
    listed = [
        line.split()[1]
        for line in res.output.splitlines()
        if line.startswith("│ ") and not line.startswith("│  ") and len(line.split()) > 1
    ]
    assert [c for c in listed if c in COMMANDS] == list(COMMANDS)
