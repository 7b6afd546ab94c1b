"""Every keyword of the seed, on and off, and at each threshold's edge.

Expected values come from the closed forms of the wear laws applied to what the
model saw (impact speed, steady normal force), never from a stored output. What the
bundled cases themselves must give (a limit gating wear, a cap reached, a species
consumed) is in their ``[[expect]]`` tables (tests/refmodel/study/test_expect.py); these tests vary
the cases around their keywords' edges."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from conftest import approx, free_flight_contact, hertz_inputs, run_named, variant

from refmodel import analytic
from refmodel.integrate.output import summary, timeseries_rows
from refmodel.integrate.results import Result
from refmodel.integrate.runner import run_case
from refmodel.wear.laws import abrasion, erosion

SETTINGS = "contact.settings."
EPS = float(np.finfo(float).eps)


def _approach_speed(name: str, **changes: object) -> float:
    """The normal speed (m/s) at which a bundled case's sphere meets its partner, from
    its initial state and free flight alone (the speed the model sees, R1)."""
    return free_flight_contact(variant(name, **changes)).u


# -- useVelocityLimit ------------------------------------------------------------------


@pytest.mark.rule("R4")
def test_velocity_limit_off_always_erodes() -> None:
    off = {SETTINGS + "useVelocityLimit": "off"}
    u = _approach_speed("velocity_limit_below", **off)
    assert u == 1.0 < 1.5  # slower than the case's limit
    result = run_case(variant("velocity_limit_below", **off))
    assert result.erosive[0] == approx(
        analytic.erosion_normal_impact(2.0e-7, u, 2500.0, 0.01), rel=1e-12
    )


@pytest.mark.rule("R4")
def test_velocity_limit_edge_in_a_simulation() -> None:
    """u must be strictly larger than u_0: a limit equal to the speed seen stops erosion."""
    u = run_named("velocity_limit_above").impacts[0].u
    assert u == _approach_speed("velocity_limit_above")  # 2 m/s: nothing acted before
    at_edge = run_case(variant("velocity_limit_above", **{"interactions.1-2.velocityLimit": u}))
    assert at_edge.impacts[0].u == u
    assert at_edge.erosive[0] == 0.0
    just_below = run_case(
        variant("velocity_limit_above", **{"interactions.1-2.velocityLimit": u * (1 - 1e-12)})
    )
    assert just_below.erosive[0] > 0.0


@pytest.mark.rule("R4")
def test_velocity_limit_edge_in_the_kernel() -> None:
    xi = erosion(
        [1.0, 1.0, 1.0], 2500.0, 0.01, 1e-7, velocity_limit=[1.0 - 1e-15, 1.0, 1.0 + 1e-15]
    )
    assert xi[0] > 0.0 and xi[1] == 0.0 and xi[2] == 0.0


# -- useForceLimit ---------------------------------------------------------------------


def _weight() -> float:
    return analytic.sphere_mass(0.01, 2500.0) * 9.81


@pytest.mark.rule("R5", "R3")
def test_force_limit_off_abrades() -> None:
    result = run_case(variant("force_limit_below", **{SETTINGS + "useForceLimit": "off"}))
    expected = analytic.slide_to_roll_abrasion(1e-3, analytic.sphere_mass(0.01, 2500.0), 0.5, 0.3)
    assert result.abrasive[0] == pytest.approx(expected, rel=5e-3)


@pytest.mark.rule("R5")
def test_force_limit_edge_in_the_kernel() -> None:
    """Abrasion is zero only while |F_n| < F_n,min: at equality it abrades."""
    xi = abrasion([1.0, 1.0, 1.0], 1e-3, 1e-3, force_limit=[1.0 - 1e-15, 1.0, 1.0 + 1e-15])
    assert xi[0] > 0.0 and xi[1] > 0.0 and xi[2] == 0.0
    assert abrasion(-2.0, 1e-3, 1e-3, force_limit=1.5) > 0.0  # the magnitude counts


# -- useAttritionLimit -----------------------------------------------------------------


@pytest.mark.rule("R6")
def test_attrition_limit_on_never_exceeds_the_cap() -> None:
    """The cap reached exactly at the end is an entry of the case; on the way there
    attrition only grows and never passes it."""
    result = run_named("attrition_limit_reached")
    limit = result.scene.case.material(1).attrition_limit
    a = np.asarray(result.samples.attrition)[:, 0]
    assert np.all(a <= limit)
    assert np.all(np.diff(a) >= 0.0)


@functools.cache
def _attrition_unlimited() -> Result:
    """attrition_limit_reached with useAttritionLimit off, run once for this module."""
    return run_case(variant("attrition_limit_reached", **{SETTINGS + "useAttritionLimit": "off"}))


@pytest.mark.rule("R6")
def test_attrition_limit_off_goes_past_the_limit() -> None:
    result = _attrition_unlimited()
    expected = analytic.slide_to_roll_abrasion(10.0, analytic.sphere_mass(0.01, 2500.0), 0.5, 0.3)
    assert result.attrition[0] == pytest.approx(expected, rel=5e-3)
    assert result.attrition[0] > 0.001


@pytest.mark.rule("R6")
@pytest.mark.parametrize("limit", [0.0, 1.0])
def test_attrition_limit_edges(limit: float) -> None:
    result = run_case(variant("attrition_limit_reached", **{"materials.1.attritionLimit": limit}))
    if limit == 0.0:
        assert result.attrition[0] == 0.0
    else:  # a limit of the whole particle does not bite here: the slide's abrasion
        m = analytic.sphere_mass(0.01, 2500.0)
        expected = analytic.slide_to_roll_abrasion(10.0, m, 0.5, 0.3)
        assert result.attrition[0] == pytest.approx(expected, rel=5e-3)
        assert result.attrition[0] == _attrition_unlimited().attrition[0]


# -- outputAttritionSeparate -----------------------------------------------------------


@pytest.mark.rule("R16")
def test_output_attrition_separate_on_splits_the_total() -> None:
    """The split adds up to the total, and its erosive part is the one impact's
    Ghadiri-Zhang at the speed free flight gives (R1)."""
    result = run_named("oblique_pp_30")
    erosive = analytic.erosion_normal_impact(1.0e-7, _approach_speed("oblique_pp_30"), 2500.0, 0.01)
    for row in summary(result)["particles"]:
        assert row["attrition_erosive"] == approx(erosive, rel=1e-12)
        assert row["attrition_abrasive"] > 0.0
        assert row["attrition_erosive"] + row["attrition_abrasive"] == approx(
            row["attrition"], rel=1e-12
        )


@pytest.mark.rule("R16")
def test_output_attrition_separate_off_hides_the_split() -> None:
    result = run_case(variant("oblique_pp_30", **{SETTINGS + "outputAttritionSeparate": "off"}))
    row = summary(result)["particles"][0]
    assert "attrition_erosive" not in row and "attrition_abrasive" not in row
    assert row["attrition"] == summary(run_named("oblique_pp_30"))["particles"][0]["attrition"]


# -- heating_tangential_history --------------------------------------------------------


@pytest.mark.rule("R15")
def test_heating_on_reports_liggghts_slip_power() -> None:
    """While sliding, LIGGGHTS' history model reports (Fs^2 - Ff^2) / (dt kt), which for a
    shear aligned with the slip is 2 mu |Fn| s + kt s^2 dt; each surface takes half.

    Over the slip of a sphere sliding into rolling (rigid Coulomb: s = v0 - 7/2 mu g t
    for T = 2 v0 / (7 mu g), with F_n = m g) the sphere's half integrates to
    mu m g v0^2 / (7 mu g) + kt dt v0^2 T / 6 = m v0^2 / 7 + kt dt v0^2 T / 6, with kt at
    the static overlap: the Coulomb dissipation plus the step's own term (a third of the
    total at this dt), not half the Coulomb dissipation."""
    result = run_named("heating_sliding")
    s, scene = result.samples, result.scene
    n = 10  # a sample early in the slip
    r = s.radius[n][0]
    delta = r - s.x[n][0, 2]
    slip = s.v[n][0, 0] - s.omega[n][0, 1] * (r - delta / 2)
    g_eff = analytic.shear_eff(5.0e6, 0.45, 5.0e6, 0.45)
    kt = 8 * g_eff * math.sqrt(r * delta)
    ff = 0.3 * _weight()
    dt = scene.dt
    # velocities are sampled at full steps, the shear grows with half-step velocities
    expected = 0.5 * (2 * ff * slip + kt * slip**2 * dt)
    assert s.heating_power[n][0] == pytest.approx(expected, rel=2e-3)
    m, v0, mu, g = analytic.sphere_mass(0.01, 2500.0), 0.5, 0.3, 9.81
    _, r_eff, y_eff = hertz_inputs(scene.case)
    kt_static = 8 * g_eff * math.sqrt(r_eff * analytic.hertz_static_overlap(m * g, r_eff, y_eff))
    heat = analytic.slide_to_roll_heat(m, v0, mu, g, kt_static, dt)  # 6.912e-5 J
    row = summary(result)["particles"][0]
    assert row["frictionalHeat"] == approx(heat, rel=3e-3)  # 6e-4 measured


#: the outputs each setting adds (R16); attrition and attritionFlux are always written
OUTPUTS_OF = {
    "outputAttritionSeparate": {"attrition_erosive", "attrition_abrasive"},
    "coatingAttrition": {"coating", "surfaceLiquidContent"},
    "coatingSpeciesName": {"species_mass"},
    "heating_tangential_history": {"frictionalHeatingPower", "frictionalHeat"},
}
ALWAYS = {
    "id",
    "type",
    "radius",
    "mass",
    "position",
    "velocity",
    "omega",
    "attrition",
    "attritionFlux",
}
STATE = [
    "step",
    "time",
    "id",
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "omegax",
    "omegay",
    "omegaz",
    "radius",
    "mass",
    "attrition",
    "attritionFlux",
]
NO_SPECIES = {
    SETTINGS + "coatingSpeciesName": None,
    SETTINGS + "changeParticleMass": "off",
    SETTINGS + "changeParticleSize": "off",
}
SCENES: list[tuple[str, dict[str, object]]] = [
    ("heating_sliding", {}),
    ("heating_sliding", {SETTINGS + "heating_tangential_history": "off"}),
    ("heating_sliding", {SETTINGS + "outputAttritionSeparate": "on"}),
    ("coating_moisture", {}),
    ("coating_moisture", {SETTINGS + "coatingAttrition": "off"}),
    ("coating_moisture", {SETTINGS + "outputAttritionSeparate": "off"}),
    ("species_mass_size", {}),
    ("species_mass_size", NO_SPECIES),
    ("slide_to_roll", {SETTINGS + "outputAttritionSeparate": "off"}),
]


@pytest.mark.rule("R16")
@pytest.mark.parametrize(
    ("name", "changes"), SCENES, ids=[f"{n}-{'-'.join(c) or 'as-bundled'}" for n, c in SCENES]
)
def test_outputs_appear_only_with_their_setting(name: str, changes: dict[str, object]) -> None:
    """Each particle's summary has attrition and attritionFlux and, for each setting on,
    that setting's outputs, and nothing else; the time series' columns past the state
    are among those outputs."""
    ten_steps = 10 * variant(name).simulation.timestep
    case = variant(name, **changes, **{"simulation.duration": ten_steps})
    raw = case.model_dump(by_alias=True)["contact"]["settings"]
    on = {k for k in OUTPUTS_OF if raw[k] not in (None, "off")}
    result = run_case(case)
    wanted = ALWAYS.union(*(OUTPUTS_OF[k] for k in on))
    for row in summary(result)["particles"]:
        assert set(row) == wanted, (sorted(set(row) - wanted), sorted(wanted - set(row)))
    header, _ = timeseries_rows(result)
    assert header[: len(STATE)] == STATE
    assert set(header[len(STATE) :]) <= wanted - ALWAYS


@pytest.mark.rule("R16")
def test_heating_off_reports_nothing() -> None:
    row = summary(run_named("slide_to_roll"))["particles"][0]
    assert "frictionalHeatingPower" not in row and "frictionalHeat" not in row


# -- coatingAttrition and maxMoisture --------------------------------------------------


def _summary_holds_the_entries(name: str, quantities: tuple[str, ...]) -> int:
    """The run's summary.json rows give the case's ``[[expect]]`` values of
    ``quantities`` (each within its entry's tolerance); how many were compared."""
    result = run_named(name)
    rows = {row["id"]: row for row in summary(result)["particles"]}
    entries = [e for e in result.scene.case.expect if e.quantity in quantities]
    for e in entries:
        got = rows[e.particle][e.quantity]
        got = (
            got[result.scene.case.contact.settings.coating_species_name]
            if isinstance(got, dict)
            else got
        )
        assert abs(got - e.value) <= e.allowed(e.value), (e.quantity, e.particle, got)
    return len(entries)


@pytest.mark.rule("R10", "R12")
def test_coating_on_depletes_the_dry_particle_only() -> None:
    """The dry particle loses its whole coating, the wet one keeps it: as the case's
    entries say (attrition_cap), in the summary's outputs."""
    assert _summary_holds_the_entries("coating_moisture", ("attrition", "coating")) == 4
    rows = summary(run_named("coating_moisture"))["particles"]
    assert [row["surfaceLiquidContent"] for row in rows] == [0.0, 0.2]


@pytest.mark.rule("R10", "R16")
def test_coating_off_attrition_is_not_bounded_by_coating() -> None:
    result = run_case(variant("coating_moisture", **{SETTINGS + "coatingAttrition": "off"}))
    assert np.all(result.attrition > 0.001)
    assert "coating" not in summary(result)["particles"][0]


@pytest.mark.rule("R12")
@pytest.mark.parametrize(
    ("liquid", "max_moisture", "wears"),
    [(0.1, 0.1, False), (0.0999999, 0.1, True), (0.5, 0.0, True)],
    ids=["at-the-limit", "just-below", "zero-maxMoisture-does-not-gate"],
)
def test_moisture_edge(liquid: float, max_moisture: float, wears: bool) -> None:
    result = run_case(
        variant(
            "coating_moisture",
            **{
                "particles[0].surfaceLiquidContent": liquid,
                "materials.1.maxMoisture": max_moisture,
            },
        )
    )
    assert bool(result.attrition[0] > 0.0) is wears


@pytest.mark.rule("R11")
def test_coating_with_attrition_limit_takes_a_fraction_of_the_coating() -> None:
    result = run_case(
        variant(
            "coating_moisture",
            **{SETTINGS + "useAttritionLimit": "on", "materials.1.attritionLimit": 0.25},
        )
    )
    assert result.attrition[0] == approx(0.25 * 0.001, rel=1e-15)
    assert result.coating[0] == approx(0.75 * 0.001, rel=1e-12)


# -- coatingSpeciesName, changeParticleMass, changeParticleSize --------------------------


@pytest.mark.rule("R13", "R7", "R14")
def test_species_is_consumed_and_stops_attrition() -> None:
    """The species is used up, and the attrition, mass and radius follow: as the case's
    entries say (attrition_cap), in the summary's outputs, the species by its name."""
    quantities = ("attrition", "species_mass", "mass", "radius")
    assert _summary_holds_the_entries("species_mass_size", quantities) == 4
    assert set(summary(run_named("species_mass_size"))["particles"][0]["species_mass"]) == {"coat"}


@pytest.mark.rule("R14")
@pytest.mark.parametrize("keyword", ["changeParticleMass", "changeParticleSize"])
def test_change_mass_or_size_off_keeps_it(keyword: str) -> None:
    """The one switched off keeps its initial value (from the case file); the other
    still follows the attrition."""
    result = run_case(variant("species_mass_size", **{SETTINGS + keyword: "off"}))
    p = result.scene.particles
    m0, r0 = analytic.sphere_mass(0.01, 2500.0), 0.005
    a = result.attrition[0]
    assert a == approx(1.0e-6 / m0, rel=1e-12)  # the species is still used up
    if keyword == "changeParticleMass":
        assert p.mass[0] == p.mass0[0] == approx(m0, rel=4 * EPS)  # kept bit for bit
        assert p.radius[0] == approx(r0 * (1 - a) ** (1 / 3), rel=1e-12)
    else:
        assert p.radius[0] == r0
        assert p.mass[0] == approx(m0 - 1.0e-6, rel=1e-12)


@pytest.mark.rule("R13")
def test_without_species_attrition_is_not_bounded_by_it() -> None:
    result = run_case(variant("species_mass_size", **NO_SPECIES))
    m0 = analytic.sphere_mass(0.01, 2500.0)
    assert result.attrition[0] > 1.0e-6 / m0


# -- tangential model and simulation.effects ------------------------------------------


@pytest.mark.rule("R17")
def test_history_without_attrition_wears_nothing() -> None:
    case = variant("oblique_pp_30", **{"contact.tangential": "history", "contact.settings": {}})
    result = run_case(case)
    assert np.all(result.attrition == 0.0)
    worn = run_named("oblique_pp_30")
    # the mechanics are those of history: identical trajectories
    assert np.array_equal(result.scene.particles.x, worn.scene.particles.x)


def test_effects_restrict_the_stages() -> None:
    only_erosion = run_case(variant("oblique_pp_30", **{"simulation.effects": ["erosion"]}))
    assert np.all(only_erosion.abrasive == 0.0)
    assert np.all(only_erosion.erosive > 0.0)
    assert "abrasion" not in only_erosion.pipeline.effects
