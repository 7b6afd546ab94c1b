"""The service benchmark's pieces that can be checked without timing anything: the bare
baseline takes what the service takes, wrk's output is read right, and the fast
one-contact path of the service gives wear_batch's bits at the limits' edges."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import limits_hit
from fastapi.testclient import TestClient

from bench.bare_app import app as bare_app
from bench.service import SINGLE, lua_script, parse_wrk, summarise_single
from service.app import create_app
from service.routes.wear import compute, compute_one, decode_batch, encode_batch
from service.schemas import WearBatchRequest, WearRequest

#: recorded from wrk 4.1.0 (Debian) against bench/bare_app.py, 1 s, 8 connections
WRK_OK = """\
Running 1s test @ http://127.0.0.1:32999/v1/wear
  2 threads and 8 connections
  Thread Stats   Avg      Stdev     Max   +/- Stdev
    Latency     5.72ms    4.01ms  19.87ms   69.49%
    Req/Sec   728.48    133.89     1.16k    85.71%
  Latency Distribution
     50%  812.00us
     75%    8.71ms
     90%   10.75ms
     99%   16.52ms
  1523 requests in 1.10s, 364.51KB read
Requests/sec:   1389.78
Transfer/sec:    332.63KB
"""  # (the 50% line's unit changed to us, which wrk prints below a millisecond)

#: recorded the same way against a path that does not exist
WRK_404 = """\
Running 1s test @ http://127.0.0.1:32999/nothing
  2 threads and 8 connections
  Thread Stats   Avg      Stdev     Max   +/- Stdev
    Latency     4.01ms    2.91ms  14.05ms   63.04%
    Req/Sec     1.06k    94.70     1.22k    75.00%
  Latency Distribution
     50%    3.96ms
     75%    5.52ms
     90%    8.17ms
     99%   12.19ms
  2123 requests in 1.00s, 319.41KB read
  Non-2xx or 3xx responses: 2123
  Socket errors: connect 0, read 1, write 0, timeout 2
Requests/sec:   2114.74
Transfer/sec:    318.17KB
"""


def test_wrk_output_is_parsed() -> None:
    ok = parse_wrk(WRK_OK)
    assert ok["requests_per_s"] == 1389.78 and ok["requests"] == 1523
    assert ok["p50_ms"] == pytest.approx(0.812) and ok["p99_ms"] == 16.52
    assert ok["non_2xx"] == 0 and ok["socket_errors"] == 0
    bad = parse_wrk(WRK_404)
    assert bad["non_2xx"] == 2123 and bad["socket_errors"] == 3
    with pytest.raises(ValueError, match="Requests/sec"):
        parse_wrk(WRK_OK.replace("  Latency Distribution\n     50%  812.00us\n", ""))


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
