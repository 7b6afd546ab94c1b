"""``POST /v1/sweep``: the table (JSON columns, units, the closed form of erosion), the
CSV equal to ``attrition sweep``'s sweep.csv, the limits (422 before any work), bad axes
(422 naming the field), product and zip counts, the wall-clock limit."""

from __future__ import annotations

import csv
import io
import math
import time
from pathlib import Path
from typing import Any

import httpx
import pytest
from conftest import approx, case_dict
from fastapi.testclient import TestClient
from typer.testing import CliRunner

from attrition.cli import app as cli
from refmodel import analytic
from refmodel.study.sweep.errors import SweepError
from refmodel.study.sweep.files import parse_vary
from refmodel.study.sweep.folder import CSV_NAME
from refmodel.study.sweep.spec import make_sweep
from service.app import create_app
from service.settings import Settings

#: normal_pw: a 10 mm sphere (2500 kg/m^3) onto a wall, no gravity, the pair's
#: erosiveWearSeverity 2e-7 s^2/kg
ALPHA_E, DENSITY, DIAMETER = 2e-7, 2500.0, 0.01


@pytest.fixture(scope="module")
def client() -> TestClient:
    return TestClient(create_app(Settings()))


def _sweep(client: TestClient, axes: list[dict[str, Any]], **more: Any) -> httpx.Response:
    return client.post("/v1/sweep", json={"case": case_dict("normal_pw"), "axes": axes, **more})


def _detail(r: httpx.Response) -> list[dict[str, Any]]:
    assert r.status_code == 422, r.text
    return list(r.json()["detail"])


def test_a_head_on_speed_sweep_erodes_as_ghadiri_zhang(client: TestClient) -> None:
    # from 1 m/s: slower, the contact has not ended when normal_pw's run does
    r = _sweep(client, [{"path": "impact.speed", "linspace": [1.0, 4.5, 8]}])
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "application/json"
    body = r.json()
    assert body["members"] == 8 and body["case"] == "normal_pw" and body["seed"] is None
    assert body["mode"] == "standard" and body["combine"] == "product"
    (axis,) = body["axes"]
    speeds = [1.0 + 0.5 * k for k in range(8)]
    assert axis == {
        "path": "impact.speed",
        "unit": "m/s",
        "generator": "linspace",
        "arguments": [1.0, 4.5, 8.0],
        "values": approx(speeds, rel=1e-15),
    }
    cols, units = body["columns"], body["units"]
    assert list(cols) == list(units)
    assert list(cols)[:3] == ["member", "impact.speed", "vx_1"]
    assert list(cols)[-2:] == ["no_contact", "warnings"]
    assert units["impact.speed"] == "m/s" and units["max_overlap"] == "m"
    assert units["attrition_erosive_1"] == "1" and units["contact_duration"] == "s"
    assert cols["member"] == list(range(8))
    for u, erosive, total in zip(
        cols["impact.speed"], cols["attrition_erosive_1"], cols["attrition_1"], strict=True
    ):
        closed = analytic.erosion_normal_impact(ALPHA_E, u, DENSITY, DIAMETER)
        assert closed == approx(ALPHA_E * u**2 * DENSITY * DIAMETER, rel=1e-15)
        assert erosive == approx(closed, rel=1e-12)
        assert total >= erosive
    # the rebound: the pair's coefficientRestitution 0.7, to the case's tolerance
    assert cols["restitution"] == approx([0.7] * 8, abs=1e-4)
    # head-on: no tangential velocity before, so no tangential restitution (NaN: null)
    assert cols["tangential_restitution"] == [None] * 8
    assert cols["no_contact"] == [None] * 8
    # 1 to 4.5 m/s with normal_pw's step: resolved, no warning
    assert cols["warnings"] == [None] * 8 and body["warnings"] == [[]] * 8
    assert body["elapsed_s"] > 0.0


def test_product_and_zip_counts_and_order(client: TestClient) -> None:
    speed = {"path": "impact.speed", "values": [1.0, 2.0, 3.0]}
    r = _sweep(client, [speed, {"path": "impact.angle", "values": [0.0, 40.0]}])
    assert r.status_code == 200, r.text
    cols = r.json()["columns"]
    assert r.json()["members"] == 6
    assert cols["impact.speed"] == [1.0, 1.0, 2.0, 2.0, 3.0, 3.0]  # the first axis slowest
    assert cols["impact.angle"] == [0.0, 40.0] * 3
    # an oblique impact slides: the particle spins after it, a head-on one does not
    assert [w != 0.0 for w in cols["omegay_1"]] == [False, True] * 3
    r = _sweep(client, [speed, {"path": "impact.angle", "linspace": [0.0, 40.0, 3]}], combine="zip")
    assert r.status_code == 200, r.text
    assert r.json()["members"] == 3
    assert r.json()["columns"]["impact.angle"] == [0.0, 20.0, 40.0]


def _cli_csv(tmp_path: Path, vary: list[str], seed: int | None = None) -> bytes:
    out = tmp_path / "cli"
    args = ["sweep", "normal_pw", *(f"--vary={v}" for v in vary), "--out", str(out), "--quiet"]
    if seed is not None:
        args += ["--seed", str(seed)]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, res.output
    return (out / CSV_NAME).read_bytes()


def test_csv_is_the_bytes_of_the_cli_sweep_csv(client: TestClient, tmp_path: Path) -> None:
    """The same sweep (a listed axis and a seeded random one) through the command line
    and through the service: the same bytes; the JSON holds the same numbers."""
    axes = [
        {"path": "impact.speed", "values": [1.0, 3.0]},
        {"path": "impact.angle", "uniform": [0.0, 60.0, 3]},
    ]
    r = _sweep(client, axes, seed=5)
    csv_reply = client.post(
        "/v1/sweep",
        json={"case": case_dict("normal_pw"), "axes": axes, "seed": 5},
        headers={"accept": "text/csv"},
    )
    assert csv_reply.status_code == 200, csv_reply.text
    assert csv_reply.headers["content-type"] == "text/csv; charset=utf-8"
    expected = _cli_csv(tmp_path, ["impact.speed=1,3", "impact.angle=uniform:0:60:3"], seed=5)
    assert csv_reply.content == expected

    body = r.json()
    assert body["seed"] == 5
    table = list(csv.reader(io.StringIO(expected.decode())))
    header, cells = table[0], table[1:]
    assert list(body["columns"]) == header
    for n, name in enumerate(header):
        for row, value in zip(cells, body["columns"][name], strict=True):
            text = row[n]
            if name in ("no_contact", "warnings") or text == "" or math.isnan(float(text)):
                text_column = name in ("no_contact", "warnings")
                assert value == (text or None) if text_column else value is None
            else:
                assert value == float(text)  # the same double, both ways


def test_a_drawn_seed_is_returned_and_repeats_the_sweep(client: TestClient) -> None:
    axes = [{"path": "impact.angle", "uniform": [0.0, 60.0, 2]}]
    first = _sweep(client, axes).json()
    assert isinstance(first["seed"], int)
    again = _sweep(client, axes, seed=first["seed"]).json()
    assert again["axes"][0]["values"] == first["axes"][0]["values"]
    assert again["sweep_hash"] == first["sweep_hash"]


def _cli_message(case: Any, vary: list[str], combine: str = "product") -> str:
    """What the sweep module says about these axes (from the command line's syntax),
    without the axis label it puts first."""
    with pytest.raises(SweepError) as err:
        make_sweep(case, [parse_vary(v) for v in vary], combine)  # type: ignore[arg-type]
    return str(err.value).partition(": ")[2]


#: (axes, combine, the field named, a part of the reason)
BAD_AXES: list[tuple[list[dict[str, Any]], str, str, str]] = [
    ([{"path": "materials.3.youngsModulus", "values": [1e7]}], "product", "axes[0].path",
     "materials has no key '3' (keys: 1, 2)"),
    ([{"path": "impact.speed", "values": [1.0]}, {"path": "particles.1.velocity", "values": [1]}],
     "product", "axes[1].path", "is not a number of the case (it is a list)"),
    ([{"path": "impact.angle", "values": [95.0]}], "product", "axes[0]",
     "95.0 deg is outside 0..90"),
    ([{"path": "impact.sped", "values": [1.0]}], "product", "axes[0]", "not an impact helper"),
    ([{"path": "impact.speed", "values": [1.0]}, {"path": "impact.speed", "values": [2.0]}],
     "product", "axes[1]", "impact.speed is varied twice (also by axes[0])"),
    ([{"path": "impact.speed", "linspace": [1.0, 2.0, 0.5]}], "product", "axes[0].linspace",
     "the count must be a whole number >= 1, not 0.5"),
    ([{"path": "impact.speed", "logspace": [0.0, 2.0, 3]}], "product", "axes[0].logspace",
     "logspace needs start and stop > 0, not 0 and 2"),
    ([{"path": "impact.speed", "uniform": [2.0, 1.0, 3]}], "product", "axes[0].uniform",
     "uniform needs start <= stop, not 2 > 1"),
    ([{"path": "impact.speed"}], "product", "axes[0]", "give exactly one of values, linspace"),
    ([{"path": "impact.speed", "values": [1.0], "linspace": [1, 2, 2]}], "product", "axes[0]",
     "not 2"),
    ([{"path": "impact.speed", "values": []}], "product", "axes[0].values",
     "give at least one value"),
    ([{"path": "impact.speed", "linspace": [1.0, 2.0]}], "product", "axes[0].linspace",
     "at least 3 items"),
    ([{"path": "impact.speed", "values": [1.0, 2.0]}, {"path": "impact.angle", "values": [0.0]}],
     "zip", "combine", "zipped axes need as many values each"),
    ([{"path": "materials.1.poissonsRatio", "values": [0.3, 0.7]}], "product", "axes",
     "member 1 (materials.1.poissonsRatio=0.7): materials.1.poissonsRatio: Input should be "
     "less than or equal to 0.5"),
    ([], "product", "axes", "at least 1 item"),
]  # fmt: skip


@pytest.mark.parametrize(
    "axes, combine, field, reason", BAD_AXES, ids=[f"{b[2]}:{b[3][:24]}" for b in BAD_AXES]
)
def test_bad_axes_are_a_422_naming_the_field(
    client: TestClient, axes: list[dict[str, Any]], combine: str, field: str, reason: str
) -> None:
    errors = _detail(_sweep(client, axes, combine=combine))
    assert [e["field"] for e in errors] == [field], errors
    assert reason in errors[0]["msg"], errors


def test_bad_axes_give_the_sweep_modules_reasons(client: TestClient) -> None:
    """The service's reason is the one the command line prints for the same axis."""
    from conftest import variant

    case = variant("normal_pw")
    for vary, axes in [
        (["materials.3.youngsModulus=1"], [{"path": "materials.3.youngsModulus", "values": [1]}]),
        (["impact.angle=95"], [{"path": "impact.angle", "values": [95.0]}]),
        (["impact.speed=linspace:1:2:0.5"], [{"path": "impact.speed", "linspace": [1, 2, 0.5]}]),
    ]:  # fmt: skip
        (err,) = _detail(_sweep(client, axes))
        assert err["msg"] == _cli_message(case, vary)


def test_a_case_the_ensemble_cannot_run_is_named(client: TestClient) -> None:
    d = case_dict("oblique_pp_30")
    d.pop("expect")  # it names the two particles
    third = {**d["particles"][1], "position": [0.0, 0.5, 0.0]}
    d["particles"].append(third)
    r = client.post(
        "/v1/sweep", json={"case": d, "axes": [{"path": "impact.speed", "values": [1]}]}
    )
    (err,) = _detail(r)
    assert err["field"] == "case" and "one or two particles" in err["msg"]
    d = case_dict("normal_pw")
    d["particles"][0]["diameter"] = -1.0  # the case's own validation, as /v1/simulate's
    r = client.post(
        "/v1/sweep", json={"case": d, "axes": [{"path": "impact.speed", "values": [1]}]}
    )
    (err,) = _detail(r)
    assert err["field"] == "case.particles[0].diameter"


def test_over_the_limits_is_a_422_before_any_work(monkeypatch: pytest.MonkeyPatch) -> None:
    client = TestClient(
        create_app(Settings(sweep_max_members=50, sweep_max_work=60_000, sweep_max_steps=4000))
    )

    def no_work(*_: object, **__: object) -> None:
        raise AssertionError("a refused sweep must not start")

    # neither the members' validation nor the run may start
    monkeypatch.setattr("service.sweep.run_chunks", no_work)
    monkeypatch.setattr("refmodel.study.sweep.spec.Sweep.validate", no_work)
    speed = {"path": "impact.speed", "linspace": [1.0, 4.0, 10]}
    angle = {"path": "impact.angle", "linspace": [0.0, 60.0, 6]}
    (err,) = _detail(_sweep(client, [speed, angle]))  # 60 members
    assert err["field"] == "axes"
    assert (
        err["msg"] == "the sweep has 10 x 6 = 60 members, over the limit of 50 (sweep_max_members)"
    )
    # 30 members x 3000 steps
    (err,) = _detail(_sweep(client, [speed, {**angle, "linspace": [0.0, 60.0, 3]}]))
    assert err["field"] == "axes"
    assert err["msg"] == (
        "30 members x 3000 steps = 90000 member-steps exceeds the limit of 60000 (sweep_max_work)"
    )
    # the steps of the longest member, set by an axis
    long = {"path": "simulation.duration", "values": [1.5e-3, 2.5e-3]}
    (err,) = _detail(_sweep(client, [long]))
    assert (
        err["field"] == "axes[0]" and "5000 steps" in err["msg"] and "sweep_max_steps" in err["msg"]
    )
    # an axis too long to generate its values is refused from its count, at once
    t0 = time.perf_counter()
    (err,) = _detail(_sweep(client, [{"path": "impact.speed", "linspace": [1.0, 2.0, 1e12]}]))
    assert time.perf_counter() - t0 < 1.0
    assert err["field"] == "axes[0].linspace" and "sweep_max_members" in err["msg"]
    monkeypatch.undo()
    r = _sweep(client, [{"path": "impact.speed", "values": [1.0, 2.0]}])
    assert r.status_code == 200, r.text


def test_past_the_wall_clock_limit_is_a_504_and_the_worker_is_free_again() -> None:
    app = create_app(Settings(workers=1, queue=0, sim_timeout_s=0.3, sweep_max_steps=100_000,
                              sweep_max_work=10_000_000))  # fmt: skip
    client = TestClient(app)
    long = {"path": "simulation.duration", "values": [0.05]}  # 100,000 steps: some 40 s
    t0 = time.perf_counter()
    r = _sweep(client, [long])
    assert r.status_code == 504, r.text
    assert time.perf_counter() - t0 < 3.0
    end = time.monotonic() + 5.0
    while app.state.queue.admitted and time.monotonic() < end:
        time.sleep(0.01)
    assert app.state.queue.admitted == 0
    short = {"path": "simulation.duration", "values": [1e-5]}
    assert _sweep(client, [short]).status_code == 200


def test_the_operation_is_documented(client: TestClient) -> None:
    op = client.get("/openapi.json").json()["paths"]["/v1/sweep"]["post"]
    assert set(op["responses"]["200"]["content"]) == {"application/json", "text/csv; charset=utf-8"}
    for code in ("422", "503", "504"):
        assert code in op["responses"]
    schemas = client.get("/openapi.json").json()["components"]["schemas"]
    axis = schemas["SweepAxis"]["properties"]
    assert "impact.angle" in axis["path"]["description"]
    assert "examples" in schemas["SweepAxis"] and "examples" in axis["path"]
    response = schemas["SweepResponse"]["properties"]
    assert (
        response["elapsed_s"]["unit"] == "s" and "sweep.csv" in response["columns"]["description"]
    )
