"""The service as deployed: a real uvicorn process on loopback, spoken to over TCP."""

from __future__ import annotations

import json

import httpx
import numpy as np
from conftest import LiveServer, kernel_answer, random_contact


def test_live_server_end_to_end(live_server: LiveServer) -> None:
    # trust_env=False: a proxy from the environment must not stand between us and loopback
    with httpx.Client(base_url=live_server.url, trust_env=False, timeout=10.0) as client:
        health = client.get("/healthz")
        assert health.status_code == 200 and health.json()["status"] == "ok"

        rng = np.random.default_rng(20261214)
        for _ in range(20):
            c = random_contact(rng)
            r = client.post("/v1/wear", json=c)
            assert r.status_code == 200, r.text
            assert r.json() == kernel_answer(c)  # floats compared exactly: JSON keeps every bit

        paths = client.get("/openapi.json").json()["paths"]
        assert {"/healthz", "/v1/wear", "/v1/wear/batch", "/v1/model"} <= set(paths)
        assert "/" not in paths  # the page is not part of the API

        page = client.get("/")
        assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
        assert "default-src 'self'" in page.headers["content-security-policy"]
        assert client.get("/static/app.js").status_code == 200
        assert client.get("/static/../app.py").status_code == 404

        bad = client.post("/v1/wear", json={**c, "diameter": -1e-3})
        assert bad.status_code == 422
        assert [(d["field"], d["msg"]) for d in bad.json()["detail"]] == [
            ("diameter", "Input should be greater than 0")
        ]

        n = live_server.max_body_bytes // 10
        big = json.dumps(
            {**c, "normalForce": [1.0] * n, "slidingDistance": [1.0] * n, "impactSpeed": [1.0] * n}
        ).encode()
        assert len(big) > live_server.max_body_bytes
        headers = {"content-type": "application/json"}
        too_big = client.post("/v1/wear/batch", content=big, headers=headers)
        assert too_big.status_code == 413
        # without a Content-Length (chunked), FastAPI's own limit answers
        chunked = client.post("/v1/wear/batch", content=iter([big]), headers=headers)
        assert chunked.status_code == 413
        assert client.get("/healthz").status_code == 200  # and the server is still up

    assert live_server.stop() == 0
    log = live_server.stderr()
    assert "Traceback" not in log and "ERROR" not in log, log
    assert "Finished server process" in log, log
