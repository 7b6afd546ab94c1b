"""The page at / in headless Chromium against a live server: one contact, the plot of N
impacts, and a refused input shown beside its field; the impact view (normal force,
overlap and attrition against time, from /v1/simulate) and its wear map (from
/v1/sweep).

Numbers are held to the closed forms of the wear laws (Ghadiri & Zhang erosion
alpha_e u^2 rho d, Archard abrasion alpha_a |F_n| ds) and to the service's own JSON."""

from __future__ import annotations

import json
import math
from typing import Any

import httpx
import pytest
from conftest import BROWSER_WAIT, LiveServer, approx

WAIT = BROWSER_WAIT  # s, for any one thing the page does

#: the contact the test types in (none of them the page's defaults)
CONTACT = {
    "normalForce": -3.5,
    "slidingDistance": 2e-3,
    "impactSpeed": -4.0,
    "density": 3000.0,
    "diameter": 2e-3,
    "abrasiveWearSeverity": 5e-4,
    "erosiveWearSeverity": 2e-7,
    "attritionSoFar": 0.0,
    "attritionLimit": 5e-4,
}
IMPACTS = 40


@pytest.fixture(scope="module")
def page(browser: Any, live_server: LiveServer) -> Any:
    browser.get(live_server.url + "/")
    _wait_state(browser, {"ready"})
    return browser


def _wait_state(driver: Any, states: set[str], on: tuple[str, str] = ("tag name", "body")) -> str:
    """Waits until the ``data-state`` of the element ``on`` locates is one of ``states``."""
    from selenium.webdriver.support.ui import WebDriverWait

    def state(d: Any) -> str | None:
        s = d.find_element(*on).get_attribute("data-state")
        return s if s in states else None

    return str(WebDriverWait(driver, WAIT).until(state))


def _fill(driver: Any, values: dict[str, Any], switches: dict[str, bool]) -> None:
    for name, value in values.items():
        box = driver.find_element("id", name)
        box.clear()
        box.send_keys(str(value))
    for name, on in switches.items():
        box = driver.find_element("id", name)
        if box.is_selected() != on:
            box.click()


def _compute(driver: Any) -> str:
    # a marker no run leaves behind, so the wait cannot see the previous run's end
    driver.execute_script("document.body.dataset.state = 'submitted'")
    driver.find_element("id", "compute").click()
    return _wait_state(driver, {"done", "error"})


def _text(driver: Any, id_: str) -> str:
    return str(driver.find_element("id", id_).text)


def _post(server: LiveServer, body: dict[str, Any], url: str = "/v1/wear") -> dict[str, Any]:
    with httpx.Client(base_url=server.url, trust_env=False, timeout=30.0) as client:
        r = client.post(url, json=body)
    assert r.status_code == 200, r.text
    out: dict[str, Any] = r.json()
    return out


def test_one_contact_and_its_plot(page: Any, live_server: LiveServer) -> None:
    _fill(
        page,
        {**CONTACT, "impacts": IMPACTS},
        {"useVelocityLimit": False, "useForceLimit": False, "useAttritionLimit": True},
    )
    assert _compute(page) == "done", _text(page, "status")

    u, fn = CONTACT["impactSpeed"], CONTACT["normalForce"]
    erosion = CONTACT["erosiveWearSeverity"] * u**2 * CONTACT["density"] * CONTACT["diameter"]
    abrasion = CONTACT["abrasiveWearSeverity"] * abs(fn) * CONTACT["slidingDistance"]
    shown = {k: float(_text(page, k)) for k in ("xi_erosive", "xi_abrasive", "attrition")}
    # measured equal to the bit (the page prints the shortest text of each double); 1e-15
    # allows an ulp or two, where pytest.approx's abs 1e-12 would allow 5e-8 of xi_erosive
    assert shown["xi_erosive"] == approx(erosion, rel=1e-15)
    assert shown["xi_abrasive"] == approx(abrasion, rel=1e-15)
    assert shown["attrition"] == approx(erosion + abrasion, rel=1e-15)
    assert _text(page, "limits") == "none"  # the first impact stays under the cap

    body = {**CONTACT, "useAttritionLimit": "on"}
    direct = _post(live_server, body)
    assert shown == {k: direct[k] for k in shown}  # the page shows the service's bits

    # the plot: attrition after impact k is min(k (xi_e + xi_a), cap), cap reached at 23
    points = page.find_elements("css selector", "#plot circle.point")
    assert len(points) == IMPACTS
    assert [int(p.get_attribute("data-impact")) for p in points] == list(range(1, IMPACTS + 1))
    series = [float(p.get_attribute("data-attrition")) for p in points]
    cap = CONTACT["attritionLimit"]
    assert all(b >= a for a, b in zip(series, series[1:], strict=False))
    for k, value in enumerate(series, start=1):
        assert value == pytest.approx(min(k * (erosion + abrasion), cap), rel=1e-12), k
    assert series[-1] == cap and series[21] < cap  # landed exactly on the cap
    # and the chain is the service's: impact k starts from the attrition after k-1
    assert series[0] == direct["attrition"]
    for k in (2, 23, IMPACTS):
        assert (
            _post(live_server, {**body, "attritionSoFar": series[k - 2]})["attrition"]
            == series[k - 1]
        )
    assert _text(page, "plot-xlabel") == "impact number"
    assert "attrition" in _text(page, "plot-ylabel")

    # nothing was loaded from anywhere but the service
    urls = page.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
    assert urls and all(str(x).startswith(live_server.url + "/") for x in urls), urls


def test_limits_shown(page: Any) -> None:
    _fill(
        page,
        {**CONTACT, "velocityLimit": 4.0, "impacts": 1},
        {"useVelocityLimit": True, "useForceLimit": False, "useAttritionLimit": False},
    )
    assert _compute(page) == "done", _text(page, "status")
    assert float(_text(page, "xi_erosive")) == 0.0  # |u| = u_0 does not erode
    assert _text(page, "limits") == "velocity"
    assert len(page.find_elements("css selector", "#plot circle.point")) == 1


def test_refused_input_is_shown_beside_its_field(page: Any) -> None:
    # forceLimit left empty: the page then leaves it out of the request
    _fill(
        page,
        {**CONTACT, "diameter": -1e-3, "density": "dense", "forceLimit": "", "impacts": 5},
        {"useVelocityLimit": False, "useForceLimit": True, "useAttritionLimit": False},
    )
    assert _compute(page) == "error"
    assert "422" in _text(page, "status")
    assert _text(page, "diameter-error") == "Input should be greater than 0"
    assert _text(page, "density-error") == "Input should be a valid number"
    for name in ("diameter", "density"):
        assert page.find_element("id", name).get_attribute("aria-invalid") == "true"
    assert page.find_element("id", "normalForce").get_attribute("aria-invalid") is None
    listed = _text(page, "error-list")
    assert "diameter: Input should be greater than 0" in listed
    assert _text(page, "xi_erosive") == "–"  # no stale numbers from the run before
    assert page.find_elements("css selector", "#plot circle.point") == []

    # the service checks what a switch requires once every field is valid
    _fill(page, {"diameter": CONTACT["diameter"], "density": CONTACT["density"]}, {})
    assert _compute(page) == "error"
    assert _text(page, "forceLimit-error") == "forceLimit is required by useForceLimit on"
    assert page.find_element("id", "forceLimit").get_attribute("aria-invalid") == "true"
    assert _text(page, "diameter-error") == ""  # the earlier errors are gone
    assert page.find_element("id", "diameter").get_attribute("aria-invalid") is None


# -- the impact view and the wear map -------------------------------------------------

#: the impact the tests type in (none of them the page's defaults)
IMPACT = {
    "impact-youngsModulus-1": 2e7,
    "impact-poissonsRatio-1": 0.3,
    "impact-density-1": 2000.0,
    "impact-diameter-1": 0.008,
    "impact-youngsModulus-2": 1e8,
    "impact-poissonsRatio-2": 0.25,
    "impact-density-2": 3000.0,
    "impact-diameter-2": 0.012,
    "impact-coefficientRestitution": 0.8,
    "impact-coefficientFriction": 0.3,
    "impact-abrasiveWearSeverity": 2e-3,
    "impact-erosiveWearSeverity": 3e-7,
    "impact-speed": 3.0,
    "impact-angle": 30.0,
}


def _wait_view(driver: Any, states: set[str]) -> str:
    return _wait_state(driver, states, ("id", "impact-view"))


def _run_view(driver: Any, button: str) -> str:
    driver.execute_script("document.getElementById('impact-view').dataset.state = 'submitted'")
    driver.find_element("id", button).click()
    return _wait_view(driver, {"done", "error"})


def _scene(driver: Any, scene: str) -> None:
    from selenium.webdriver.support.ui import Select

    Select(driver.find_element("id", "impact-scene")).select_by_value(scene)


def _fill_shown(driver: Any, values: dict[str, Any]) -> None:
    """``values`` into the inputs the scene shows (a wall has no density or diameter)."""
    _fill(
        driver, {k: v for k, v in values.items() if driver.find_element("id", k).is_displayed()}, {}
    )


def _console_errors(driver: Any) -> list[dict[str, Any]]:
    """The console's errors since the last call (reading the log empties it)."""
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def _table(driver: Any) -> list[list[float]]:
    rows = driver.find_elements("css selector", "#impact-table tbody tr")
    return [[float(td.get_attribute("textContent")) for td in r.find_elements("tag name", "td")]
            for r in rows]  # fmt: skip


@pytest.mark.parametrize("scene", ["sphere-wall", "two-spheres"])
def test_the_impact_view_plots_force_overlap_and_attrition(
    page: Any, live_server: LiveServer, scene: str
) -> None:
    _console_errors(page)
    _scene(page, scene)
    # sphere 2's density and diameter are asked for only when there is a sphere 2
    assert page.find_element("id", "impact-density-2").is_displayed() == (scene != "sphere-wall")
    _fill_shown(page, IMPACT)
    assert _run_view(page, "impact-run") == "done", _text(page, "impact-status")

    # what the page plotted is what the service answers for the case it sent
    sent = json.loads(page.find_element("id", "impact-case").get_attribute("textContent"))
    assert len(sent["particles"]) == (1 if scene == "sphere-wall" else 2)
    direct = _post(
        live_server, {"case": sent, "timeseries": True, "contacts": True}, "/v1/simulate"
    )
    columns = direct["timeseries"]["columns"]
    want = [
        [row[columns.index(c)] for c in ("time", "normalForce", "overlap", "attrition")]
        for row in direct["timeseries"]["rows"]
        if row[columns.index("id")] == direct["particles"][0]["id"]
    ]
    shown = _table(page)
    assert shown == want and len(shown) > 100
    for plot in ("plot-normalForce", "plot-overlap", "plot-attrition"):
        line = page.find_element("css selector", f"#{plot} polyline.line")
        assert int(line.get_attribute("data-count")) == len(shown)
        assert len(line.get_attribute("points").split()) == len(shown)
        assert page.find_elements("css selector", f"#{plot} text.tick")
    forces = [r[1] for r in shown]
    assert max(forces) > 0.0 and forces[0] == 0.0 and forces[-1] == 0.0  # it hit and left

    # erosion at first contact, at the normal speed u = v cos(angle): alpha_e u^2 rho d
    u = IMPACT["impact-speed"] * math.cos(math.radians(IMPACT["impact-angle"]))
    erosion = (
        IMPACT["impact-erosiveWearSeverity"]
        * u**2
        * IMPACT["impact-density-1"]
        * IMPACT["impact-diameter-1"]
    )
    # a wall's normal is fixed; two spheres' is the line of centres at the first step in
    # contact, which has turned from the touch's by up to v dt sin(angle) / (r1 + r2):
    # some 1e-4 here
    rel = 1e-12 if scene == "sphere-wall" else 1e-3
    assert float(_text(page, "impact-attrition_erosive_1")) == pytest.approx(erosion, rel=rel)
    assert float(_text(page, "impact-attrition_1")) == direct["particles"][0]["attrition"]
    assert _console_errors(page) == []


def test_the_wear_map_draws_one_cell_a_member(page: Any, live_server: LiveServer) -> None:
    _console_errors(page)
    _scene(page, "sphere-wall")
    counts = {"map-speed-count": 4, "map-angle-count": 3}
    _fill_shown(page, {**IMPACT, "map-speed-from": 1.0, "map-speed-to": 4.0,
                       "map-angle-from": 0.0, "map-angle-to": 60.0, **counts})  # fmt: skip
    assert _run_view(page, "map-run") == "done", _text(page, "map-status")
    cells = page.find_elements("css selector", "#wear-map rect.cell")
    assert len(cells) == 12
    assert all(c.get_attribute("fill").startswith("rgb(") for c in cells)  # all had contact
    sent = json.loads(page.find_element("id", "map-request").get_attribute("textContent"))
    direct = _post(live_server, sent, "/v1/sweep")
    assert direct["members"] == 12
    shown = {int(c.get_attribute("data-member")): float(c.get_attribute("data-attrition"))
             for c in cells}  # fmt: skip
    assert shown == dict(zip(direct["columns"]["member"], direct["columns"]["attrition_1"],
                             strict=True))  # fmt: skip
    # faster wears more at every angle (erosion goes as the normal speed squared)
    by = {(float(c.get_attribute("data-speed")), float(c.get_attribute("data-angle"))):
          float(c.get_attribute("data-attrition")) for c in cells}  # fmt: skip
    for angle in (0.0, 30.0, 60.0):
        wear = [by[(s, angle)] for s in (1.0, 2.0, 3.0, 4.0)]
        assert wear == sorted(wear) and wear[0] < wear[-1]
    assert _text(page, "wear-map-xlabel") == "impact speed (m/s)"
    assert _text(page, "wear-map-ylabel") == "impact angle (deg)"
    assert float(_text(page, "wear-map-min")) == pytest.approx(min(shown.values()), rel=1e-2)
    assert len(page.find_elements("css selector", "#wear-map-scale rect")) == 20
    assert _console_errors(page) == []


def test_the_impact_view_shows_refused_fields(page: Any) -> None:
    _scene(page, "sphere-wall")
    _fill_shown(page, {**IMPACT, "impact-diameter-1": -0.01, "impact-poissonsRatio-2": 0.7})
    assert _run_view(page, "impact-run") == "error"
    assert "422" in _text(page, "impact-status")
    assert _text(page, "impact-diameter-1-error") == "Input should be greater than 0"
    assert "0.5" in _text(page, "impact-poissonsRatio-2-error")
    assert page.find_elements("css selector", "#plot-overlap polyline") == []
    _fill(
        page, {"impact-diameter-1": 0.008, "impact-poissonsRatio-2": 0.25, "impact-angle": 95}, {}
    )
    assert _run_view(page, "impact-run") == "error"
    assert "below 90" in _text(page, "impact-angle-error")
    _fill(page, {"impact-angle": 30.0, "map-speed-count": 0.5}, {})
    assert _run_view(page, "map-run") == "error"
    assert "whole number" in _text(page, "map-speed-count-error")
    assert page.find_elements("css selector", "#wear-map rect.cell") == []
