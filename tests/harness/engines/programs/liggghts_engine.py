#!/usr/bin/env python3
"""Stock LIGGGHTS 3.8 as an ``exec:PROGRAM`` engine (docs/harness.md, "Bring your own
engine"): the protocol's case.json in, the harness' own script and data writer
(harness/engines/liggghts/script.py) and dump reader (harness/engines/dumps.py) in between,
samples.csv out.
It shows that the protocol does not lean on the reference: what the harness compares
comes from LIGGGHTS. Stock LIGGGHTS has no wear: it describes ``"wear": false``, and
the harness sends it the case's mechanics. Protocol 2: ``id`` is the atom id, which the
data file gives LIGGGHTS (the case's ``particles[K].id``, else K + 1). The binary:
``$LIGGGHTS``, else ``liggghts`` on PATH.

    liggghts_engine.py --describe | case.json RUN_DIR
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reference_engine import STATE, write_samples  # noqa: E402


def main(argv: list[str]) -> int:
    if argv == ["--describe"]:
        print(
            json.dumps(
                {
                    "name": "liggghts",
                    "version": "3.8",
                    "dialect": "liggghts",
                    "wear": False,
                    "protocol": 2,
                }
            )
        )
        return 0
    from harness.engines.liggghts.engine import find_liggghts, run_case_liggghts
    from harness.engines.process import EngineError
    from refmodel.case.files import parse_case

    case_json, run_dir = Path(argv[0]), Path(argv[1])
    case = parse_case(json.loads(case_json.read_text(encoding="utf-8"))["case"], str(case_json))
    binary = find_liggghts()
    if binary is None:
        print("liggghts_engine: no LIGGGHTS ($LIGGGHTS, liggghts on PATH)", file=sys.stderr)
        return 2
    try:
        frames = run_case_liggghts(binary, case, run_dir / "liggghts").frames()
    except EngineError as err:
        print(err, file=sys.stderr)
        return 1
    columns = [*STATE, "radius", "mass"]
    rows = (
        [f.step, int(f.columns["id"][k]), *(float(f.columns[c][k]) for c in columns)]
        for f in frames
        for k in range(len(f.columns["id"]))
    )
    write_samples(run_dir, ["step", "id", *columns], rows)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
