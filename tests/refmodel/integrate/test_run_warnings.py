"""Warnings travel with the numbers (docs/model.md, "Warnings"): one scene a code of
refmodel.integrate.run_warnings.WARNINGS, and each code found where a user reads the
numbers: summary.json, the service's answers (/v1/simulate, /v1/sweep), a sweep's csv
(its ``warnings`` column) and a check's report (report.json and report.md).

The scenes are bundled cases made to raise the code: the advisor's two from the
advisor's own test (tests/refmodel/study/test_advisor.py), the stepper's from
tests/refmodel/integrate/test_hard_cases.py's measurements. ``tunnelling`` is a
refusal everywhere but a check with --allow-unresolved (and the library's opt-out),
so it is found in summary.json of the opt-out and in the check's report, and the
service refuses it (tests/refmodel/integrate/test_refusal.py)."""

from __future__ import annotations

import csv
import json
import shlex
import sys
from pathlib import Path
from typing import Any

import pytest
from conftest import ROOT, case_dict
from fastapi.testclient import TestClient

from harness.check.compare import check_case
from harness.check.report import report_json, report_markdown
from harness.engines.registry import production_engine
from refmodel.case.files import parse_case
from refmodel.integrate.output import write_outputs
from refmodel.integrate.run_warnings import WARNINGS, RunWarning, codes
from refmodel.study.runs import run_advised
from refmodel.study.sweep.folder import CSV_NAME
from refmodel.study.sweep.run import run_sweep
from refmodel.study.sweep.spec import AxisSpec, make_sweep
from refmodel.study.sweep.values import Values
from service.app import create_app
from service.settings import Settings

#: the exec example engine: refmodel behind the protocol (docs/harness.md)
EXAMPLE = Path(__file__).resolve().parents[2] / "harness" / "engines" / "programs"
EXAMPLE = EXAMPLE / "reference_engine.py"


def _engine(tmp_path: Path) -> str:
    """``exec:`` a wrapper running the example with this interpreter and checkout."""
    wrapper = tmp_path / "engine"
    command = " ".join(shlex.quote(a) for a in (sys.executable, str(EXAMPLE)))
    wrapper.write_text(
        f"#!/bin/sh\nexport PYTHONPATH={shlex.quote(str(ROOT))}${{PYTHONPATH:+:$PYTHONPATH}}\n"
        f'exec {command} "$@"\n'
    )
    wrapper.chmod(0o755)
    return f"exec:{wrapper}"


def _scene(name: str, **changes: Any) -> dict[str, Any]:
    """Bundled case ``name`` as a mapping, with ``simulation.X`` / ``particles[0].X``
    changes; no [[expect]] (they hold for the case as written)."""
    data = case_dict(name)
    data.pop("expect", None)
    for path, value in changes.items():
        table, key = path.split(".")
        node = data["particles"][0] if table == "particle" else data[table]
        node[key] = value
    return data


#: code -> a scene that raises it
SCENES: dict[str, dict[str, Any]] = {
    # 2e-5 s gives the aluminium sphere's 7.3e-4 s contact 37 steps (the advisor's test)
    "steps_per_contact": _scene("chung_ooi_2_al_plane", **{"simulation.timestep": 2.0e-5}),
    # at 0.01 m/s, 2.5e-5 s is 23 % of the Rayleigh time 1.07e-4 s, still 53 steps a contact
    "rayleigh_time": _scene(
        "chung_ooi_2_al_plane",
        **{
            "simulation.timestep": 2.5e-5,
            "simulation.duration": 3.0e-3,
            "particle.velocity": [0.0, 0.0, -0.01],
        },
    ),
    # normal_pw's 1.05e-3 s contact in steps of 5e-4 s: omega dt above 1; 2 m/s moves
    # 1e-3 m a step, a fifth of the radius (no tunnelling)
    "contact_too_stiff": _scene(
        "normal_pw", **{"simulation.timestep": 5.0e-4, "simulation.duration": 5.0e-3}
    ),
    # 5e6 Pa at 100 m/s: the Hertz overlap would exceed the radius (test_hard_cases)
    "small_strain": _scene("normal_pw", **{"particle.velocity": [0.0, 0.0, -100.0]}),
    # 1e308 m/s: tunnels from the start
    "tunnelling": _scene("normal_pw", **{"particle.velocity": [0.0, 0.0, -1e308]}),
}
#: the codes a run refuses outside a check's --allow-unresolved
REFUSED = {"tunnelling"}


def test_every_code_has_a_scene_and_a_row_in_the_docs() -> None:
    assert set(SCENES) == set(WARNINGS)
    table = (ROOT / "docs" / "model.md").read_text()
    section = table.split("## Warnings", 1)[1].split("\n## ", 1)[0]
    for code in WARNINGS:
        assert f"| `{code}` |" in section, code


def test_a_record_has_a_known_code_and_its_fields() -> None:
    with pytest.raises(ValueError, match="unknown warning code 'nope'"):
        RunWarning("nope", None, None, "")
    w = RunWarning("small_strain", 3, 12, "deep")
    assert w.record() == {"code": "small_strain", "particle": 3, "step": 12, "message": "deep"}
    assert codes([w, w, RunWarning("tunnelling", 1, 2, "")]) == "small_strain;tunnelling"
    assert codes([]) == ""


def _codes_of(records: list[dict[str, Any]]) -> set[str]:
    return {r["code"] for r in records}


@pytest.mark.parametrize("code", sorted(SCENES))
def test_summary_json_carries_the_warning(code: str, tmp_path: Path) -> None:
    case = parse_case(SCENES[code], "scene")
    result = run_advised(case, allow_unresolved=code in REFUSED)
    files = write_outputs(result, tmp_path)
    found = json.loads(files["summary"].read_text())["warnings"]
    assert code in _codes_of(found), found
    for r in found:
        assert set(r) == {"code", "particle", "step", "message"} and r["message"]
        # the advisor's are found before the run; the stepper's name the step and the sphere
        if r["code"] in ("steps_per_contact", "rayleigh_time"):
            assert r["step"] is None and r["particle"] is None
        else:
            assert isinstance(r["step"], int) and r["particle"] == 1


@pytest.fixture(scope="module")
def client() -> TestClient:
    return TestClient(create_app(Settings()))


@pytest.mark.parametrize("code", sorted(set(SCENES) - REFUSED))
def test_the_service_answers_carry_the_warning(code: str, client: TestClient) -> None:
    r = client.post("/v1/simulate", json={"case": SCENES[code]})
    assert r.status_code == 200, r.text
    assert code in _codes_of(r.json()["warnings"])
    axis = {"path": "simulation.duration", "values": [SCENES[code]["simulation"]["duration"]]}
    r = client.post("/v1/sweep", json={"case": SCENES[code], "axes": [axis]})
    assert r.status_code == 200, r.text
    body = r.json()
    (member,) = body["warnings"]
    assert code in _codes_of(member)
    assert code in body["columns"]["warnings"][0].split(";")
    assert body["units"]["warnings"] == ""
    # the csv answer is attrition sweep's: the column there too
    r = client.post(
        "/v1/sweep", json={"case": SCENES[code], "axes": [axis]}, headers={"Accept": "text/csv"}
    )
    (row,) = csv.DictReader(r.text.splitlines())
    assert code in row["warnings"].split(";")


@pytest.mark.parametrize("code", sorted(set(SCENES) - REFUSED))
def test_the_sweep_csv_has_the_codes(code: str, tmp_path: Path) -> None:
    case = parse_case(SCENES[code], "scene")
    duration = case.simulation.duration
    spec = AxisSpec("simulation.duration", Values("values", (duration, duration)), "vary[0]")
    run_sweep(make_sweep(case, [spec]), tmp_path)
    rows = list(csv.DictReader((tmp_path / CSV_NAME).read_text().splitlines()))
    assert len(rows) == 2
    for row in rows:
        assert code in row["warnings"].split(";"), row["warnings"]


def test_a_member_without_warnings_has_an_empty_cell(tmp_path: Path) -> None:
    case = parse_case(_scene("normal_pw"), "scene")
    spec = AxisSpec("impact.speed", Values("values", (1.0, 2.0)), "vary[0]")
    run_sweep(make_sweep(case, [spec]), tmp_path)
    rows = list(csv.DictReader((tmp_path / CSV_NAME).read_text().splitlines()))
    assert [row["warnings"] for row in rows] == ["", ""]


@pytest.mark.parametrize("code", sorted(SCENES))
def test_the_check_report_carries_the_warning(code: str, tmp_path: Path) -> None:
    """The exec example engine (refmodel behind the protocol) as the production engine:
    the report lists the reference's warnings, json and markdown, on the case's line."""
    engine = production_engine(_engine(tmp_path))
    case = parse_case(SCENES[code], "scene")
    refused = code in REFUSED
    report = check_case(
        case, engine, engine.find() or "", tmp_path / "run", allow_unresolved=refused
    )
    assert code in report.warning_codes
    (listed,) = json.loads(report_json([report]))["reports"]
    assert code in _codes_of(listed["warnings"])
    assert all(w["source"] == "reference" for w in listed["warnings"])
    lines = report_markdown([report]).splitlines()
    line = next(x for x in lines if x.startswith(f"## {case.name}:"))
    assert code in line.split("(warnings: ", 1)[1], line
    if not refused:
        assert report.passed, report.failure_message()  # a warning is not a failure


def test_the_openapi_schema_documents_the_records(client: TestClient) -> None:
    schemas = client.get("/openapi.json").json()["components"]["schemas"]
    record = schemas["RunWarningRecord"]
    assert set(record["properties"]) == {"code", "particle", "step", "message"}
    for code in WARNINGS:  # each code named in the field's description
        assert code in record["properties"]["code"]["description"], code
    for response in ("SimulateResponse", "SweepResponse"):
        assert "warnings" in schemas[response]["required"], response
