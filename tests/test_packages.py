"""Packages name only what they use: refmodel imports neither harness nor service, and
its model modules no CLI or plotting library; harness imports no service; each package
owns its commands, joined by attrition/cli.py. Every check imports the modules in a
fresh interpreter, so that what other tests imported does not count."""

from __future__ import annotations

import ast
import json
import subprocess
import sys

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


def imports_in_source(package: str, skip: tuple[str, ...] = ()) -> dict[str, set[str]]:
    """Per module of ``package`` (but ``skip``), the top-level packages its source
    imports anywhere, in a function too (a lazy import is still a dependency), and,
    under the key ``MODULE:top``, those it imports at module level."""
    out: dict[str, set[str]] = {}
    for name in modules(package):
        if name in skip:
            continue
        path = ROOT / (name.replace(".", "/") + ".py")
        if not path.exists():
            path = ROOT / name.replace(".", "/") / "__init__.py"
        tree = ast.parse(path.read_text(encoding="utf-8"))
        anywhere, top = set(), set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = {node.module.split(".")[0]}
            else:
                continue
            anywhere |= names
            if node in tree.body:
                top |= names
        out[name], out[f"{name}:top"] = anywhere, top
    return out


def test_no_module_names_a_consumer_even_lazily() -> None:
    for package, consumers in (
        ("refmodel", {"harness", "service", "attrition"}),
        ("harness", {"service", "attrition"}),
        ("service", {"harness", "attrition"}),
    ):
        for name, used in imports_in_source(package).items():
            assert not used & consumers, (name, used & consumers)


def test_model_modules_name_no_cli_library_and_plot_only_in_functions() -> None:
    for package in ("refmodel", "harness"):
        for name, used in imports_in_source(package, skip=(f"{package}.cli",)).items():
            if name.endswith(":top"):
                assert not used & set(PLOT_LIBRARIES), name
            else:
                assert not used & set(CLI_LIBRARIES), (name, used & set(CLI_LIBRARIES))


def test_the_packages_are_found() -> None:
    assert {"refmodel.case", "refmodel.cli", "refmodel.contact"} <= set(modules("refmodel"))
    assert {"harness.engines", "harness.cli"} <= set(modules("harness"))


def test_refmodel_imports_neither_harness_nor_service() -> None:
    loaded = imported_by(modules("refmodel"))
    assert "refmodel" in loaded
    assert not loaded & {"harness", "service", "attrition"}


def test_refmodel_model_modules_import_no_cli_or_plotting_library() -> None:
    # plots import matplotlib inside the function that draws them
    model = [m for m in modules("refmodel") if m != "refmodel.cli"]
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
    loaded = imported_by([m for m in modules("harness") if m != "harness.cli"])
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
