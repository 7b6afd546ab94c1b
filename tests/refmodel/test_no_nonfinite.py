"""Property: over random scenes, a run is refused (UnresolvedRun, or the case's own
validation) or every number of its summary.json, of the service's answer and of its
sweep row is finite (docs/model.md, "Time step").

Scenes are normal_pw (a sphere onto a wall) and headon_pp_damped (two spheres) with
speeds over 1e-3 .. 1e300 m/s, time steps over 1e-9 .. 1e-2 s and Young's moduli over
5e6 .. 5e11 Pa, at most 400 steps: from well resolved to tunnelling and overflow."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest
from conftest import case_dict
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from refmodel.case.errors import CaseError
from refmodel.case.files import parse_case
from refmodel.integrate.output import summary, timeseries_rows
from refmodel.study.runs import run_advised
from refmodel.study.sweep.chunks import run_chunks
from refmodel.study.sweep.spec import AxisSpec, make_sweep
from refmodel.study.sweep.table import columns, rows
from refmodel.study.sweep.values import Values
from service.app import create_app
from service.settings import Settings


@st.composite
def scenes(draw: st.DrawFn) -> dict[str, Any]:
    name = draw(st.sampled_from(["normal_pw", "headon_pp_damped"]))
    data = case_dict(name)
    data.pop("expect", None)
    speed = 10.0 ** draw(st.floats(-3.0, 300.0))
    dt = 10.0 ** draw(st.floats(-9.0, -2.0))
    youngs = 10.0 ** draw(st.floats(math.log10(5e6), math.log10(5e11)))
    steps = draw(st.integers(1, 400))
    data["simulation"].update(timestep=dt, duration=steps * dt, output_every=max(1, steps // 4))
    data["simulation"].pop("skin", None)
    for material in data["materials"].values():
        material["youngsModulus"] = youngs
    first = data["particles"][0]
    direction = -1.0 if name == "normal_pw" else 1.0
    first["velocity"] = (
        [0.0, 0.0, direction * speed]
        if name == "normal_pw"
        else [
            direction * speed,
            0.0,
            0.0,
        ]
    )
    return data


def _finite(value: Any) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, dict):
        return all(_finite(v) for v in value.values())
    if isinstance(value, list | tuple):
        return all(_finite(v) for v in value)
    return True


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_summary_and_timeseries_are_finite_or_refused(data: dict[str, Any]) -> None:
    try:
        case = parse_case(data, data["name"])
        result = run_advised(case)
    except CaseError:
        return  # refused (the validation, or UnresolvedRun): nothing to present
    out = summary(result)
    json.dumps(out, allow_nan=False)  # raises on a non-finite number
    _, table = timeseries_rows(result)
    assert _finite(table)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_a_sweep_row_is_finite_or_the_sweep_refused(data: dict[str, Any]) -> None:
    try:
        case = parse_case(data, data["name"])
        sweep = make_sweep(
            case,
            [AxisSpec("simulation.duration", Values("values", (case.simulation.duration,)), "x")],
        )
        sweep.validate()
        (block,) = list(run_chunks(sweep))
    except CaseError:
        return
    members, results = block
    names = [c.name for c in columns(sweep)]
    (row,) = list(rows(sweep, members, results))
    for name, cell in zip(names, row, strict=True):
        if name in ("no_contact", "warnings") or cell == "":
            continue
        assert math.isfinite(float(cell)), (name, cell)


@pytest.fixture(scope="module")
def client() -> TestClient:
    return TestClient(create_app(Settings()))


@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(data=scenes())
def test_the_service_answers_are_finite_or_422(data: dict[str, Any], client: TestClient) -> None:
    r = client.post("/v1/simulate", json={"case": data, "timeseries": True})
    assert r.status_code in (200, 422), r.text
    assert _finite(json.loads(r.text))  # json.loads reads NaN and Infinity as floats
    axes = [{"path": "simulation.duration", "values": [data["simulation"]["duration"]]}]
    r = client.post("/v1/sweep", json={"case": data, "axes": axes})
    assert r.status_code in (200, 422), r.text
    assert _finite(json.loads(r.text))
