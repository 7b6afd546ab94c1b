#!/usr/bin/env python3
"""An engine for ``attrition check --engine exec:PROGRAM`` (docs/harness.md, "Bring your
own engine"): the reference model itself, run through refmodel's public API.

    reference_engine.py --describe            print the description (one JSON object)
    reference_engine.py case.json RUN_DIR     run the case, write RUN_DIR/samples.csv

``--no-wear`` describes ``"wear": false`` and writes the state only; ``--dialect D``
describes dialect D (the harness then sends the case in it, and the reference runs it
so); ``--protocol 1`` speaks protocol 1 (``id`` the body's position, not its atom id);
``--max-bodies N`` answers a case of more than N bodies with not_runnable.txt (protocol
2). An adapter of another code has the same four parts: describe it, read the case,
run it sampling at the reference's steps, write one row a particle a sample.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

#: the protocol's required columns: the sample's step, the body's id (protocol 2: its
#: atom id, the case's particles[K].id or K + 1), position (m), velocity (m/s), angular
#: velocity (rad/s)
STATE = ("x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz")
SAMPLES = "samples.csv"
REFUSAL = "not_runnable.txt"
PROTOCOL = 2


def description(wear: bool, dialect: str, protocol: int = PROTOCOL) -> dict[str, Any]:
    described = {"name": "refmodel", "version": "example-1", "dialect": dialect, "wear": wear}
    # protocol 1 had no such field: a program of protocol 1 describes itself without it
    return described | ({"protocol": protocol} if protocol > 1 else {})


def refuse(run_dir: Path, reason: str) -> None:
    """Answer that the case is not runnable (protocol 2): ``RUN_DIR/not_runnable.txt``,
    one line, the reason; no samples.csv."""
    (run_dir / REFUSAL).write_text(reason + "\n", encoding="utf-8")


def write_samples(run_dir: Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    """``RUN_DIR/samples.csv``: the header, then the rows; integers as such, every other
    value as the shortest text that reads back to the same double (``repr``). Written
    to a temporary name and renamed, so that a run that fails leaves no samples."""
    tmp = run_dir / f".{SAMPLES}.tmp"
    with tmp.open("w", encoding="ascii", newline="") as out:
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(header)
        for row in rows:
            writer.writerow([v if isinstance(v, int) else repr(float(v)) for v in row])
    os.replace(tmp, run_dir / SAMPLES)


def run(
    case_json: Path, run_dir: Path, wear: bool, protocol: int = PROTOCOL, max_bodies: int = 0
) -> None:
    """Run the case of ``case_json`` with the reference; write its samples (or, a case
    of more than ``max_bodies`` bodies if given, refuse it)."""
    from refmodel.case.files import parse_case
    from refmodel.case.pipeline import compile_pipeline
    from refmodel.case.scene import build_scene
    from refmodel.integrate.results import Samples
    from refmodel.integrate.runner import record
    from refmodel.integrate.stepper import Stepper

    case = parse_case(json.loads(case_json.read_text(encoding="utf-8"))["case"], str(case_json))
    if max_bodies and len(case.bodies) > max_bodies:
        refuse(run_dir, f"{len(case.bodies)} bodies; this engine runs at most {max_bodies}")
        return
    scene, pipeline = build_scene(case), compile_pipeline(case)
    stepper = Stepper(scene, pipeline)
    samples = Samples()
    heat: list[Any] = []  # frictionalHeat (J) at each sample: the reference keeps the last

    def sample() -> None:
        record(samples, stepper)
        heat.append(None if stepper.heating is None else stepper.heating.heat.copy())

    stepper.setup()
    sample()
    for step in range(1, scene.steps + 1):
        stepper.advance()
        if step % scene.output_every == 0 or step == scene.steps:
            sample()

    p, settings = scene.particles, case.contact.settings
    wears = wear and case.contact.tangential_model.wears
    separate = wears and settings.on("output_attrition_separate")
    coating = wears and pipeline.active("coating")
    species = wears and pipeline.active("species") and settings.coating_species_name is not None
    heating = wear and pipeline.active("heating")
    header = ["step", "id", *STATE, "radius", "mass"]
    header += ["attrition", "attritionFlux"] if wears else []
    header += ["attrition_erosive", "attrition_abrasive"] if separate else []
    header += ["coating", "surfaceLiquidContent"] if coating else []
    header += ["species_mass"] if species else []
    header += ["frictionalHeatingPower", "frictionalHeat"] if heating else []

    # protocol 2: the atom ids (the case's, else 1..N); protocol 1: the positions
    ids = [int(i) for i in p.ids] if protocol > 1 else list(range(1, p.n + 1))

    def rows() -> Iterable[list[Any]]:
        s = samples
        for n, step in enumerate(s.step):
            a = s.attrition[n]
            for k in range(p.n):
                row: list[Any] = [step, ids[k], *s.x[n][k], *s.v[n][k], *s.omega[n][k]]
                row += [s.radius[n][k], s.mass[n][k]]
                row += [a[k], s.flux[n][k]] if wears else []
                row += [s.erosive[n][k], s.abrasive[n][k]] if separate else []
                if coating:
                    row += [max(p.coating0[k] - a[k], 0.0), p.surface_liquid[k]]
                if species:
                    row += [max(p.species0[k] - a[k] * p.mass0[k], 0.0)]
                row += [s.heating_power[n][k], heat[n][k]] if heating else []
                yield row

    write_samples(run_dir, header, rows())


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--describe", action="store_true", help="print the description")
    parser.add_argument("--no-wear", action="store_true", help="describe and write no wear")
    parser.add_argument("--dialect", default="liggghts", help="the dialect to describe")
    parser.add_argument("--protocol", type=int, default=PROTOCOL, choices=(1, 2))
    parser.add_argument("--max-bodies", type=int, default=0, help="refuse larger cases")
    parser.add_argument("case_json", nargs="?", type=Path)
    parser.add_argument("run_dir", nargs="?", type=Path)
    args = parser.parse_args(argv)
    if args.describe:
        print(json.dumps(description(not args.no_wear, args.dialect, args.protocol)))
        return 0
    if args.case_json is None or args.run_dir is None:
        parser.error("give --describe, or case.json and RUN_DIR")
    run(args.case_json, args.run_dir, not args.no_wear, args.protocol, args.max_bodies)
    return 0


if __name__ == "__main__":
    sys.exit(main())
