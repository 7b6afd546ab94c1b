"""The time-step sweep: measure() against the Hertz closed forms, the observed orders
against the converged solution (refmodel.converged), the synchronised mode against
LIGGGHTS' ordering, the add-on as a sweep engine, and the CLI's three files."""

from __future__ import annotations

import csv
import dataclasses
import functools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import CASES, approx, hertz_inputs, variant
from typer.testing import CliRunner

from attrition.cli import app
from refmodel import analytic
from refmodel.case.model import Case
from refmodel.integrate.converged import converged
from refmodel.integrate.modes import fixed_step_mode
from refmodel.integrate.outcome import ContactOutcome, measure
from refmodel.integrate.output import summary
from refmodel.integrate.runner import run_case
from refmodel.study import accuracy

#: the oblique case made elastic (e = 1: no damping at all), so that the only
#: first-order error left in LIGGGHTS' ordering is the tangential one
OBLIQUE_ELASTIC = {"interactions.1-2.coefficientRestitution": 1.0}


def _elastic_oblique() -> Case:
    return variant("oblique_pw_45", **OBLIQUE_ELASTIC)


def _elastic_normal() -> Case:
    return variant("normal_pw", **{"interactions.1-2.coefficientRestitution": 1.0})


@functools.cache
def _reference(which: str) -> ContactOutcome:
    return converged({"oblique": _elastic_oblique, "normal": _elastic_normal}[which]())


def _sweep_dts(case: Case, points: int = 6) -> list[float]:
    """t_c / 20 to t_c / 640: the asymptotic range, and short runs."""
    tc = accuracy.first_contact_time(case)
    return [float(v) for v in np.geomspace(tc / 20.0, tc / 640.0, points)]


def _hertz(case: Case) -> tuple[float, float, float, float]:
    """(m*, R*, Y*, approach speed) of the case's two bodies, from the case alone."""
    p = case.bodies[0]
    if len(case.bodies) == 2:
        speed = float(np.linalg.norm(np.subtract(p.velocity, case.bodies[1].velocity)))
    else:
        speed = float(np.linalg.norm(p.velocity))
    return (*hertz_inputs(case), speed)


@pytest.mark.parametrize(
    "case", [variant("headon_pp_elastic"), _elastic_normal()], ids=["pair", "wall"]
)
def test_measure_of_an_elastic_hertz_impact_is_the_closed_form(case: Case) -> None:
    m_eff, r_eff, y_eff, v = _hertz(case)
    tc = analytic.hertz_contact_time(m_eff, r_eff, y_eff, v)
    dmax = analytic.hertz_max_overlap(m_eff, r_eff, y_eff, v)
    errs = []
    for dt in (tc / 200.0, tc / 400.0):
        o = measure(run_case(accuracy.with_timestep(case, dt), trace=True))
        # velocity Verlet and the interpolated start and end are second order
        bound = 2.0 * (dt / tc) ** 2
        assert o.restitution == approx(1.0, abs=bound)
        assert o.contact_duration == approx(tc, rel=bound)
        assert o.max_overlap == approx(dmax, rel=bound)
        assert math.isnan(o.tangential_restitution)  # nothing tangential to speak of
        errs.append(abs(o.contact_duration / tc - 1.0))
    assert errs[0] / errs[1] > 3.0  # halving the step quarters the duration's error


def test_measure_needs_the_trajectory() -> None:
    with pytest.raises(ValueError, match="trace=True"):
        measure(run_case(accuracy.with_timestep(variant("headon_pp_elastic"), 1e-5)))


def test_rebound_velocity_of_a_smooth_normal_impact_converges_at_second_order() -> None:
    case = _elastic_normal()
    result = accuracy.sweep(
        case, _sweep_dts(case), modes=("standard",), reference=_reference("normal")
    )
    orders = result.orders()["reference", "standard"]
    assert 1.7 < orders["velocity"] < 2.5
    assert 1.7 < orders["contact_duration"] < 2.5


def test_synchronised_mode_is_at_least_as_accurate_tangentially() -> None:
    case = _elastic_oblique()
    result = accuracy.sweep(case, _sweep_dts(case), reference=_reference("oblique"))
    by = {(p.mode, p.steps): p.errors for p in result.points}
    for steps in sorted({p.steps for p in result.points}):
        lig, syn = by["standard", steps], by["synchronised", steps]
        for q in ("tangential_restitution", "omega"):
            assert syn[q] <= lig[q], (q, steps)
    orders = result.orders()
    lig_order, syn_order = orders["reference", "standard"], orders["reference", "synchronised"]
    # LIGGGHTS' ordering is first order in the tangential quantities; the
    # synchronised one does better, and the table reports by how much
    assert 0.8 < lig_order["tangential_restitution"] < 1.3
    assert syn_order["tangential_restitution"] > lig_order["tangential_restitution"] + 0.3
    table = accuracy.markdown(result)
    assert f"| reference | synchronised | {syn_order['velocity']:.2f} |" in table


def test_the_addon_engine_measures_what_the_reference_measures(liggghts_attrition: str) -> None:
    from harness.check.accuracy import liggghts_runner
    from harness.engines.registry import LIGGGHTS_ENGINES

    case = _elastic_oblique()
    dts = _sweep_dts(case, points=6)[::2]
    addon = liggghts_runner(LIGGGHTS_ENGINES["liggghts-attrition"], liggghts_attrition)
    result = accuracy.sweep(
        case,
        dts,
        modes=("standard",),
        engines=("reference", "liggghts-attrition"),
        runners={"liggghts-attrition": addon},
        reference=_reference("oblique"),
    )
    ref = [p for p in result.points if p.engine == "reference"]
    lig = [p for p in result.points if p.engine == "liggghts-attrition"]
    assert [p.steps for p in lig] == [p.steps for p in ref] and len(lig) == 3
    for a, b in zip(lig, ref, strict=True):
        assert a.mode == "standard" and a.wall_s > 0.0
        for q in accuracy.NAMES:
            if math.isnan(b.errors[q]):
                assert math.isnan(a.errors[q])
            else:
                # every quantity, a zero error of the reference's too (its erosion is the
                # closed form's): the errors are relative ones and the add-on's equal the
                # reference's to 1.7e-16 (measured: its erosion, an ulp of LIGGGHTS'
                # arithmetic, and its attrition's sum), so to 1e-15 absolute
                assert a.errors[q] == approx(b.errors[q], abs=1e-15), q


def test_cli_writes_the_table_the_csv_and_the_plot(tmp_path: Path, liggghts_attrition: str) -> None:
    out = tmp_path / "acc"
    args = [
        "accuracy",
        str(CASES / "headon_pp_elastic.toml"),
        "--engine",
        "reference,liggghts-attrition",
        "--dts",
        "2e-5,1e-5",
        "--out",
        str(out),
        "--quiet",
        "--liggghts",
        liggghts_attrition,
    ]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    md = (out / "accuracy.md").read_text()
    assert "| " + " | ".join(accuracy.COLUMNS) + " |" in md
    assert "Observed order" in md
    with open(out / "accuracy.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == accuracy.COLUMNS
    # two steps, each for the reference's two modes and for LIGGGHTS
    assert sorted((r[0], r[1]) for r in rows[1:]) == sorted(
        [("reference", "standard")] * 2
        + [("reference", "synchronised")] * 2
        + [("liggghts-attrition", "standard")] * 2
    )
    assert (out / "accuracy.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--engine", "gpu"], "--engine"),
        (["--engine", "both"], "now --engine reference,liggghts-attrition"),
        (["--engine", "ref"], "now --engine reference"),
        (["--engine", "reference,reference"], "twice"),
        (["--modes", "rk4"], "--modes"),
        (["--dts", "fast"], "--dts"),
        (["--dts", "-1e-6"], "positive"),
    ],
)
def test_cli_refuses_bad_arguments(tmp_path: Path, args: list[str], message: str) -> None:
    res = CliRunner().invoke(
        app, ["accuracy", str(CASES / "headon_pp_elastic.toml"), "--out", str(tmp_path), *args]
    )
    assert res.exit_code == 2
    assert message in res.output


def test_cli_refuses_an_assembly(tmp_path: Path) -> None:
    res = CliRunner().invoke(
        app, ["accuracy", str(CASES / "newtons_cradle.toml"), "--out", str(tmp_path)]
    )
    assert res.exit_code == 2
    assert "one or two particles" in res.output


def test_run_takes_the_integrator(tmp_path: Path) -> None:
    args = [
        "run",
        str(CASES / "oblique_pp_30.toml"),
        "--out",
        str(tmp_path),
        "--quiet",
        "--integrator",
        "synchronised",
    ]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    written = json.loads((tmp_path / "summary.json").read_text())
    case = variant("oblique_pp_30")
    runs = {
        m: summary(run_case(case, mode=fixed_step_mode(m))) for m in ("synchronised", "standard")
    }
    for data in (written, *runs.values()):
        data.pop("elapsed_s")
    # the synchronised mode's run, to the bit (JSON reads back every double)
    assert written == json.loads(json.dumps(runs["synchronised"]))
    # and the modes differ here: by 3.5e-6 m/s in a velocity (measured), so a CLI that
    # ran the standard mode whatever it was given would fail the line above
    gap = max(
        float(np.max(np.abs(np.subtract(a["velocity"], b["velocity"]))))
        for a, b in zip(
            runs["synchronised"]["particles"], runs["standard"]["particles"], strict=True
        )
    )
    assert gap > 1e-6
    bad = CliRunner().invoke(app, ["run", str(CASES / "oblique_pp_30.toml"), "--integrator", "x"])
    assert bad.exit_code == 2 and "--integrator" in bad.output


def test_an_unknown_mode_is_refused() -> None:
    with pytest.raises(ValueError, match="mode must be one of standard, synchronised, not"):
        fixed_step_mode("leapfrog")


def test_default_timesteps_span_the_contact_time() -> None:
    case = _elastic_normal()
    m_eff, r_eff, y_eff, v = _hertz(case)
    tc = analytic.hertz_contact_time(m_eff, r_eff, y_eff, v)
    dts = accuracy.default_timesteps(case)
    assert len(dts) == 8
    assert dts[0] == pytest.approx(tc / 10.0) and dts[-1] == pytest.approx(tc / 3000.0)
    at = accuracy.with_timestep(case, dts[3])
    assert at.simulation.steps * at.simulation.timestep == pytest.approx(case.simulation.duration)


def test_errors_are_na_where_the_reference_is_zero_or_round_off() -> None:
    def outcome(xi_a: float, spin: float) -> ContactOutcome:
        return ContactOutcome(
            velocity=np.array([[0.0, 0.0, 2.0]]),
            omega=np.array([[0.0, spin, 0.0]]),
            restitution=1.0,
            tangential_restitution=math.nan,
            contact_duration=1e-3,
            max_overlap=1e-4,
            xi_erosive=np.array([2e-5]),
            xi_abrasive=np.array([xi_a]),
            attrition=np.array([2e-5 + xi_a]),
        )

    # a normal impact: no spin, and abrasion from a last-bit tangential velocity
    errs = accuracy.errors(outcome(3e-7, 1.0), outcome(1e-22, 0.0))
    assert math.isnan(errs["omega"]) and math.isnan(errs["xi_abrasive"])
    assert math.isnan(errs["tangential_restitution"])
    assert errs["xi_erosive"] == 0.0 and errs["velocity"] == 0.0
    assert errs["attrition"] == approx(3e-7 / 2e-5, rel=1e-6)


def test_cli_asks_for_steps_when_the_case_has_no_contact(tmp_path: Path) -> None:
    # a sphere in free flight, no wall: neither an impact nor a resting contact gives a
    # contact time to choose the steps from (resting cases take the advisor's, below)
    text = (CASES / "normal_pw.toml").read_text()
    flight = tmp_path / "normal_pw.toml"
    flight.write_text(text[: text.index("[[walls]]")])
    res = CliRunner().invoke(app, ["accuracy", str(flight), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "--dts" in res.output


# -- the report over many cases (accuracy --all) -------------------------------------------


def _pt(dt: float, wall: float, **errs: float) -> accuracy.Point:
    return accuracy.Point(
        "reference", "standard", dt, 1, wall, {q: errs.get(q, math.nan) for q in accuracy.NAMES}
    )


def test_resting_cases_take_their_steps_from_the_advisor() -> None:
    from refmodel.study import accuracy_report as rep
    from refmodel.study.advisor import advise

    resting = variant("slide_to_roll")
    dts, tc, source = rep.case_timesteps(resting)
    times = [c.contact_time for c in advise(resting).contacts if c.contact_time is not None]
    assert source == "advisor" and tc == min(times)
    assert dts[0] == pytest.approx(tc / accuracy.DEFAULT_COARSEST)
    assert dts[-1] == pytest.approx(tc / rep.RESTING_FINEST)
    impact = _elastic_normal()
    dts, tc, source = rep.case_timesteps(impact)
    assert source == "impact" and dts == accuracy.default_timesteps(impact)
    assert tc == accuracy.first_contact_time(impact)


def test_wall_to_reach_interpolates_the_frontier_in_log_log() -> None:
    from refmodel.study import accuracy_report as rep

    # errors 1e-4 at 1 s and 1e-8 at 100 s: the straight log-log line passes 1e-6 at 10 s
    line = [_pt(1e-3, 1.0, velocity=1e-4), _pt(1e-4, 100.0, velocity=1e-8)]
    wall, best = rep.wall_to_reach(line[::-1], "velocity", 1e-6)
    assert wall == pytest.approx(10.0) and best == 1e-8
    wall, best = rep.wall_to_reach(line, "velocity", 1e-9)
    assert math.isnan(wall) and best == 1e-8
    # already there at the coarsest step: its cost is the bound
    assert rep.wall_to_reach(line, "velocity", 1e-3)[0] == 1.0
    assert all(math.isnan(v) for v in rep.wall_to_reach(line, "attrition", 1e-6))


def test_largest_step_within_the_budget_needs_every_finer_step_within_too() -> None:
    from refmodel.study import accuracy_report as rep

    line = [
        _pt(8e-4, 1.0, attrition=0.005),
        _pt(4e-4, 2.0, attrition=0.02),
        _pt(2e-4, 4.0, attrition=0.008),
        _pt(1e-4, 8.0, attrition=0.004),
    ]
    found = rep.largest_dt_within(line, "attrition", 0.01)
    assert found is not None and found.dt == 2e-4  # 8e-4 is under 1 % by luck only
    assert rep.largest_dt_within(line, "attrition", 0.001) is None
    assert rep.largest_dt_within(line, "velocity", 0.01) is None  # n/a


def test_the_converged_cost_meets_its_own_target() -> None:
    from refmodel.study import accuracy_report as rep

    cost = rep.converged_cost(_elastic_oblique(), rtols=(1e-7, 1e-10), repeats=1)
    assert cost.chosen is not None and all(w > 0.0 for w in cost.wall_s)
    assert cost.velocity[cost.chosen] <= rep.CONVERGED_TARGET
    assert cost.attrition[cost.chosen] <= rep.CONVERGED_TARGET
    # a looser tolerance is no more accurate (the reference is the tightest one)
    assert cost.velocity[0] >= cost.velocity[1]


def test_the_target_verdict_per_quantity() -> None:
    from refmodel.study import accuracy_report as rep

    def line(
        engine: str, walls: tuple[float, float], vel: tuple[float, float], att: tuple[float, float]
    ) -> list[accuracy.Point]:
        pts = [
            _pt(dt, w, velocity=v, attrition=a)
            for dt, w, v, a in zip((2e-4, 1e-4), walls, vel, att, strict=True)
        ]
        for p in pts:
            p.engine = engine
        return pts

    def verdicts(conv_wall: float, *lines: list[accuracy.Point]) -> dict[str, str]:
        points = [p for ln in lines for p in ln]
        result = accuracy.Sweep("x", 1.0, 1.0, None, points)  # type: ignore[arg-type]
        s = rep.summarise(
            result,
            variant("normal_pw"),
            1.0,
            "impact",
            rep.ConvergedCost([1e-10], [conv_wall], [1e-11], [1e-11], 0),
        )
        return s.verdicts()

    ref = line("reference", (0.01, 0.02), (1e-5, 1e-7), (1e-3, 1e-4))
    lig = line("liggghts", (0.5, 0.6), (1e-5, 1e-7), (1e-3, 1e-4))
    # velocity: the reference line gets there between its points, at 0.01 .. 0.02 s
    # attrition: never reached; settled only if every line spent more than the converged mode
    assert verdicts(0.05, ref, lig) == {"velocity": "no", "attrition": "open"}
    assert verdicts(0.005, ref, lig) == {"velocity": "yes", "attrition": "yes (not reached)"}
    assert verdicts(0.05, lig) == {"velocity": "yes", "attrition": "yes (not reached)"}
    exact = line("reference", (0.01, 0.02), (1e-5, 1e-7), (0.0, 0.0))
    assert verdicts(0.05, exact)["attrition"] == "no (at the coarsest step)"


def test_a_case_the_converged_mode_refuses_is_reported_with_its_reason(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from refmodel.integrate.converged import UnsupportedCase
    from refmodel.study import accuracy_report as rep

    def refuse(case: Case) -> ContactOutcome:
        raise UnsupportedCase(f"{case.name}: contact.settings.x: not solved here")

    monkeypatch.setattr(rep, "converged", refuse)
    s = rep.report_case(variant("normal_pw"), ["reference"], ["standard"])
    assert s.refused == "contact.settings.x: not solved here" and s.sweep is None
    assert "contact.settings.x" in rep.summary_markdown([s])
    assert rep.report_case(variant("newtons_cradle"), ["reference"], ["standard"]).refused


def test_cli_all_writes_every_case_and_the_summary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import harness.cli.accuracy

    names = ("normal_pw", "slide_to_roll", "coating_moisture", "newtons_cradle")
    monkeypatch.setattr(
        harness.cli.accuracy, "bundled_cases", lambda: [CASES / f"{n}.toml" for n in names]
    )
    out = tmp_path / "all"
    res = CliRunner().invoke(
        app,
        [
            "accuracy",
            "--all",
            "--engine",
            "reference",
            "--modes",
            "standard",
            "--dts",
            "2e-4,1e-4,5e-5",
            "--out",
            str(out),
        ],
    )
    assert res.exit_code == 0, res.output
    for name in ("normal_pw", "slide_to_roll"):
        assert (out / name / "accuracy.csv").exists() and (out / name / "accuracy.png").exists()
    md = (out / "summary.md").read_text()
    assert "| normal_pw | reference / standard |" in md
    assert "| slide_to_roll | reference / standard |" in md
    # two particles resting on one wall: the converged mode refuses, and says why
    assert "- `coating_moisture`: " in md
    assert "newtons_cradle" not in md and "newtons_cradle" in res.output  # not two-body
    with open(out / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["case"] for r in rows} == {"normal_pw", "slide_to_roll", "coating_moisture"}
    assert (out / "frontier.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "[2/3] slide_to_roll" in res.output  # progress, a line a run


def test_cli_wants_a_case_or_all(tmp_path: Path) -> None:
    for args in ([], ["--all", str(CASES / "normal_pw.toml")]):
        res = CliRunner().invoke(app, ["accuracy", *args, "--out", str(tmp_path)])
        assert res.exit_code == 2 and "--all" in res.output


def test_engine_agreement_compares_outcomes_at_the_same_step() -> None:
    from refmodel.study import accuracy_report as rep

    case = _elastic_normal()
    dts = _sweep_dts(case, points=3)
    result = accuracy.sweep(case, dts, modes=("standard",), reference=_reference("normal"))
    summary = rep.CaseSummary(case.name, sweep=result)
    assert math.isnan(summary.engines_agree())  # no LIGGGHTS line
    # the reference's standard mode standing in for the add-on: identical outcomes
    twin = [
        accuracy.Point(
            "liggghts-attrition", "standard", p.dt, p.steps, p.wall_s, p.errors, p.outcome
        )
        for p in result.points
    ]
    result.points += twin
    assert summary.engines_agree() == 0.0
    # an add-on whose rebound velocity is off by 1e-6 of itself at one step
    p = twin[1]
    assert p.outcome is not None
    twin[1].outcome = dataclasses.replace(p.outcome, velocity=p.outcome.velocity * (1.0 + 1e-6))
    assert summary.engines_agree() == approx(1e-6, rel=1e-6)


def test_an_engine_that_cannot_run_the_case_is_left_out_with_the_reason(
    tmp_path: Path, liggghts: str
) -> None:
    """A case the model computes but stock LIGGGHTS cannot run as written (it wears,
    and its modulus is below LIGGGHTS' floor): the reference's lines are swept, the
    engine is named with the reason, and the exit status is 0."""
    text = (CASES / "normal_pw.toml").read_text().replace('name = "normal_pw"', 'name = "soft"')
    soft = tmp_path / "soft.toml"
    soft.write_text(text.replace("youngsModulus = 5.0e6\n", "youngsModulus = 1.0e6\n", 1))
    out = tmp_path / "acc"
    res = CliRunner().invoke(
        app,
        [
            "accuracy",
            str(soft),
            "--engine",
            "reference,liggghts",
            "--liggghts",
            liggghts,
            "--modes",
            "standard",
            "--dts",
            "2e-5,1e-5",
            "--out",
            str(out),
            "--quiet",
        ],
    )
    assert res.exit_code == 0, res.output
    text = " ".join(res.output.split())
    assert (
        "not runnable in liggghts: materials.1.youngsModulus = 1e+06 Pa is below "
        "LIGGGHTS' minimum 5e+06 Pa"
    ) in text
    with open(out / "accuracy.csv", newline="") as fh:
        rows = list(csv.reader(fh))[1:]
    assert [(r[0], r[1]) for r in rows] == [("reference", "standard")] * 2
    # at LIGGGHTS' floor the modulus is fine, but stock LIGGGHTS has no wear
    from harness.check.accuracy import sweep_not_runnable
    from harness.engines.registry import LIGGGHTS_ENGINES

    reason = sweep_not_runnable(LIGGGHTS_ENGINES["liggghts"], variant("normal_pw"))
    assert reason is not None and "no history/attrition" in reason
    assert sweep_not_runnable(LIGGGHTS_ENGINES["liggghts-attrition"], variant("normal_pw")) is None
