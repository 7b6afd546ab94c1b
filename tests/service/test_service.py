"""The HTTP service through TestClient: every endpoint, the kernel to the last bit."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import approx, kernel_answer, random_contact
from fastapi.testclient import TestClient

from refmodel.wear.laws import wear_batch
from service.app import create_app
from service.settings import Settings

BASE = {
    "normalForce": 2.0,
    "slidingDistance": 1e-3,
    "impactSpeed": 3.0,
    "density": 2500.0,
    "diameter": 1e-3,
    "abrasiveWearSeverity": 1e-3,
    "erosiveWearSeverity": 1e-6,
}


@pytest.fixture(scope="module")
def client() -> TestClient:
    return TestClient(create_app(Settings(max_body_bytes=32 * 1024 * 1024)))


def post_text(client: TestClient, url: str, text: str):
    return client.post(url, content=text, headers={"content-type": "application/json"})


def test_health(client: TestClient) -> None:
    assert client.get("/healthz").json()["status"] == "ok"
    paths = client.get("/openapi.json").json()["paths"]
    assert {
        "/healthz",
        "/v1/wear",
        "/v1/wear/batch",
        "/v1/simulate",
        "/v1/sweep",
        "/v1/cases",
        "/v1/cases/{name}",
        "/v1/cases/{name}/run",
        "/v1/model",
    } == set(paths)
    docs = client.get("/docs")
    assert docs.status_code == 200 and "/openapi.json" in docs.text


def test_single_contact_is_the_kernel_to_the_last_bit(client: TestClient) -> None:
    rng = np.random.default_rng(20261214)
    for _ in range(300):
        c = random_contact(rng)
        r = client.post("/v1/wear", json=c)
        assert r.status_code == 200, r.text
        got, want = r.json(), kernel_answer(c)
        assert got["xi_erosive"] == want["xi_erosive"]
        assert got["xi_abrasive"] == want["xi_abrasive"]
        assert got["attrition"] == want["attrition"]
        assert got["limits"] == want["limits"]


def test_closed_forms_without_limits(client: TestClient) -> None:
    got = client.post("/v1/wear", json=BASE).json()
    assert got["xi_erosive"] == 1e-6 * 3.0**2 * 2500.0 * 1e-3
    assert got["xi_abrasive"] == 1e-3 * 2.0 * 1e-3
    assert got["attrition"] == got["xi_erosive"] + got["xi_abrasive"]
    assert got["limits"] == {"velocity": False, "force": False, "attrition": False}


@pytest.mark.rule("R4", "R5", "R6")
def test_limits_at_their_edges(client: TestClient) -> None:
    at_u0 = client.post("/v1/wear", json={**BASE, "useVelocityLimit": "on", "velocityLimit": 3.0})
    assert at_u0.json()["xi_erosive"] == 0.0 and at_u0.json()["limits"]["velocity"]
    at_fmin = client.post("/v1/wear", json={**BASE, "useForceLimit": "on", "forceLimit": 2.0})
    assert at_fmin.json()["xi_abrasive"] == 1e-3 * 2.0 * 1e-3
    assert not at_fmin.json()["limits"]["force"]
    capped = client.post(
        "/v1/wear", json={**BASE, "useAttritionLimit": "on", "attritionLimit": 1e-5}
    ).json()
    assert capped["attrition"] == 1e-5 and capped["limits"]["attrition"]


def _fields(r) -> list[str]:
    assert r.status_code == 422, r.text
    return [d["field"] for d in r.json()["detail"]]


def test_422_for_nan_negative_and_missing_limit(client: TestClient) -> None:
    text = json.dumps(BASE).replace('"normalForce": 2.0', '"normalForce": NaN')
    assert _fields(post_text(client, "/v1/wear", text)) == ["normalForce"]
    text = json.dumps(BASE).replace('"impactSpeed": 3.0', '"impactSpeed": Infinity')
    assert _fields(post_text(client, "/v1/wear", text)) == ["impactSpeed"]
    r = client.post("/v1/wear", json={**BASE, "abrasiveWearSeverity": -1.0})
    assert _fields(r) == ["abrasiveWearSeverity"]
    assert "greater than or equal to 0" in r.json()["detail"][0]["msg"]
    r = client.post("/v1/wear", json={**BASE, "useForceLimit": "on"})
    assert _fields(r) == ["forceLimit"]
    assert _fields(client.post("/v1/wear", json={**BASE, "density": "1"})) == ["density"]


def test_overflow_is_422_not_inf(client: TestClient) -> None:
    r = client.post("/v1/wear", json={**BASE, "impactSpeed": 1e200})
    assert _fields(r) == ["impactSpeed"]


def test_batch_matches_kernel_and_checks_lengths(client: TestClient) -> None:
    rng = np.random.default_rng(7)
    n = 500
    cols = {
        "normalForce": rng.normal(0, 5, n),
        "slidingDistance": rng.random(n) * 1e-2,
        "impactSpeed": rng.normal(0, 3, n),
        "density": 2500.0,
        "diameter": rng.random(n) * 1e-2 + 1e-4,
        "abrasiveWearSeverity": 1e-3,
        "erosiveWearSeverity": 1e-6,
        "velocityLimit": 1.0,
        "forceLimit": rng.random(n) * 5,
    }
    body = {k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in cols.items()}
    body |= {"useVelocityLimit": "on", "useForceLimit": "on"}
    r = client.post("/v1/wear/batch", json=body)
    assert r.status_code == 200, r.text
    got = r.json()
    ref = wear_batch(
        normal_force=cols["normalForce"],
        sliding_distance=cols["slidingDistance"],
        impact_speed=cols["impactSpeed"],
        density=2500.0,
        diameter=cols["diameter"],
        abrasive_severity=1e-3,
        erosive_severity=1e-6,
        velocity_limit=1.0,
        force_limit=cols["forceLimit"],
    )
    assert got["count"] == n
    assert got["xi_erosive"] == ref.xi_erosive.tolist()
    assert got["xi_abrasive"] == ref.xi_abrasive.tolist()
    assert got["attrition"] == ref.attrition.tolist()
    assert got["limits"]["force"] == ref.force_limited.tolist()
    short = {**body, "diameter": body["diameter"][:-1]}
    r = client.post("/v1/wear/batch", json=short)
    assert _fields(r) == ["diameter"] and "has 499 values" in r.json()["detail"][0]["msg"]
    text = json.dumps(body).replace("[", "[NaN, ", 1)  # normalForce[0]
    assert "normalForce[0]" in _fields(post_text(client, "/v1/wear/batch", text))


def test_batch_of_100000(client: TestClient) -> None:
    n = 100_000
    rng = np.random.default_rng(3)
    body = {
        **BASE,
        "normalForce": rng.random(n).tolist(),
        "slidingDistance": [1e-3] * n,
        "impactSpeed": rng.random(n).tolist(),
    }
    got = client.post("/v1/wear/batch", json=body).json()
    assert got["count"] == n and len(got["attrition"]) == n
    # every contact against the closed forms (no limits, nothing worn before): Ghadiri &
    # Zhang alpha_e u^2 rho d, Archard alpha_a |F_n| ds, and their sum
    f, u = np.array(body["normalForce"]), np.array(body["impactSpeed"])
    erosion = BASE["erosiveWearSeverity"] * u**2 * BASE["density"] * BASE["diameter"]
    abrasion = BASE["abrasiveWearSeverity"] * np.abs(f) * 1e-3
    # measured equal to the bit, all 100,000; 1e-15 allows an ulp or two of another order
    for name, expected in (
        ("xi_erosive", erosion),
        ("xi_abrasive", abrasion),
        ("attrition", erosion + abrasion),
    ):
        assert np.asarray(got[name]) == approx(expected, rel=1e-15), name
    assert not any(any(got["limits"][k]) for k in ("velocity", "force", "attrition"))
    # and a sample of them as single contacts, to the bit
    for i in rng.choice(n, 5, replace=False).tolist():
        one = {**BASE, "normalForce": body["normalForce"][i], "impactSpeed": body["impactSpeed"][i]}
        single = client.post("/v1/wear", json=one).json()
        assert [single[k] for k in ("xi_erosive", "xi_abrasive", "attrition")] == [
            got[k][i] for k in ("xi_erosive", "xi_abrasive", "attrition")
        ]


def test_413_for_a_large_body() -> None:
    small = TestClient(create_app(Settings(max_body_bytes=1000)))
    body = {
        **BASE,
        "normalForce": [1.0] * 500,
        "slidingDistance": [1.0] * 500,
        "impactSpeed": [1.0] * 500,
    }
    r = small.post("/v1/wear/batch", json=body)
    assert r.status_code == 413 and "exceeds 1000" in r.json()["detail"]

    def chunks():  # no Content-Length: counted as the bytes arrive
        text = json.dumps(body).encode()
        yield from (text[k : k + 300] for k in range(0, len(text), 300))

    r = small.post("/v1/wear/batch", content=chunks(), headers={"content-type": "application/json"})
    assert r.status_code == 413 and "exceeds 1000" in r.json()["detail"]
    assert small.post("/v1/wear", json=BASE).status_code == 200


def test_cases(client: TestClient) -> None:
    names = [c["name"] for c in client.get("/v1/cases").json()]
    assert "normal_pw" in names and names == sorted(names)
    detail = client.get("/v1/cases/normal_pw").json()
    assert detail["name"] == "normal_pw" and detail["case"]["name"] == "normal_pw"
    assert client.get("/v1/cases/no_such_case").status_code == 404
    assert client.get("/v1/cases/Bad-Name").status_code == 422


def test_model_lists_every_keyword_property_and_output(client: TestClient) -> None:
    from refmodel.case.tables import ContactSettings, Interaction

    m = client.get("/v1/model").json()
    keywords = {k["name"] for k in m["keywords"]}
    assert {f.alias for f in ContactSettings.model_fields.values()} <= keywords
    props = {p["name"]: p for p in m["properties"]}
    assert {f.alias for f in Interaction.model_fields.values()} <= set(props)
    assert props["velocityLimit"]["required_by"] == "useVelocityLimit on"
    assert props["velocityLimit"]["unit"] == "m/s"
    assert props["attritionLimit"]["range"] == {"ge": 0.0, "le": 1.0}
    # the model's bound; LIGGGHTS' own floor (5e6 Pa) is the harness's
    # (harness/engines/liggghts/limits.py)
    assert props["youngsModulus"]["range"] == {"gt": 0.0}
    assert props["erosiveWearSeverity"]["unit"] == "1/(Pa m)"
    assert props["coatingInit"]["required_by"].startswith("coatingAttrition on")
    outputs = {o["name"]: o for o in m["outputs"]}
    assert outputs["attritionFlux"]["unit"] == "1/s"
    assert outputs["frictionalHeat"]["required_by"] == "heating_tangential_history on"


def test_model_documents_every_field_of_the_case_format(client: TestClient) -> None:
    """No null description: every keyword, property, case field and output has one,
    and every row says its unit (null: not a quantity)."""
    from refmodel.case.model import Case
    from refmodel.case.schema import tables

    m = client.get("/v1/model").json()
    rows = [row for group in m.values() for row in group]
    assert len(rows) > 100
    missing = [row["name"] for row in rows if not row.get("description")]
    assert missing == []
    assert all("unit" in row for row in rows)
    case = {(row["section"], row["name"]) for row in m["case"]}
    assert len(case) == sum(len(t.model.model_fields) for t in tables(Case))
    assert ('interactions."I-J"', "velocityLimit") in case
    assert ("particle_blocks[n]", "diameter_range") in case
    assert ("", "name") in case and ("simulation", "timestep") in case
    skin = next(r for r in m["case"] if r["name"] == "skin")
    assert skin["unit"] == "m" and skin["if_absent"] == "half the smallest diameter"
    gravity = next(r for r in m["case"] if r["name"] == "gravity")
    assert gravity["default"] == [0.0, 0.0, 0.0] and gravity["unit"] == "m/s^2"
