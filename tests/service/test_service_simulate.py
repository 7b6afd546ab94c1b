"""``POST /v1/simulate`` and ``/v1/cases/{name}/run``: results, limits (422, 503, 504)."""

from __future__ import annotations

import asyncio
import time
from typing import Any

import httpx
import pytest
from conftest import Mutation, approx, case_dict, drop, hertz_inputs, put, run_named
from fastapi import FastAPI
from fastapi.testclient import TestClient

from refmodel import analytic
from refmodel.case.errors import CaseError
from refmodel.case.files import parse_case
from refmodel.integrate.runner import run_case
from service.app import create_app
from service.settings import Settings


@pytest.fixture(scope="module")
def client() -> TestClient:
    return TestClient(create_app(Settings()))


@pytest.mark.rule("R1", "R2")
def test_a_normal_impact_erodes_as_ghadiri_zhang(client: TestClient) -> None:
    """normal_pw: a 10 mm sphere (2500 kg/m^3) hits the wall at 2 m/s, alpha_e 2e-7 of
    the particle-wall pair (R2)."""
    r = client.post("/v1/simulate", json={"case": case_dict("normal_pw")})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["impacts"] == 1
    assert body["particles"][0]["attrition_erosive"] == approx(
        analytic.erosion_normal_impact(2e-7, 2.0, 2500.0, 0.01), rel=1e-12
    )
    assert "timeseries" not in body  # only on request


def test_simulate_returns_what_refmodel_computes(client: TestClient) -> None:
    """The service transports the run faithfully: every number, to the last bit."""
    r = client.post("/v1/simulate", json={"case": case_dict("oblique_pp_30"), "timeseries": True})
    assert r.status_code == 200, r.text
    body = r.json()
    direct = run_named("oblique_pp_30")
    for k, row in enumerate(body["particles"]):
        assert row["velocity"] == direct.scene.particles.v[k].tolist()
        assert row["omega"] == direct.scene.particles.omega[k].tolist()
        assert row["attrition"] == float(direct.attrition[k])
    series = body["timeseries"]
    assert series["columns"][:3] == ["step", "time", "id"]
    samples = len(direct.samples.step)
    assert len(series["rows"]) == samples * 2
    last = series["rows"][-1]
    assert last[series["columns"].index("vx")] == float(direct.scene.particles.v[1, 0])


def test_a_bundled_case_runs_by_name(client: TestClient) -> None:
    r = client.post("/v1/cases/headon_pp_elastic/run")
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["case"] == "headon_pp_elastic"
    # elastic head-on collision of equal spheres: they swap velocities
    v0 = [p["velocity"] for p in case_dict("headon_pp_elastic")["particles"]]
    v1 = [p["velocity"] for p in body["particles"]]
    assert v1[0] == pytest.approx(v0[1], abs=1e-6) and v1[1] == pytest.approx(v0[0], abs=1e-6)
    r = client.post("/v1/cases/headon_pp_elastic/run", json={"timeseries": True})
    assert len(r.json()["timeseries"]["rows"]) > 2
    assert client.post("/v1/cases/no_such_case/run").status_code == 404
    assert client.post("/v1/cases/bad..name/run").status_code == 422


def _detail(r: httpx.Response) -> list[dict[str, Any]]:
    assert r.status_code == 422, r.text
    return r.json()["detail"]


def test_a_bad_case_is_a_422_with_the_field_path(client: TestClient) -> None:
    d = case_dict("normal_pw")
    d["particles"][0]["diameter"] = -1.0
    (err,) = _detail(client.post("/v1/simulate", json={"case": d}))
    assert err["field"] == "case.particles[0].diameter"
    assert "greater than 0" in err["msg"]
    d = case_dict("normal_pw")
    d["contact"]["settings"]["useVelocityLimit"] = "on"  # without velocityLimit
    (err,) = _detail(client.post("/v1/simulate", json={"case": d}))
    # a check across tables names its field, not the whole case
    assert err["field"] == 'case.interactions."1-1".velocityLimit'
    assert err["loc"] == ["body", "case", "interactions", "1-1", "velocityLimit"]
    assert err["msg"] == "required by useVelocityLimit on"
    assert _detail(client.post("/v1/simulate", json={"case": {}, "extra": 1}))


#: (the change to normal_pw, the path both the loader and the service must print)
BAD_FIELDS = [
    (put("materials.1.poissonsRatio", 0.6), "materials.1.poissonsRatio"),
    (put("interactions.1-2.coefficientFriction", -1.0), 'interactions."1-2".coefficientFriction'),
    (put("particles.0.type", 7), "particles[0].type"),
    (put("particles.0.velocity.2", "fast"), "particles[0].velocity[2]"),
    (put("contact.settings.useVelocityLimit", "on"), 'interactions."1-1".velocityLimit'),
    (drop("interactions.1-2.erosiveWearSeverity"), 'interactions."1-2".erosiveWearSeverity'),
    (drop("interactions.1-2"), 'interactions."1-2"'),
]


@pytest.mark.parametrize("change, path", BAD_FIELDS, ids=[p for _, p in BAD_FIELDS])
def test_422_field_paths_are_spelled_as_the_case_loader_spells_them(
    client: TestClient, change: Mutation, path: str
) -> None:
    d = case_dict("normal_pw")
    change(d)
    with pytest.raises(CaseError) as loaded:
        parse_case(d, "normal_pw.toml")
    assert str(loaded.value).startswith(f"normal_pw.toml: {path}: "), loaded.value
    (err,) = _detail(client.post("/v1/simulate", json={"case": d}))
    assert err["field"] == f"case.{path}"


def test_over_the_work_limit_is_a_422_before_any_work(monkeypatch: pytest.MonkeyPatch) -> None:
    app = create_app(Settings(sim_max_work=5000, sim_max_rows=50))
    client = TestClient(app)

    def no_work(*_: object, **__: object) -> None:
        raise AssertionError("a refused simulation must not start")

    monkeypatch.setattr("service.simulation.run_advised", no_work)
    d = case_dict("normal_pw")  # 1 particle x 3000 steps
    d["simulation"]["duration"] = 1e-2  # 20000 steps
    (err,) = _detail(client.post("/v1/simulate", json={"case": d}))
    assert err["field"] == "case.simulation" and "sim_max_work" in err["msg"]
    assert "20000" in err["msg"]
    # within the work limit, but a time series too long: 61 rows > 50
    (err,) = _detail(client.post("/v1/cases/normal_pw/run", json={"timeseries": True}))
    assert err["field"] == "options.simulation.output_every" and "sim_max_rows" in err["msg"]
    monkeypatch.undo()
    assert client.post("/v1/cases/normal_pw/run").status_code == 200


def _long_case(steps: int = 2_000_000) -> dict[str, Any]:
    d = case_dict("normal_pw")
    d["simulation"]["duration"] = steps * d["simulation"]["timestep"]
    return d


def test_past_the_wall_clock_limit_is_a_504_and_the_worker_is_free_again() -> None:
    app = create_app(Settings(workers=1, queue=0, sim_timeout_s=0.5))
    client = TestClient(app)
    t0 = time.perf_counter()
    r = client.post("/v1/simulate", json={"case": _long_case()})
    took = time.perf_counter() - t0
    assert r.status_code == 504, r.text
    assert "0.5 s" in r.json()["detail"]
    assert took < 3.0  # the run stopped; it would take minutes
    _wait_idle(app)
    # the only worker serves the next request
    assert client.post("/v1/simulate", json={"case": _long_case(steps=50)}).status_code == 200


def _wait_idle(app: FastAPI, timeout: float = 5.0) -> None:
    end = time.monotonic() + timeout
    while app.state.queue.admitted and time.monotonic() < end:
        time.sleep(0.01)
    assert app.state.queue.admitted == 0


def test_a_full_queue_is_a_503_with_retry_after() -> None:
    app = create_app(Settings(workers=1, queue=1, sim_timeout_s=1.5))

    batch = {
        "normalForce": [1.0, 2.0],
        "slidingDistance": [1e-3, 1e-3],
        "impactSpeed": [1.0, 2.0],
        "density": 2500.0,
        "diameter": 1e-3,
        "abrasiveWearSeverity": 1e-3,
        "erosiveWearSeverity": 1e-6,
    }

    async def scenario() -> tuple[list[int], httpx.Response, httpx.Response]:
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://t") as c:
            busy = [
                asyncio.create_task(c.post("/v1/simulate", json={"case": _long_case()}))
                for _ in range(2)
            ]
            while app.state.queue.admitted < 2:  # one runs, one waits
                await asyncio.sleep(0.01)
            refused = await c.post("/v1/simulate", json={"case": _long_case(steps=50)})
            refused_batch = await c.post("/v1/wear/batch", json=batch)  # the same queue
            return [(await t).status_code for t in busy], refused, refused_batch

    codes, refused, refused_batch = asyncio.run(scenario())
    assert refused.status_code == 503 and refused_batch.status_code == 503
    assert int(refused.headers["retry-after"]) >= 1
    assert "work slots" in refused.json()["detail"]
    assert codes == [504, 504]  # the waiting one ran out of time in the queue
    _wait_idle(app)


def test_settings_come_from_the_environment_and_bad_ones_are_named() -> None:
    s = Settings.from_env(
        {
            "ATTRITION_WORKERS": "3",
            "ATTRITION_SIM_TIMEOUT_S": "2.5",
            "ATTRITION_PORT": "9001",
            "UNRELATED": "x",
        }
    )
    assert (s.workers, s.sim_timeout_s, s.port, s.queue) == (3, 2.5, 9001, Settings().queue)
    with pytest.raises(ValueError, match="ATTRITION_QUEUE='many' is not a valid int"):
        Settings.from_env({"ATTRITION_QUEUE": "many"})
    with pytest.raises(ValueError, match="ATTRITION_WORKERS must be > 0"):
        Settings.from_env({"ATTRITION_WORKERS": "0"})


def _series(body: dict[str, Any], name: str, particle: int = 1) -> list[float]:
    ts = body["timeseries"]
    col, ids = ts["columns"].index(name), ts["columns"].index("id")
    return [row[col] for row in ts["rows"] if row[ids] == particle]


def test_contacts_add_the_normal_force_and_overlap_to_the_time_series(client: TestClient) -> None:
    """normal_pw sampled every step, no gravity: the head-on wall contact's normal force
    is the only force, so its sum over the steps times dt is the momentum change (velocity
    Verlet: v_N = v_0 + dt sum f_k, the set-up's and the last force zero); the largest
    sampled overlap is the run's, and Hertz's F_n = 4/3 Y* sqrt(R*) delta^(3/2) holds
    where the damping vanishes (restitution 1)."""
    d = case_dict("normal_pw")
    d["simulation"]["output_every"] = 1
    d.pop("expect")
    r = client.post("/v1/simulate", json={"case": d, "timeseries": True, "contacts": True})
    assert r.status_code == 200, r.text
    body = r.json()
    columns = body["timeseries"]["columns"]
    assert columns[-2:] == ["normalForce", "overlap"]
    fn, overlap = _series(body, "normalForce"), _series(body, "overlap")
    assert fn[0] == 0.0 and fn[-1] == 0.0 and overlap[0] == 0.0 and max(fn) > 0.0
    case = parse_case(d, "normal_pw")
    m = analytic.sphere_mass(0.01, 2500.0)
    dv = body["particles"][0]["velocity"][2] - case.bodies[0].velocity[2]
    assert sum(fn) * case.simulation.timestep == approx(m * dv, rel=1e-9)
    direct = run_case(case, diagnostics=True)
    assert max(overlap) == float(direct.max_overlap.max())

    d["interactions"]["1-2"]["coefficientRestitution"] = 1.0  # no damping: Hertz alone
    r = client.post("/v1/simulate", json={"case": d, "timeseries": True, "contacts": True})
    body = r.json()
    m_eff, r_eff, y_eff = hertz_inputs(parse_case(d, "normal_pw"))
    for f, delta in zip(_series(body, "normalForce"), _series(body, "overlap"), strict=True):
        assert f == approx(4.0 / 3.0 * y_eff * r_eff**0.5 * delta**1.5, rel=1e-12)
    assert max(_series(body, "overlap")) == approx(
        analytic.hertz_max_overlap(m_eff, r_eff, y_eff, 2.0), rel=1e-4
    )


def test_contacts_leave_the_answer_unchanged_and_need_the_time_series(
    client: TestClient,
) -> None:
    d = case_dict("oblique_pp_30")
    plain = client.post("/v1/simulate", json={"case": d, "timeseries": True}).json()
    more = client.post(
        "/v1/simulate", json={"case": d, "timeseries": True, "contacts": True}
    ).json()
    n = len(plain["timeseries"]["columns"])
    assert more["timeseries"]["columns"][:n] == plain["timeseries"]["columns"]
    assert [row[:n] for row in more["timeseries"]["rows"]] == plain["timeseries"]["rows"]
    assert more["particles"] == plain["particles"]
    # a pair: both particles feel the same normal force and overlap
    assert _series(more, "normalForce", 1) == _series(more, "normalForce", 2)
    assert _series(more, "overlap", 1) == _series(more, "overlap", 2)
    (err,) = _detail(client.post("/v1/simulate", json={"case": d, "contacts": True}))
    assert err["field"] == "contacts" and "timeseries" in err["msg"]
