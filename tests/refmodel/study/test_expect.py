"""The expected values beside the bundled cases' inputs (``[[expect]]``,
refmodel/study/expect.py): every entry of every bundled case holds to its tolerance, the
schema refuses what it cannot check, the closed forms are right where they apply and
refuse where they do not, and ``attrition expect --update`` rewrites regression values
and nothing else."""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import BUNDLED, CASES, approx, case_dict, hertz_inputs, run_named, variant
from scipy.integrate import solve_ivp
from typer.testing import CliRunner

from refmodel import analytic
from refmodel.case.errors import CaseError
from refmodel.case.expectations import EXPECT_QUANTITIES
from refmodel.case.files import load_case, parse_case
from refmodel.cli import app
from refmodel.study.closed_forms import CLOSED_FORMS, NotApplicable, evaluate, first_touch
from refmodel.study.expect import UpdateError, check_case, update_file
from refmodel.study.expect_tables import README_COMMAND, render_readme

WITH_ENTRIES = [n for n in BUNDLED if variant(n).expect]


# -- the bundled cases -------------------------------------------------------------------


@pytest.mark.parametrize("name", WITH_ENTRIES)
def test_bundled_expectations_hold(name: str) -> None:
    """One run of the case (run_named's, which other modules read too; and one
    converged solution where an entry asks for it): every entry on every path within
    its tolerance, every closed form applicable and equal to its stored value."""
    checks = check_case(load_case(CASES / f"{name}.toml"), run_named(name))
    failed = [
        f"expect[{c.index}] {c.entry.quantity} ({c.path}): got {c.got!r}, want "
        f"{c.reference!r} +- {c.allowed:.3g}; {c.problem or ''}"
        for c in checks.checks
        if not c.passed
    ]
    assert not failed, "\n".join(failed)
    assert len(checks.checks) >= len(variant(name).expect)


def test_most_bundled_cases_carry_expectations_with_a_physical_source() -> None:
    """At least 20 cases carry entries; each such case has one that is not a
    regression value, and regression values are few."""
    assert len(WITH_ENTRIES) >= 20, WITH_ENTRIES
    sources = [e.source for n in WITH_ENTRIES for e in variant(n).expect]
    for name in WITH_ENTRIES:
        assert any(e.source != "regression" for e in variant(name).expect), name
    assert sum(s == "regression" for s in sources) <= 0.1 * len(sources)
    assert sum(s.startswith("closed_form:") for s in sources) >= 0.5 * len(sources)


@pytest.mark.liggghts
def test_liggghts_values_are_what_stock_liggghts_gives(liggghts: str, tmp_path: Path) -> None:
    """Every bundled liggghts-3.8 value is measured again, as its note says
    (harness.check.expect.liggghts_values): the same binary gives the same number."""
    from harness.check.expect import liggghts_values

    measured = 0
    for name in WITH_ENTRIES:
        case = variant(name)
        entries = [e for e in case.expect if e.source == "liggghts-3.8"]
        if not entries:
            continue
        values = liggghts_values(case, liggghts, tmp_path / name)
        for e in entries:
            assert "harness.check.expect.liggghts_values" in e.note
            got = values[(e.quantity, e.particle)]
            assert got == pytest.approx(e.value, rel=1e-12, abs=e.floor), (name, e.quantity)
            measured += 1
    assert measured >= 10


# -- the schema --------------------------------------------------------------------------

ENTRY = {
    "quantity": "vz",
    "particle": 1,
    "source": "closed_form:central_rebound",
    "value": 0.7,
    "tolerance": 1e-4,
}


def _with_entry(name: str = "velocity_limit_below", **entry: Any) -> dict[str, Any]:
    data = case_dict(name)
    data["expect"] = [{k: v for k, v in {**ENTRY, **entry}.items() if v is not None}]
    return data


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ({"quantity": "speed"}, "expect[0].quantity: unknown quantity 'speed'; known: x, y, z"),
        ({"particle": None}, "particle: vz is a per-particle quantity"),
        (
            {"quantity": "restitution", "source": "closed_form:coefficient_restitution"},
            "particle: restitution is a quantity of the contact",
        ),
        ({"particle": 2}, "expect[0].particle: no particle has id 2"),
        (
            {"source": "closed_form:nonsense"},
            "unknown closed form 'nonsense'; known: attrition_cap",
        ),
        (
            {"source": "closed_form:hertz_contact_time"},
            "closed form 'hertz_contact_time' gives contact_duration, not vz",
        ),
        ({"source": "analytic"}, "expect[0].source: String should match pattern"),
        ({"quantity": "x", "source": "converged"}, "the converged mode does not give x"),
        (
            {"source": "converged", "converged_tolerance": 1e-9},
            "converged_tolerance: the converged mode is this entry's source",
        ),
        ({"source": "liggghts-3.8"}, "note: a liggghts-3.8 value needs a note"),
        ({"value": math.nan}, "expect[0].value: must be a finite number"),
        ({"value": "0.7"}, "expect[0].value: Input should be a valid number"),
        ({"tolerance": -1e-3}, "expect[0].tolerance: Input should be greater than or equal to 0"),
        ({"floor": math.inf}, "expect[0].floor: must be a finite number"),
        ({"tolerance": None}, "expect[0].tolerance: Field required"),
        ({"unit": "m/s"}, "expect[0].unit: Extra inputs are not permitted"),
        (
            {"quantity": "coating", "source": "closed_form:attrition_cap"},
            "expect[0].quantity: coating needs coatingAttrition on",
        ),
        (
            {"quantity": "frictionalHeat", "source": "regression"},
            "expect[0].quantity: frictionalHeat needs heating_tangential_history on",
        ),
        (
            {"quantity": "species_mass", "source": "regression"},
            "expect[0].quantity: species_mass needs coatingSpeciesName",
        ),
    ],
)
def test_a_bad_entry_is_refused_naming_its_field(entry: dict[str, Any], message: str) -> None:
    with pytest.raises(CaseError) as err:
        parse_case(_with_entry(**entry), "x.toml")
    assert message in str(err.value), str(err.value)


def test_scene_limits_and_repeats_are_refused() -> None:
    cloud = {"quantity": "restitution", "particle": None, "source": "regression"}
    with pytest.raises(
        CaseError,
        match=r"expect\[0\].quantity: restitution is measured on a "
        r"scene of one or two particles, not 200",
    ):
        parse_case(_with_entry("colliding_cloud", **cloud))
    conv = {"quantity": "vx", "source": "converged"}
    with pytest.raises(
        CaseError,
        match=r"expect\[0\].source: the converged mode solves one or "
        "two particles, not 6",
    ):
        parse_case(_with_entry("newtons_cradle", **conv))
    twice = _with_entry()
    twice["expect"].append(dict(twice["expect"][0], tolerance=1.0))
    with pytest.raises(CaseError, match=r"expect\[1\]: repeats expect\[0\]"):
        parse_case(twice)
    peak = _with_entry("species_mass_size", quantity="peak_force", source="regression")
    with pytest.raises(CaseError, match="peak_force needs changeParticleMass off"):
        parse_case(peak)


def test_every_quantity_and_closed_form_is_documented() -> None:
    """cases/README.md lists the vocabulary and the closed forms."""
    text = (CASES / "README.md").read_text(encoding="utf-8")
    section = text[text.index("### `[[expect]]`") : text.index("## Cross checks")]
    for q in EXPECT_QUANTITIES:
        assert re.search(rf"`{q}`|`{q.rsplit('_', 1)[0]}_x`", section), q
    for name in CLOSED_FORMS:
        assert f"| `{name}` |" in section, name


def test_readme_expect_tables_are_generated_from_the_code() -> None:
    """The vocabulary and closed-form tables of cases/README.md are EXPECT_QUANTITIES'
    and CLOSED_FORMS' (refmodel.study.expect_tables.render_readme)."""
    text = (CASES / "README.md").read_text(encoding="utf-8")
    generated = render_readme(text)
    assert generated == text, (
        "cases/README.md's [[expect]] tables differ from the code; regenerate them with\n"
        f"    .venv/bin/{README_COMMAND}\n"
        + "".join(
            difflib.unified_diff(
                text.splitlines(keepends=True),
                generated.splitlines(keepends=True),
                "cases/README.md",
                "generated by refmodel.study.expect_tables",
            )
        )
    )


def test_a_changed_meaning_or_summary_makes_the_readme_stale(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The check is not vacuous: a quantity's meaning and a closed form's summary show up
    in their rows."""
    text = (CASES / "README.md").read_text(encoding="utf-8")
    mass = EXPECT_QUANTITIES["mass"]._replace(meaning="a changed meaning")
    monkeypatch.setitem(EXPECT_QUANTITIES, "mass", mass)
    cap = dataclasses.replace(CLOSED_FORMS["attrition_cap"], summary="a changed summary")
    monkeypatch.setitem(CLOSED_FORMS, "attrition_cap", cap)
    generated = render_readme(text)
    assert generated != text
    assert "| `mass` | kg | particle | yes | a changed meaning |" in generated
    assert "| `radius`, `mass`, `attrition`, `coating`, `species_mass` | a changed summary |" in (
        generated
    )


# -- checking: misses are reported ----------------------------------------------------------


def _checked(**entry: Any) -> Any:
    return check_case(parse_case(_with_entry(**entry))).checks


def test_a_run_beyond_its_tolerance_fails() -> None:
    (ok,) = _checked()  # vz: 0.7 restituted, measured 1.1e-5 off
    assert ok.passed and 0.0 < ok.error < 1e-5
    (tight,) = _checked(tolerance=1e-7)
    assert not tight.passed and tight.problem is None


def test_a_stored_closed_form_value_must_be_the_closed_form() -> None:
    (c,) = _checked(value=0.70001, tolerance=1e-3)
    assert not c.passed  # the run is within 1e-3 of 0.7, but 0.70001 is not the closed form
    assert c.reference == 0.7 and "stored value 0.70001 is not the closed form" in (c.problem or "")


def test_a_closed_form_that_does_not_fit_the_case_fails_with_its_reason() -> None:
    entry = {
        "quantity": "contact_duration",
        "particle": None,
        "value": 1e-3,
        "source": "closed_form:hertz_contact_time",
    }
    (c,) = _checked(**entry)
    assert not c.passed
    assert "elastic; the contact's coefficientRestitution is 0.7" in (c.problem or "")


def test_a_stored_converged_value_must_be_the_converged_one_and_refusals_fail() -> None:
    (c,) = _checked(source="converged", value=0.70001, tolerance=1e-3)
    assert not c.passed and "not the converged mode's" in (c.problem or "")
    refused = _with_entry("coating_moisture", quantity="vx", source="converged", value=0.357)
    (r,) = check_case(parse_case(refused)).checks
    assert not r.passed and "the converged mode refuses the case" in (r.problem or "")


def test_converged_tolerance_holds_the_converged_mode() -> None:
    run, conv = _checked(tolerance=1e-4, converged_tolerance=1e-9)
    assert run.path == "run" and conv.path == "converged"
    assert run.passed and conv.passed and conv.error < 1e-10


# -- the closed forms, against independent numbers -------------------------------------------


def test_free_flight_under_gravity_reaches_the_wall_at_the_closed_form_time() -> None:
    """A sphere thrown up from h above a floor: t from h + v t - g t^2 / 2 = 0, approach
    speed sqrt(v^2 + 2 g h)."""
    h, v, g = 0.01, 0.3, 9.81
    case = variant(
        "velocity_limit_below",
        **{
            "particles[0].position": [0.0, 0.0, 0.005 + h],
            "particles[0].velocity": [0.0, 0.0, v],
            "simulation.gravity": [0.0, 0.0, -g],
        },
    )
    touch = first_touch(case)
    assert touch.wall == 0 and touch.j is None
    assert touch.time == approx((v + math.sqrt(v * v + 2 * g * h)) / g, rel=1e-12)
    assert touch.speed == approx(math.sqrt(v * v + 2 * g * h), rel=1e-12)
    np.testing.assert_array_equal(touch.normal, [0.0, 0.0, 1.0])


def test_hertz_closed_forms_use_the_bodies_of_the_first_contact() -> None:
    case = variant("headon_pp_elastic")
    m_eff, r_eff, y_eff = hertz_inputs(case)
    got = evaluate("hertz_contact_time", case, "contact_duration", None)
    assert got == approx(analytic.hertz_contact_time(m_eff, r_eff, y_eff, 2.0), rel=1e-12)


def _damped_oscillator(m: float, k: float, e: float, v: float) -> tuple[float, float]:
    """Duration and largest overlap of m x'' = -k x - c x' from x = 0, x' = v, with
    LIGGGHTS' Hooke damping c = sqrt(4 m k ln^2 e / (ln^2 e + pi^2)), by solve_ivp."""
    log_e = math.log(e)
    c = math.sqrt(4 * m * k * log_e**2 / (log_e**2 + math.pi**2))

    def parted(_t: float, y: np.ndarray) -> float:
        return float(y[0])

    def turned(_t: float, y: np.ndarray) -> float:
        return float(y[1])

    parted.terminal, parted.direction = True, -1  # type: ignore[attr-defined]

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [y[1], -(k * y[0] + c * y[1]) / m]

    sol = solve_ivp(
        rhs,
        (0.0, 100 * math.sqrt(m / k)),
        [0.0, v],
        events=[parted, turned],
        rtol=1e-12,
        atol=1e-16,
        method="DOP853",
    )
    return float(sol.t_events[0][0]), float(sol.y_events[1][0][0])


def test_hooke_closed_forms_match_the_damped_oscillator() -> None:
    m, k, e, v = 2e-3, 350.0, 0.7, 2.0
    duration, overlap = _damped_oscillator(m, k, e, v)
    assert analytic.hooke_damped_contact_time(m, k, e) == approx(duration, rel=1e-9)
    assert analytic.hooke_damped_max_overlap(m, k, e, v) == approx(overlap, rel=1e-9)
    assert analytic.hooke_damped_contact_time(m, k, 1.0) == analytic.hooke_contact_time(m, k)


def test_central_rebound_keeps_momentum_and_restitutes_e() -> None:
    m_i, m_j, e = 2.0, 3.0, 0.6
    v_i, v_j, n = np.array([1.0, 0.5, 0.0]), np.array([-2.0, 0.5, 0.0]), np.array([-1.0, 0, 0])
    after_i = analytic.central_rebound(m_i, m_j, v_i, v_j, n, e)
    after_j = analytic.central_rebound(m_j, m_i, v_j, v_i, -n, e)
    np.testing.assert_allclose(m_i * after_i + m_j * after_j, m_i * v_i + m_j * v_j, rtol=1e-15)
    assert (after_i - after_j) @ n == approx(-e * (v_i - v_j) @ n, rel=1e-15)
    np.testing.assert_allclose(after_i[1:], v_i[1:])  # the tangential part stays
    wall = analytic.central_rebound(1.0, math.inf, [0, 0, -2.0], [0, 0, 0], [0, 0, 1.0], 0.5)
    np.testing.assert_allclose(wall, [0.0, 0.0, 1.0])


def test_slide_to_roll_heat_tends_to_the_dissipated_energy() -> None:
    """As dt -> 0 LIGGGHTS' reported heat is the energy friction dissipates, m v0^2 / 7:
    the kinetic energy lost from v0 to 5/7 v0 with I = 2/5 m r^2."""
    m, v0 = 1.3e-3, 0.5
    lost = 0.5 * m * v0**2 - 0.5 * (m + 0.4 * m) * (5 * v0 / 7) ** 2
    assert analytic.slide_to_roll_heat(m, v0, 0.3, 9.81, 1000.0, 0.0) == pytest.approx(lost)


@pytest.mark.parametrize(
    ("name", "changes", "form", "quantity", "reason"),
    [
        ("normal_pw", {}, "hertz_max_overlap", "max_overlap", "elastic"),
        ("hooke_pw", {}, "hertz_contact_time", "contact_duration", "normal model is hooke"),
        ("normal_pw", {}, "hooke_contact_time", "contact_duration", "Hooke law's"),
        ("oblique_pw_45", {}, "central_rebound", "vx", "central impact"),
        (
            "normal_pw",
            {"simulation.gravity": [0.0, 0.0, -9.81]},
            "central_rebound",
            "vz",
            "assumes no gravity",
        ),
        (
            "normal_pw",
            {"simulation.gravity": [0.0, 0.0, -9.81]},
            "slide_to_roll_speed",
            "vx",
            "rest on a wall",
        ),
        (
            "slide_to_roll",
            {"particles[0].omega": [0.0, 10.0, 0.0]},
            "slide_to_roll_abrasion",
            "attrition_abrasive",
            "without spin",
        ),
        ("slide_to_roll", {}, "slide_to_roll_heat", "frictionalHeat", "heating_tangential_history"),
        ("slide_to_roll", {}, "attrition_cap", "attrition", "no bound"),
        ("normal_pw", {}, "initial_momentum", "momentum_z", "walls take momentum"),
        (
            "force_limit_below",
            {"interactions.1-1.forceLimit": 0.01284},
            "slide_to_roll_abrasion",
            "attrition_abrasive",
            "within 1 % of the weight",
        ),
        (
            "velocity_limit_above",
            {"interactions.1-2.velocityLimit": 2.0},
            "erosion_normal_impact",
            "attrition_erosive",
            "the velocityLimit to 1e-6",
        ),
        (
            "normal_pw",
            {"particles[0].velocity": [0.0, 0.0, 1.0]},
            "coefficient_restitution",
            "restitution",
            "no contact",
        ),
    ],
)
def test_a_closed_form_refuses_a_case_it_does_not_describe(
    name: str, changes: dict[str, Any], form: str, quantity: str, reason: str
) -> None:
    case = variant(name, **changes)
    particle = 0 if EXPECT_QUANTITIES[quantity].of == "particle" else None
    with pytest.raises(NotApplicable, match=reason):
        evaluate(form, case, quantity, particle)


# -- attrition expect --update -------------------------------------------------------------

REGRESSION = """
[[expect]]   # our own number
quantity = "attrition_abrasive"
particle = 1
source = "regression"
value = 0.0    # to be generated
tolerance = 1e-9
note = "regression"
"""


def _case_file(tmp_path: Path, extra: str = REGRESSION, newline: str = "\n") -> Path:
    """chung_ooi_2_al_plane (500 steps) with one more entry, as a file named like it."""
    text = (CASES / "chung_ooi_2_al_plane.toml").read_text(encoding="utf-8") + extra
    path = tmp_path / "chung_ooi_2_al_plane.toml"
    path.write_bytes(text.replace("\n", newline).encode("utf-8"))
    return path


@pytest.mark.parametrize("newline", ["\n", "\r\n"], ids=["LF", "CRLF"])
def test_update_rewrites_the_regression_value_and_no_other_byte(
    tmp_path: Path, newline: str
) -> None:
    path = _case_file(tmp_path, newline=newline)
    before = path.read_bytes()
    (u,) = update_file(path)
    after = path.read_bytes()
    assert u.old == 0.0 and u.new > 0.0
    new_line = f"value = {u.new!r}    # to be generated".encode()
    assert after == before.replace(b"value = 0.0    # to be generated", new_line)
    assert load_case(path).expect[-1].value == u.new
    assert update_file(path) == [] and path.read_bytes() == after  # nothing left to change
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]  # no temporary left


def test_update_refuses_a_case_without_regression_values(tmp_path: Path) -> None:
    path = _case_file(tmp_path, extra="")
    before = path.read_bytes()
    with pytest.raises(UpdateError, match="no regression entry; --update rewrites only"):
        update_file(path)
    assert path.read_bytes() == before


def test_update_refuses_entries_it_cannot_rewrite_in_place(tmp_path: Path) -> None:
    """The bundled entries are [[expect]] tables; an inline array of them cannot be
    rewritten in place."""
    text = (CASES / "chung_ooi_2_al_plane.toml").read_text(encoding="utf-8")
    head, _, _ = text.partition("\n# What the run must give")
    top = head.index("\n[simulation]")  # a top-level key goes before the first table
    inline = (
        head[:top]
        + (
            '\nexpect = [{ quantity = "vz", particle = 1, source = "regression", value = 0.0, '
            "tolerance = 1e-9 }]\n"
        )
        + head[top:]
    )
    path = tmp_path / "chung_ooi_2_al_plane.toml"
    path.write_text(inline, encoding="utf-8")
    with pytest.raises(UpdateError, match=r"written as \[\[expect\]\] tables"):
        update_file(path)
    assert path.read_text(encoding="utf-8") == inline


def test_cli_expect_checks_updates_and_refuses(tmp_path: Path) -> None:
    runner = CliRunner()
    ok = runner.invoke(app, ["expect", "--quiet", str(CASES / "chung_ooi_2_al_plane.toml")])
    assert ok.exit_code == 0, ok.output
    assert "11 of 11 checks hold in 1 case(s)" in ok.output
    stale = _case_file(tmp_path, extra=REGRESSION.replace("1e-9", "0.0"))
    miss = runner.invoke(app, ["expect", str(stale)])
    assert miss.exit_code == 1 and "FAIL" in miss.output and "11 of 12 checks hold" in miss.output
    done = runner.invoke(app, ["expect", "--update", "--quiet", str(stale)])
    assert done.exit_code == 0 and "1 regression value(s) rewritten" in done.output
    assert runner.invoke(app, ["expect", "--quiet", str(stale)]).exit_code == 0
    refused = runner.invoke(app, ["expect", "--update", str(CASES / "hooke_pw.toml")])
    assert refused.exit_code == 2 and "no regression entry" in refused.output
    assert runner.invoke(app, ["expect", "--update"]).exit_code == 2
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\n', encoding="utf-8")
    assert runner.invoke(app, ["expect", str(bad)]).exit_code == 2
