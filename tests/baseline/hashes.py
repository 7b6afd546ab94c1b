"""Behaviour hashes: what the kit computes, reduced to SHA-256 digests.

A restructuring of the code must not change a single number a user sees. This tool
runs what users run and hashes it, so that two checkouts can be held to each other:

- ``runs``: every bundled case in both fixed-step modes: ``summary.json`` (its wall
  time left out) and ``timeseries.csv``, as ``attrition run`` writes them;
- ``converged``: the converged mode's outcome of every bundled case it solves, and the
  refusal of those it does not;
- ``sweeps``: every bundled sweep's ``sweep.csv``, as ``attrition sweep`` writes it;
- ``report``: ``make run``'s compared quantities: ``report.json`` of
  ``attrition check`` in the add-on and in LAMMPS, and each bundled sweep's
  ``sweep_check.json`` and ``sweep_check.csv``, wall times, paths and logs left out;
- ``fuzz``: the scenes ``attrition fuzz`` draws for three seeds in each production
  engine (two-body families and small assemblies), and the draws each engine refused.

``python tests/baseline/hashes.py`` prints the digests that differ from the stored
ones (``hashes.json`` beside this file) and exits 1 if any does;
``--write`` stores the current ones; ``--group NAME`` limits it to one group.
tests/baseline/test_baseline.py recomputes every group in the test suite.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
STORED = Path(__file__).with_name("hashes.json")
ATTRITION = str(Path(sys.executable).with_name("attrition"))
FUZZ_SEEDS = (1, 2, 3)
FUZZ_SCENES = 40
FUZZ_ASSEMBLIES = 6
FUZZ_ENGINES = ("liggghts-attrition", "liggghts", "lammps")
#: keys of report.json and sweep_check.json that are not computed quantities
NOT_QUANTITIES = {"binary", "log_lines", "time_ratio", "timing", "run_dir", "workdir"}


def digest(data: bytes | str) -> str:
    raw = data.encode() if isinstance(data, str) else data
    return hashlib.sha256(raw).hexdigest()


def canonical(value: Any) -> str:
    """JSON with sorted keys and floats as repr (every bit of them)."""
    return json.dumps(value, sort_keys=True, default=_plain)


def _plain(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return [repr(float(v)) for v in value.ravel()] + [list(value.shape)]
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot hash {type(value).__name__}")


def _quantities(value: Any) -> Any:
    """``value`` without wall times (keys ending in ``_s``), paths and logs."""
    if isinstance(value, dict):
        return {
            k: _quantities(v)
            for k, v in value.items()
            if not k.endswith("_s") and k not in NOT_QUANTITIES
        }
    if isinstance(value, list):
        return [_quantities(v) for v in value]
    return value


def _csv_without_timing(text: str) -> str:
    rows = list(csv.reader(io.StringIO(text)))
    keep = [i for i, name in enumerate(rows[0]) if not name.endswith("_s")]
    return "\n".join(",".join(r[i] for i in keep) for r in rows)


# -- the groups --------------------------------------------------------------------------


def runs() -> Iterator[tuple[str, str]]:
    from refmodel.case.files import bundled_cases, load_case
    from refmodel.integrate.modes import MODES
    from refmodel.integrate.output import write_outputs
    from refmodel.integrate.runner import run_case

    for path in bundled_cases():
        case = load_case(path)
        for mode in ("standard", "synchronised"):
            with tempfile.TemporaryDirectory() as tmp:
                write_outputs(run_case(case, mode=MODES[mode]), tmp)
                summary = json.loads(Path(tmp, "summary.json").read_text())
                summary.pop("elapsed_s")
                yield f"{case.name}/{mode}/summary", digest(canonical(summary))
                yield (
                    f"{case.name}/{mode}/timeseries",
                    digest(Path(tmp, "timeseries.csv").read_bytes()),
                )


def converged() -> Iterator[tuple[str, str]]:
    from refmodel.case.errors import CaseError
    from refmodel.case.files import bundled_cases, load_case
    from refmodel.integrate.modes import MODES

    mode = MODES["converged"]
    for path in bundled_cases():
        case = load_case(path)
        why = mode.refusal(case)
        if why is not None:
            yield f"{case.name}/refused", digest(why)
            continue
        try:
            out = mode.outcome(case)
        except CaseError as err:  # found only by solving (a third contact, ...)
            yield f"{case.name}/refused", digest(str(err))
            continue
        yield f"{case.name}/outcome", digest(canonical(vars(out)))


def _attrition(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "COLUMNS": "200"}
    return subprocess.run(
        [ATTRITION, *args], cwd=cwd, env=env, capture_output=True, text=True, check=False
    )


def _bundled_sweeps() -> list[Path]:
    return sorted((ROOT / "cases" / "sweeps").glob("*.toml"))


def sweeps() -> Iterator[tuple[str, str]]:
    with tempfile.TemporaryDirectory() as tmp:
        for path in _bundled_sweeps():
            out = Path(tmp, path.stem)
            done = _attrition("sweep", str(path), "--quiet", "--out", str(out), cwd=ROOT)
            yield f"{path.stem}/exit", digest(str(done.returncode))
            yield f"{path.stem}/sweep.csv", digest((out / "sweep.csv").read_bytes())


def report() -> Iterator[tuple[str, str]]:
    with tempfile.TemporaryDirectory() as tmp:
        for engine in ("liggghts-attrition", "lammps"):
            out = Path(tmp, engine)
            done = _attrition("check", "--engine", engine, "--report", str(out), cwd=ROOT)
            yield f"check/{engine}/exit", digest(str(done.returncode))
            data = json.loads((out / "report.json").read_text())
            for r in data["reports"]:
                yield f"check/{engine}/{r['case']}", digest(canonical(_quantities(r)))
            rest = {k: v for k, v in data.items() if k != "reports"}
            yield f"check/{engine}/totals", digest(canonical(_quantities(rest)))
        for path in _bundled_sweeps():
            out = Path(tmp, "sweeps", path.stem)
            done = _attrition(
                "check", "--sweep", str(path), "--quiet", "--report", str(out), cwd=ROOT
            )
            yield f"sweep/{path.stem}/exit", digest(str(done.returncode))
            data = json.loads((out / "sweep_check.json").read_text())
            yield f"sweep/{path.stem}/sweep_check.json", digest(canonical(_quantities(data)))
            text = (out / "sweep_check.csv").read_text()
            yield f"sweep/{path.stem}/sweep_check.csv", digest(_csv_without_timing(text))


def fuzz() -> Iterator[tuple[str, str]]:
    from harness.engines.registry import production_engine
    from harness.fuzz.draw import draw

    for name in FUZZ_ENGINES:
        engine = production_engine(name)
        for seed in FUZZ_SEEDS:
            for assemblies, n in ((False, FUZZ_SCENES), (True, FUZZ_ASSEMBLIES)):
                drawn = draw(engine, n, seed, assemblies=assemblies)
                kind = "assemblies" if assemblies else "scenes"
                yield f"{name}/{seed}/{kind}", digest(canonical(drawn.data))
                yield f"{name}/{seed}/{kind}/refused", digest(canonical(drawn.refused))


GROUPS: dict[str, Callable[[], Iterator[tuple[str, str]]]] = {
    "runs": runs,
    "converged": converged,
    "sweeps": sweeps,
    "report": report,
    "fuzz": fuzz,
}


def compute(group: str) -> dict[str, str]:
    """The digests of one group, by name."""
    return dict(GROUPS[group]())


def stored() -> dict[str, dict[str, str]]:
    return json.loads(STORED.read_text()) if STORED.exists() else {}


def differences(expected: dict[str, str], got: dict[str, str]) -> list[str]:
    """One line a digest that differs, is missing or is new."""
    lines = []
    for key in sorted(expected.keys() | got.keys()):
        if expected.get(key) != got.get(key):
            lines.append(f"{key}: stored {expected.get(key)}, now {got.get(key)}")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", action="store_true", help="store the current digests")
    parser.add_argument("--group", choices=list(GROUPS), action="append")
    args = parser.parse_args(argv)
    known = stored()
    bad = 0
    for group in args.group or list(GROUPS):
        got = compute(group)
        diff = differences(known.get(group, {}), got)
        print(f"{group}: {len(got)} digests, {len(diff)} differ", flush=True)
        for line in diff:
            print(f"  {line}")
        bad += len(diff)
        known[group] = got
    if args.write:
        STORED.write_text(json.dumps(known, indent=1, sort_keys=True) + "\n")
        return 0
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
