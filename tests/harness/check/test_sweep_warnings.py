"""``attrition check --sweep`` carries the reference's warnings of each member (docs/model.md,
"Warnings"): the ``warnings`` column of sweep_check.csv, the records of sweep_check.json's
``member_warnings`` and the console's count by code."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from typer.testing import CliRunner

from attrition.cli import app


def test_a_sweep_check_carries_each_members_warnings(
    liggghts_attrition: str, tmp_path: Path
) -> None:
    """chung_ooi_2_al_plane's aluminium sphere has a 7.3e-4 s contact: at its own 2e-6 s
    a step that is 366 steps, no warning; at 2e-5 s 37 steps, fewer than the advisor's
    50 (steps_per_contact, as tests/refmodel/integrate/test_run_warnings.py's scene),
    still resolved, so both members pass in the add-on."""
    result = CliRunner().invoke(
        app,
        [
            "check",
            "--sweep",
            "chung_ooi_2_al_plane",
            "--vary",
            "simulation.timestep=2e-6,2e-5",
            "--report",
            str(tmp_path),
            "--quiet",
        ],
    )
    assert result.exit_code == 0, result.output
    assert "2 of 2 members pass" in result.output
    assert "warnings: steps_per_contact in 1 of 2 members" in result.output
    with (tmp_path / "sweep_check.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["warnings"] for r in rows] == ["", "steps_per_contact"]
    data = json.loads((tmp_path / "sweep_check.json").read_text())
    (flagged,) = data["member_warnings"]
    assert flagged["member"] == 1
    (record,) = flagged["warnings"]
    assert record["code"] == "steps_per_contact" and record["source"] == "reference"
    assert record["step"] is None and "37" in record["message"], record
