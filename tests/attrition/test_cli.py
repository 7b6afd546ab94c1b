"""The attrition command line and the files a run writes."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from conftest import BUNDLED, CASES
from typer.testing import CliRunner

from attrition.cli import app

runner = CliRunner()


def test_run_writes_summary_timeseries_and_plot(tmp_path: Path) -> None:
    out = tmp_path / "out"
    result = runner.invoke(app, ["run", str(CASES / "oblique_pp_30.toml"), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "attrition" in result.output
    summary = json.loads((out / "summary.json").read_text())
    for key in ("case", "steps", "time", "timestep", "effects", "elapsed_s", "particles"):
        assert key in summary
    assert summary["case"] == "oblique_pp_30"
    assert summary["steps"] == 3000
    assert summary["time"] == summary["steps"] * summary["timestep"]
    assert "erosion" in summary["effects"] and "coating" not in summary["effects"]
    (p1, p2) = summary["particles"]
    for key in (
        "id",
        "type",
        "radius",
        "mass",
        "position",
        "velocity",
        "omega",
        "attrition",
        "attritionFlux",
        "attrition_erosive",
        "attrition_abrasive",
    ):
        assert key in p1 and key in p2
    with open(out / "timeseries.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["id"] for r in rows} == {"1", "2"}
    final = [r for r in rows if int(r["step"]) == summary["steps"]]
    assert [float(r["attrition"]) for r in final] == [p1["attrition"], p2["attrition"]]
    assert (out / "attrition.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_run_refuses_a_bad_case_and_writes_nothing(tmp_path: Path) -> None:
    bad = tmp_path / "bad_case.toml"
    text = (CASES / "normal_pw.toml").read_text().replace('"normal_pw"', '"bad_case"')
    bad.write_text(text.replace("poissonsRatio = 0.45", "poissonsRatio = 0.7"))
    out = tmp_path / "out"
    result = runner.invoke(app, ["run", str(bad), "--out", str(out)])
    assert result.exit_code == 2
    assert "materials.1.poissonsRatio" in result.output
    assert not out.exists()


def test_explain_lists_every_stage_with_a_reason() -> None:
    result = runner.invoke(app, ["run", str(CASES / "normal_pw.toml"), "--explain"])
    assert result.exit_code == 0
    assert "+ erosion" in result.output
    assert "- coating" in result.output and "coatingAttrition is off" in result.output


def test_cases_lists_the_bundled_cases() -> None:
    result = runner.invoke(app, ["cases"])
    assert result.exit_code == 0
    for name in BUNDLED:
        assert name in result.output
