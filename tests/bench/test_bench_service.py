"""The service benchmark's pieces that can be checked without timing anything: the bare
baseline takes what the service takes, a real wrk run's output is read right, and the fast
one-contact path of the service gives wear_batch's bits at the limits' edges."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from typing import Any

import numpy as np
import pytest
from conftest import approx, limits_hit
from fastapi.testclient import TestClient

from bench.bare_app import app as bare_app
from bench.service import (
    BARE,
    CONNECTIONS,
    SINGLE,
    THREADS,
    lua_script,
    parse_wrk,
    summarise_single,
    uvicorn_server,
)
from service.app import create_app
from service.routes.wear import compute, compute_one, decode_batch, encode_batch
from service.schemas import WearBatchRequest, WearRequest

#: a wrk ``done`` hook: wrk's own figures of the run (requests, duration in us, non-2xx
#: answers, socket errors, latency percentiles in us), one JSON line after its report
DONE_HOOK = """
done = function(summary, latency, requests)
  local e = summary.errors
  io.write(string.format(
    '\\n{"requests": %d, "duration_us": %d, "status": %d, "socket": %d, '
    .. '"p50": %.17g, "p75": %.17g, "p90": %.17g, "p99": %.17g}\\n',
    summary.requests, summary.duration, e.status, e.connect + e.read + e.write + e.timeout,
    latency:percentile(50), latency:percentile(75), latency:percentile(90),
    latency:percentile(99)))
end
"""


@pytest.fixture(scope="module")
def wrk_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[str, dict[str, Any]]]:
    """wrk (the bench's threads and connections, 1 s) against the bare app served by
    uvicorn as the bench serves it, POSTing the bench's contact to /v1/wear and to a
    path that does not exist: its report, and its own figures (DONE_HOOK)."""
    from conftest import required_engine

    wrk = required_engine(
        shutil.which("wrk"), "wrk is missing", "installs it (make apt)", also_ci=True
    )
    script = tmp_path_factory.mktemp("wrk") / "post.lua"
    script.write_text(lua_script(SINGLE) + DONE_HOOK)
    runs = {}
    with uvicorn_server(BARE, workers=1) as server:
        for name, path in (("ok", "/v1/wear"), ("missing", "/nothing")):
            done = subprocess.run(
                [wrk, f"-t{THREADS}", f"-c{CONNECTIONS}", "-d1s", "--latency", "-s", str(script)]
                + [server.url + path],
                capture_output=True,
                text=True,
                timeout=60,
                check=True,
            )
            report, own = done.stdout.rstrip().rsplit("\n", 1)
            runs[name] = (report, json.loads(own))
    return runs


def _latency_digits(report: str, percent: int) -> float:
    """The resolution (ms) of wrk's printed ``percent`` latency: 2 decimals in its unit."""
    line = next(ln for ln in report.splitlines() if ln.strip().startswith(f"{percent}%"))
    unit = {"us": 1e-3, "ms": 1.0, "s": 1e3}[line.strip()[-2:].lstrip("0123456789.")]
    return 0.005 * unit


def test_wrk_output_is_parsed(wrk_runs: dict[str, tuple[str, dict[str, Any]]]) -> None:
    """parse_wrk on wrk's real reports, against wrk's own figures of the same runs: the
    counts exactly, each latency to the 2 decimals wrk prints (in us, ms or s), the rate
    to its 2 decimals of requests over the run's duration."""
    for name, (report, own) in wrk_runs.items():
        got = parse_wrk(report)
        assert got["requests"] == own["requests"] > 0, name
        assert got["non_2xx"] == own["status"] and got["socket_errors"] == own["socket"], name
        for percent in (50, 75, 90, 99):
            # wrk prints its figure rounded to 2 decimals: half a digit off at most, and
            # exactly half at a tie (1535 us printed 1.53ms), which doubles see as
            # 1.2e-16 ms more (1.5350000000000001 - 1.53): hence the 1e-12 of a half digit
            half_digit = _latency_digits(report, percent) * (1 + 1e-12)
            expected = own[f"p{percent}"] * 1e-3  # us to ms
            assert got[f"p{percent}_ms"] == approx(expected, abs=half_digit), (name, percent)
        rate = own["requests"] / (own["duration_us"] * 1e-6)
        assert got["requests_per_s"] == approx(rate, abs=0.005), name
    assert wrk_runs["ok"][1]["status"] == 0 and wrk_runs["ok"][1]["socket"] == 0
    assert wrk_runs["missing"][1]["status"] == wrk_runs["missing"][1]["requests"]
    report = wrk_runs["ok"][0]
    cut = "\n".join(ln for ln in report.splitlines() if not ln.strip().startswith("50%"))
    with pytest.raises(ValueError, match="Requests/sec"):
        parse_wrk(cut)


def test_summary_pairs_rounds() -> None:
    rows = [
        {
            "round": k,
            "app": app,
            "requests_per_s": rps,
            "p50_ms": 1.0,
            "p99_ms": 2.0,
            "server_cpu_us": 100.0,
        }
        for k, app, rps in (
            (1, "bare", 1000.0),
            (1, "ours", 800.0),
            (2, "bare", 500.0),
            (2, "ours", 450.0),
            (3, "bare", 2000.0),
            (3, "ours", 1400.0),
        )
    ]
    s = summarise_single(rows)
    assert s["ratio_per_round"] == [0.8, 0.9, 0.7]
    assert s["ratio"] == 0.8 and s["median"]["bare"]["requests_per_s"] == 1000.0


def test_lua_script_posts_the_body() -> None:
    script = lua_script(SINGLE)
    assert 'wrk.method = "POST"' in script and "application/json" in script
    body = script.split("wrk.body = [[", 1)[1].rsplit("]]", 1)[0]
    assert json.loads(body) == SINGLE


def test_bare_app_takes_what_the_service_takes() -> None:
    bare, ours = TestClient(bare_app), TestClient(create_app())
    for body in (SINGLE, {k: v for k, v in SINGLE.items() if not k.endswith("Limit")}):
        got = [c.post("/v1/wear", json=body) for c in (bare, ours)]
        assert [r.status_code for r in got] == [200, 200]
        assert set(got[0].json()) == set(got[1].json())
        assert set(got[0].json()["limits"]) == set(got[1].json()["limits"])
    for wrong in ({**SINGLE, "density": -1.0}, {**SINGLE, "extra": 1.0}):
        assert [c.post("/v1/wear", json=wrong).status_code for c in (bare, ours)] == [422, 422]


EDGES = [  # (impactSpeed, velocityLimit, normalForce, forceLimit, attritionSoFar, limit)
    (3.0, 3.0, 2.0, 2.0, 0.0, 0.5),  # |u| = u_0: no erosion; |F_n| = F_min: abrasion
    (-3.0, 2.9, -2.0, 2.1, 0.0, 0.5),  # signs, just either side
    (30.0, None, 50.0, None, 0.3, 0.3),  # at the cap already
    (30.0, None, 50.0, None, 0.2, 0.2000001),  # scaled onto the cap
    (300.0, None, 5000.0, None, 0.99, None),  # capped by the whole volume
    (1.0, None, 1.0, None, 0.0, 2.0),  # a limit above 1 caps at 1
    (0.0, 0.0, 0.0, 0.0, 1.0, 1.0),
]


@pytest.mark.parametrize("u, u0, fn, fmin, so_far, limit", EDGES)
def test_one_contact_path_is_wear_batch_bit_for_bit(
    u: float,
    u0: float | None,
    fn: float,
    fmin: float | None,
    so_far: float,
    limit: float | None,
) -> None:
    body = {
        "normalForce": fn,
        "slidingDistance": 1e-3,
        "impactSpeed": u,
        "density": 2500.0,
        "diameter": 1e-3,
        "abrasiveWearSeverity": 1e-3,
        "erosiveWearSeverity": 1e-6,
        "attritionSoFar": so_far,
        "useVelocityLimit": "off" if u0 is None else "on",
        "velocityLimit": u0,
        "useForceLimit": "off" if fmin is None else "on",
        "forceLimit": fmin,
        "useAttritionLimit": "off" if limit is None else "on",
        "attritionLimit": None if limit is None else min(limit, 1.0),
    }
    req = WearRequest.model_validate(body)
    fast = compute_one(req)
    ref = compute(req)  # wear_batch on the same contact
    for key, arr in (
        ("xi_erosive", ref.xi_erosive),
        ("xi_abrasive", ref.xi_abrasive),
        ("attrition", ref.attrition),
    ):
        assert math.copysign(1.0, fast[key]) == math.copysign(1.0, float(arr))
        assert fast[key] == float(arr)
    assert fast["limits"] == limits_hit(ref)


def test_batch_json_round_trips_the_kernels_doubles() -> None:
    rng = np.random.default_rng(11)
    n = 1000
    cols = {
        "normalForce": rng.normal(0, 5, n) * 10.0 ** rng.integers(-5, 5, n),
        "slidingDistance": rng.random(n) * 1e-3,
        "impactSpeed": rng.normal(0, 3, n),
    }
    raw = json.dumps(
        {
            **{k: v.tolist() for k, v in cols.items()},
            "density": 2500.0,
            "diameter": 1e-3,
            "abrasiveWearSeverity": 1e-3,
            "erosiveWearSeverity": 1e-6,
        }
    ).encode()
    req = decode_batch(raw)
    assert req == WearBatchRequest.model_validate(json.loads(raw))
    out = compute(req)
    got = json.loads(encode_batch(out))
    for key in ("xi_erosive", "xi_abrasive", "attrition"):
        back = np.array(got[key])
        assert np.array_equal(back.view(np.int64), getattr(out, key).view(np.int64))
    assert got["limits"]["attrition"] == out.attrition_limited.tolist()
