"""The soak benchmark's pieces (bench/service_soak.py): each kind of its mix gets the
answer it is counted against, for the reason it is meant to, and a short soak against a
live server runs end to end."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from bench import service_soak
from service.app import create_app

#: the field each refused kind is refused on (None: the body is not JSON)
REFUSED_ON = {
    "contact_out_of_range": "density",
    "contact_missing_field": "diameter",
    "contact_missing_limit": "velocityLimit",
    "batch_unequal_columns": "impactSpeed",
    "batch_not_finite": f"normalForce[{service_soak.BATCH - 1}]",
    "not_json": "",
}


@pytest.fixture(scope="module")
def client() -> TestClient:
    return TestClient(create_app())


@pytest.mark.parametrize("kind", list(service_soak.MIX))
def test_each_kind_gets_the_answer_it_is_counted_against(client: TestClient, kind: str) -> None:
    for k in range(min(service_soak.MIX[kind], 4)):
        req = service_soak.build(kind, k)
        r = client.post(req.path, content=req.body, headers={"content-type": "application/json"})
        if req.valid:
            assert r.status_code == 200, r.text
        else:
            assert r.status_code == 422
            assert [d["field"] for d in r.json()["detail"]] == [REFUSED_ON[kind]], r.text
    assert set(REFUSED_ON) == {
        kind for kind in service_soak.MIX if not service_soak.build(kind, 0).valid
    }


def test_errors_are_counted_by_what_each_kind_should_get() -> None:
    statuses = {
        "contact 200": 10,
        "contact 422": 1,  # a valid contact refused
        "not_json 422": 3,
        "not_json 200": 2,  # a body to refuse accepted
        "simulate 503": 1,
        "batch 0": 4,  # a failed connection
    }
    assert service_soak.classify(statuses) == {
        "contact 422": 1,
        "not_json 200": 2,
        "simulate 503": 1,
        "batch 0": 4,
    }


def test_a_short_soak_runs_end_to_end() -> None:
    figures = service_soak.run(n=300, warmup=50, clients=1)
    assert sum(figures["statuses"].values()) == 300
    assert figures["errors"] == {} and figures["warmup_errors"] == {}
    assert figures["rss_start_mib"] > 10 and figures["rss_end_mib"] > 10
    assert "| errors (wrong answers, 5xx, failed connections) | 0 |" in service_soak.report(figures)
