"""``attrition codes``: LAMMPS against LIGGGHTS, each difference attributed to a dialect
switch by turning one switch at a time in the reference (harness/codes/).

The physics checked: the reference's dialects are the two codes; a head-on impact has
no difference at all; a switch that cannot act (a pair's history after a single impact,
a wall's torque arm on a pair, the erosion at the first step in contact) changes
nothing; and in gross sliding on a wall the whole spin difference is the torque arm's,
R against R - delta/2, as the Hertz force pulse gives it in closed form."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import hertz_inputs, variant
from scipy.special import beta
from typer.testing import CliRunner

from attrition.cli import app
from harness.codes import runs as codes
from refmodel import analytic
from refmodel.case.files import with_changes
from refmodel.case.model import Case
from refmodel.contact.dialect import DIALECTS
from refmodel.integrate.ensemble import run_members
from refmodel.study.sweep.frame import impact_frame

runner = CliRunner()

#: the head-on case of the module's run: two glass spheres, 600 steps
HEAD_ON = "chung_ooi_1_glass_headon"


def _text(output: str) -> str:
    """The output with rich's line wrapping undone."""
    return " ".join(output.split())


@pytest.fixture(scope="module")
def report(
    liggghts_attrition: str, lammps: str, tmp_path_factory: pytest.TempPathFactory
) -> dict[str, Any]:
    """codes.json of one run over an oblique pair, a head-on pair and a case LAMMPS
    cannot run; the CLI's exit status and files checked on the way."""
    out = tmp_path_factory.mktemp("codes")
    args = ["codes", "oblique_pp_30", HEAD_ON, "heating_sliding", "--out", str(out)]
    result = runner.invoke(app, [*args, "--liggghts", liggghts_attrition, "--lammps", lammps])
    assert result.exit_code == 0, result.output
    text = _text(result.output)
    assert "heating_sliding: not runnable in lammps" in text
    assert f"LAMMPS' attrition: {codes.POST_PROCESSED}" in text
    # an oblique case has a plot; a head-on one has nothing to plot, and says so
    assert (out / "oblique_pp_30.png").stat().st_size > 1000
    assert not (out / f"{HEAD_ON}.png").exists()
    md = (out / "codes.md").read_text(encoding="utf-8")
    assert "No difference above round-off" in md and "![oblique_pp_30](oblique_pp_30.png)" in md
    data: dict[str, Any] = json.loads((out / "codes.json").read_text(encoding="utf-8"))
    return {c["name"]: c for c in data["cases"]}


def _scale(case: dict[str, Any], q: str) -> float:
    """An outcome's scale (harness.codes.runs.Comparison.scale): the impact speed for
    velocities, that over R for the spin, 1 for ratios, the value itself otherwise."""
    return float(case["scale"][q])


@pytest.mark.liggghts
@pytest.mark.lammps
def test_the_reference_dialects_are_the_two_codes(report: dict[str, Any]) -> None:
    """LIGGGHTS equals the reference's liggghts dialect and LAMMPS its lammps dialect in
    every outcome, to 1e-9 of its scale: the attrition too, LIGGGHTS' its own (the
    add-on), LAMMPS' post-processed from its contacts (harness.engines.postprocess)."""
    for name in ("oblique_pp_30", HEAD_ON):
        c = report[name]
        assert c["dialects_match"], c["dialect_errors"]
        for code in codes.CODES:
            errors = c["dialect_errors"][code]
            assert all(e is not None and e <= 1e-9 for e in errors.values()), (code, errors)
        assert c["attrition_from"][codes.LIGGGHTS_ATTRITION] == codes.OWN_WEAR
        assert c["attrition_from"][codes.LAMMPS_ENGINE] == codes.POST_PROCESSED
    assert "heating_tangential_history" in report["heating_sliding"]["not_runnable"]


@pytest.mark.liggghts
@pytest.mark.lammps
def test_the_codes_differ_as_the_reference_dialects_do(report: dict[str, Any]) -> None:
    """On the oblique pair, LAMMPS - LIGGGHTS (two programs) equals the reference's
    lammps - liggghts dialect (one model) in every outcome to 1e-9 of its scale, and it
    is real: the spin differs by more than the round-off by orders (the slip arm alone
    is of order delta/R, delta/R = 0.13 here)."""
    c = report["oblique_pp_30"]
    for q in codes.OUTCOMES:
        whole, ref = c["difference"][q], c["reference_difference"][q]
        assert abs(whole - ref) <= 1e-9 * _scale(c, q), q
    delta_over_r = c["values"][codes.LIGGGHTS_ATTRITION]["max_overlap"] / 0.005
    assert abs(c["relative_difference"]["rebound_spin"]) > 0.1 * delta_over_r


@pytest.mark.liggghts
@pytest.mark.lammps
def test_switches_that_cannot_act_change_nothing(report: dict[str, Any]) -> None:
    """On a single pair impact: the pair's history is never used again once the pair
    parts (``pair_history``), a pair has no wall (``wall_torque_arm``): exactly 0. The
    damping coefficients are solved to equal LIGGGHTS' to the last bits: round-off.
    The erosion is set at the first step in contact by the normal speed of free
    flight, before any switch can act: exactly 0 for every switch."""
    c = report["oblique_pp_30"]
    for s in ("pair_history", "wall_torque_arm"):
        assert all(d == 0.0 for d in c["switches"][s]["difference"].values()), s
    damping = c["switches"]["damping"]["difference"]
    assert all(abs(d) <= 1e-12 * _scale(c, q) for q, d in damping.items())
    for s in codes.SWITCHES:
        assert c["switches"][s]["difference"]["attrition_erosive"] == 0.0, s
    # the switches that do act make the difference: their sum and the remainder add up
    for q in codes.OUTCOMES:
        parts = math.fsum(c["switches"][s]["difference"][q] for s in codes.SWITCHES)
        assert parts + c["remainder"][q] == pytest.approx(c["reference_difference"][q], abs=1e-15)


@pytest.mark.liggghts
@pytest.mark.lammps
def test_a_head_on_impact_differs_in_nothing(report: dict[str, Any]) -> None:
    """Head-on, nothing turns and nothing slides: the codes and every switch alone agree
    to round-off in every outcome (the tangential ones are 0, or absent: no tangential
    restitution without tangential motion)."""
    c = report[HEAD_ON]
    for q in codes.OUTCOMES:
        bound = 1e-12 * _scale(c, q)
        assert abs(c["difference"][q] or 0.0) <= bound, q
        for s in codes.SWITCHES:
            assert abs(c["switches"][s]["difference"][q] or 0.0) <= bound, (s, q)
    assert c["values"][codes.LAMMPS_ENGINE]["tangential_restitution"] is None


def _gross_sliding(angle_deg: float) -> Case:
    """Chung & Ooi's test 4 (alumina on a rigid plane, 3.9 m/s, mu = 0.092) at
    ``angle_deg`` from the normal: above 32.5 degrees the contact slides throughout."""
    theta = math.radians(angle_deg)
    return variant(
        "chung_ooi_4_alumina_oblique",
        **{"particles[0].velocity": [3.9 * math.sin(theta), 0.0, -3.9 * math.cos(theta)]},
    )


def _torque_arm_estimate(case: Case) -> float:
    """(omega with arm R) / (omega with arm R - delta/2) - 1 for a sphere that slides
    throughout an elastic Hertz impact on a wall: the friction is mu Fn whatever the arm,
    so the spin is the integral of arm * mu Fn, and the ratio is (d/2) / (R - d/2) with
    d the force-weighted mean overlap. Hertz's pulse (delta'^2 = v^2 (1 - (delta/
    delta_max)^(5/2))) gives d = B(7/5, 1/2) / 2 delta_max = 0.8176 delta_max."""
    m, r, y = hertz_inputs(case)
    v = -float(np.array(case.bodies[0].velocity) @ impact_frame(case).normal)
    d = beta(1.4, 0.5) / 2.0 * analytic.hertz_max_overlap(m, r, y, v)
    return (d / 2.0) / (r - d / 2.0)


def test_in_gross_sliding_the_wall_torque_arm_makes_the_spin_difference() -> None:
    """The reference alone: LIGGGHTS with LAMMPS' wall torque arm R spins the sphere
    faster by the closed form above (within 2 %: e = 0.98 lowers delta_max by 0.8 %),
    and changes the tangential velocity by nothing (the friction is mu Fn either way).
    The slip arm changes nothing while the slip keeps its direction. Both one-switch
    dialects are gone from the registry afterwards."""
    case = _gross_sliding(60.0)
    frame = impact_frame(case)
    with codes.one_switch_dialects() as names:
        runs = [with_changes(case, contact={"dialect": d}) for d in ("liggghts", *names.values())]
        out = [codes.outcome_values(r.outcome, frame) for r in run_members(runs) if r.outcome]
    assert set(DIALECTS) == {"liggghts", "lammps"}
    base, by_switch = out[0], dict(zip(names, out[1:], strict=True))
    torque = by_switch["wall_torque_arm"]
    spin = torque["rebound_spin"] / base["rebound_spin"] - 1.0
    assert spin == pytest.approx(_torque_arm_estimate(case), rel=0.02)
    vt = base["rebound_tangential_velocity"]
    assert torque["rebound_tangential_velocity"] == pytest.approx(vt, rel=1e-12)
    slip = by_switch["slip_arm"]
    assert slip["rebound_spin"] == pytest.approx(base["rebound_spin"], rel=1e-12)


def test_one_switch_dialects_are_unregistered_even_when_the_run_fails() -> None:
    """They are process state: registered for the block, gone after it, exception or not."""
    with pytest.raises(RuntimeError), codes.one_switch_dialects() as names:
        assert all(DIALECTS[n] for n in names.values())
        assert names["coulomb_cap"] == "liggghts+coulomb_cap=total"
        raise RuntimeError("a failed run")
    assert set(DIALECTS) == {"liggghts", "lammps"}


@pytest.mark.liggghts
@pytest.mark.lammps
def test_a_sweep_in_both_codes(liggghts_attrition: str, lammps: str, tmp_path: Path) -> None:
    """Two angles of Chung & Ooi's test 4 sweep: the files are written. At 60 degrees
    (gross sliding on a plane) the slip arm and the history update change nothing, the
    torque arm changes the spin by its closed form, and the spin difference between
    LAMMPS and LIGGGHTS, two programs, is the torque arm's and the Coulomb cap's (which
    acts at the contact's onset only, when the first steps stick) and nothing else."""
    args = [
        "codes",
        "--sweep",
        "chung_ooi_4_alumina_oblique",
        "--vary",
        "impact.angle=20,60",
        "--vary",
        "simulation.duration=2.4e-5",
        "--out",
        str(tmp_path),
        "--liggghts",
        liggghts_attrition,
        "--lammps",
        lammps,
    ]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    name = "chung_ooi_4_alumina_oblique"
    for suffix in (".md", ".json", "_values.png", "_attribution.png"):
        assert (tmp_path / f"{name}{suffix}").is_file(), suffix
    data = json.loads((tmp_path / f"{name}.json").read_text(encoding="utf-8"))
    members = {m["name"]: m for m in data["members"]}
    assert set(members) == {"impact.angle=20", "impact.angle=60"}
    assert all(m["dialects_match"] for m in members.values())
    sixty = members["impact.angle=60"]
    spin = {s: sw["relative_difference"]["rebound_spin"] for s, sw in sixty["switches"].items()}
    assert spin["slip_arm"] == spin["history_update"] == 0.0
    assert spin["wall_torque_arm"] == pytest.approx(
        _torque_arm_estimate(_gross_sliding(60.0)), rel=0.02
    )
    whole = sixty["relative_difference"]["rebound_spin"]
    acting = spin["wall_torque_arm"] + spin["coulomb_cap"]
    assert whole == pytest.approx(acting, rel=1e-3)


def test_bad_arguments_are_refused_before_anything_runs(tmp_path: Path) -> None:
    """A scene of more than two bodies, --vary without --sweep: exit status 2, the
    reason, and nothing written."""
    out = tmp_path / "out"
    result = runner.invoke(app, ["codes", "newtons_cradle", "--out", str(out)])
    assert result.exit_code == 2
    assert "compared on two bodies" in _text(result.output)
    result = runner.invoke(app, ["codes", "oblique_pp_30", "--vary", "impact.angle=1,2"])
    assert result.exit_code == 2
    assert "--vary, --zip and --seed go with --sweep" in _text(result.output)
    assert not out.exists()
