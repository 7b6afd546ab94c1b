"""Step cost of the small scenes: each bundled one- or two-body case with every wear
stage on, the current step against the step of an earlier commit, side by side.

"Every wear stage on" (:func:`every_stage_on`): tangential ``history/attrition``, erosive
and abrasive severities > 0 on every type pair (the case's own where it sets them),
useVelocityLimit, useForceLimit and useAttritionLimit on (with the case's limits where
it has them, else small ones that let wear through), outputAttritionSeparate,
heating_tangential_history, changeParticleMass and changeParticleSize on. The case's
coating settings are kept as they are.

The earlier commit's step runs in a subprocess on a ``git archive`` of that commit
(its own ``PYTHONPATH``); the two codes alternate, round by round, so that both see
the same machine load. A step's cost is the process' CPU time (``time.process_time``)
over the whole run of a case, set-up excluded: on a shared machine it moves less than
the wall time, which counts the waits for a core. This module imports nothing of
refmodel's at the top: the subprocess imports it as a file, against the old refmodel.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # for the annotations alone: refmodel is imported by the functions
    from refmodel.case.model import Case

#: the commit whose step the lean step (docs/performance.md, 2026-12-17) replaced
OLD_COMMIT = "301be9e"
#: alternating rounds of old and new
ROUNDS = 3
#: severities, limits and attritionLimit given where the case has none
SEVERITY = {"abrasiveWearSeverity": 1.0e-4, "erosiveWearSeverity": 1.0e-8}
LIMITS = {"velocityLimit": 0.01, "forceLimit": 1.0e-3}
ATTRITION_LIMIT = 0.5
SETTINGS = {
    key: "on"
    for key in (
        "useVelocityLimit",
        "useForceLimit",
        "useAttritionLimit",
        "outputAttritionSeparate",
        "heating_tangential_history",
        "changeParticleMass",
        "changeParticleSize",
    )
}


def every_stage_on(case: Case) -> Case:
    """``case`` with every wear stage on (see the module docstring)."""
    from refmodel.case.files import with_changes

    data = case.model_dump(by_alias=True, exclude_unset=True, mode="json")
    interactions = {}
    for key, values in data["interactions"].items():
        pair = dict(values)
        for name, value in SEVERITY.items():
            if not pair.get(name):
                pair[name] = value
        for name, value in LIMITS.items():
            pair.setdefault(name, value)
        interactions[key] = pair
    materials = {
        key: {"attritionLimit": ATTRITION_LIMIT, **values}
        for key, values in data["materials"].items()
    }
    return with_changes(
        case,
        contact={"tangential": "history/attrition", "settings": SETTINGS},
        interactions=interactions,
        materials=materials,
    )


def small_cases() -> list[Case]:
    """Every bundled case of one or two bodies, with every wear stage on."""
    from refmodel.case.files import bundled_cases, load_case

    cases = [load_case(path) for path in bundled_cases()]
    return [every_stage_on(c) for c in cases if len(c.bodies) <= 2]


def step_us(case: Case) -> float:
    """us a step of refmodel's Stepper over the whole run of ``case`` (the set-up
    excluded): free flight and contact in the case's own proportions."""
    import warnings

    from refmodel.case.pipeline import compile_pipeline
    from refmodel.case.scene import build_scene
    from refmodel.integrate.stepper import Stepper

    scene = build_scene(case)
    stepper = Stepper(scene, compile_pipeline(case))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        stepper.setup()
        start = time.process_time()
        for _ in range(scene.steps):
            stepper.advance()
    return (time.process_time() - start) / scene.steps * 1e6


def _time_all() -> dict[str, float]:
    return {c.name: step_us(c) for c in small_cases()}


def _old_code(commit: str, into: Path) -> Path:
    """A copy of the repository's files at ``commit`` under ``into``."""
    root = Path(__file__).resolve().parents[1]
    tar = subprocess.run(
        ["git", "-C", str(root), "archive", commit, "refmodel", "cases"],
        check=True,
        capture_output=True,
    ).stdout
    with tarfile.open(fileobj=BytesIO(tar)) as archive:
        archive.extractall(into)  # noqa: S202 - our own repository's files
    return into


def _old_times(code: Path) -> dict[str, float]:
    """:func:`_time_all` in a subprocess importing refmodel from ``code``."""
    script = (
        "import importlib.util, json, sys, refmodel\n"
        f"spec = importlib.util.spec_from_file_location('small_step', {str(Path(__file__))!r})\n"
        "m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m)\n"
        "print(json.dumps([refmodel.__file__, m._time_all()]))\n"
    )
    out = subprocess.run(  # in ``code``: python -c puts the working directory first
        [sys.executable, "-c", script],
        check=True,
        capture_output=True,
        text=True,
        cwd=code,
        env={"PYTHONPATH": str(code), "PATH": "/usr/bin:/bin"},
    ).stdout
    where, times = json.loads(out)
    if not Path(where).resolve().is_relative_to(code.resolve()):
        raise RuntimeError(f"the old step imported refmodel from {where}, not from {code}")
    return dict(times)


def run(commit: str = OLD_COMMIT, rounds: int = ROUNDS) -> dict[str, Any]:
    """us a step per case, old and new, ``rounds`` alternating rounds; the medians."""
    old: dict[str, list[float]] = {}
    new: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        code = _old_code(commit, Path(tmp))
        for r in range(rounds):
            pair = [("old", lambda: _old_times(code)), ("new", _time_all)]
            for which, timed in pair if r % 2 == 0 else pair[::-1]:
                for name, us in timed().items():
                    (old if which == "old" else new).setdefault(name, []).append(us)
    rows: list[dict[str, Any]] = [
        {
            "case": name,
            "old_us": statistics.median(old[name]),
            "new_us": statistics.median(new[name]),
        }
        for name in new
    ]
    old_med = statistics.median(float(r["old_us"]) for r in rows)
    new_med = statistics.median(float(r["new_us"]) for r in rows)
    return {
        "commit": commit,
        "rounds": rounds,
        "rows": rows,
        "old_us": old_med,
        "new_us": new_med,
        "ratio": old_med / new_med,
    }


def report(figures: dict[str, Any]) -> str:
    lines = [
        "### Small-scene step, every wear stage on (one core)",
        "",
        f"us a step over each whole run, median of {figures['rounds']} alternating "
        f"rounds; old: commit {figures['commit']}",
        "",
        "| case | old us/step | new us/step | old / new |",
        "| --- | --- | --- | --- |",
    ]
    for r in figures["rows"]:
        lines.append(
            f"| {r['case']} | {r['old_us']:.0f} | {r['new_us']:.0f} "
            f"| {r['old_us'] / r['new_us']:.1f} |"
        )
    lines.append(
        f"| **median** | **{figures['old_us']:.0f}** | **{figures['new_us']:.0f}** "
        f"| **{figures['ratio']:.1f}** |"
    )
    return "\n".join(lines)
