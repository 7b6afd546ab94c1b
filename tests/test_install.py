"""Cases ship with the package: a non-editable install lists and runs the bundled cases.

The wheel is built from a copy of the sources (an in-tree build would write build/ and
*.egg-info into the checkout) with the venv's own setuptools, and installed with
``--no-deps`` into a folder of its own: no download. The installed copy is then run
from a folder outside the checkout, and the test checks that it, not the checkout, was
imported."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import BUNDLED, ROOT

#: what the wheel is built from (pyproject.toml's packages and package-dir)
SOURCES = ("pyproject.toml", "attrition", "refmodel", "harness", "service", "cases")
PACKAGES = ("attrition", "refmodel", "harness", "service")


def _pip(*args: str, cwd: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "pip", *args, "--no-deps", "--no-index", "--quiet"],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        env={**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1"},
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The site folder of a fresh non-editable install of the project (its wheel)."""
    root = tmp_path_factory.mktemp("install")
    src = root / "src"
    src.mkdir()
    for name in SOURCES:
        source = ROOT / name
        if source.is_dir():
            shutil.copytree(source, src / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(source, src / name)
    wheels = root / "wheels"
    _pip("wheel", "--no-build-isolation", "--wheel-dir", str(wheels), str(src), cwd=root)
    (wheel,) = wheels.glob("attrition_kit-*.whl")
    site = root / "site"
    _pip("install", "--target", str(site), str(wheel), cwd=root)
    return site


def _run(site: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """``args`` with the installed copy first on the path (the venv's editable finder
    comes after it), from ``cwd``, outside the checkout."""
    env = {**os.environ, "PYTHONPATH": str(site), "COLUMNS": "200"}
    return subprocess.run(
        list(args), cwd=cwd, env=env, capture_output=True, text=True, timeout=300, check=False
    )


def test_the_installed_copy_is_what_runs(installed: Path, tmp_path: Path) -> None:
    code = (
        "import json, attrition, harness, refmodel, service; from refmodel.case.files import "
        "CASES_DIR; print(json.dumps([m.__file__ for m in (attrition, harness, refmodel, "
        "service)] + [str(CASES_DIR)]))"
    )
    proc = _run(installed, tmp_path, sys.executable, "-c", code)
    assert proc.returncode == 0, proc.stderr
    for path in json.loads(proc.stdout):
        assert Path(path).is_relative_to(installed), path
        assert not Path(path).is_relative_to(ROOT), path


def test_every_module_and_case_is_installed(installed: Path) -> None:
    """The package list of pyproject.toml is explicit: a module left out of it fails here."""
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            assert (installed / path.relative_to(ROOT)).is_file(), path
    cases = installed / "refmodel" / "cases"
    assert sorted(p.stem for p in cases.glob("*.toml")) == BUNDLED
    assert (cases / "README.md").is_file()
    for page in ("index.html", "app.js", "style.css"):
        assert (installed / "service" / "static" / page).is_file(), page


def test_the_installed_command_lists_and_runs_the_bundled_cases(
    installed: Path, tmp_path: Path
) -> None:
    script = installed / "bin" / "attrition"  # the console script pip wrote
    listed = _run(installed, tmp_path, str(script), "cases")
    assert listed.returncode == 0, listed.stderr
    for name in BUNDLED:
        assert name in listed.stdout, name
    case = installed / "refmodel" / "cases" / "normal_pw.toml"
    ran = _run(installed, tmp_path, str(script), "run", str(case), "--out", "out", "--quiet")
    assert ran.returncode == 0, ran.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["case"] == "normal_pw" and summary["steps"] == 3000
