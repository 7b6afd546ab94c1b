"""A run that cannot be physics is refused (refmodel.integrate.resolution,
docs/model.md "Time step"): a particle moving more than its radius in a step, from its
initial velocity or at any step, and a value that is not finite. Refused by the library
(UnresolvedRun, a CaseError), ``attrition run`` (exit 2, nothing written), the service
(422 naming the field) and sweeps (naming the member); run all the same only with
``allow_unresolved`` (``attrition check --allow-unresolved``)."""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import CASES, ROOT, case_dict
from fastapi.testclient import TestClient
from typer.testing import CliRunner

from attrition.cli import app as cli
from refmodel.case.files import parse_case
from refmodel.case.pipeline import compile_pipeline
from refmodel.case.scene import build_scene
from refmodel.integrate.ensemble import run_members
from refmodel.integrate.run_warnings import UnresolvedRun
from refmodel.integrate.runner import run, run_case
from refmodel.integrate.stepper import Stepper
from service.app import create_app
from service.settings import Settings

runner = CliRunner()
#: normal_pw's sphere: radius 5 mm, timestep 5e-7 s
RADIUS, DT = 0.005, 5.0e-7


def _pw(speed: float = -2.0, **simulation: Any) -> dict[str, Any]:
    data = case_dict("normal_pw")
    data.pop("expect")
    data["particles"][0]["velocity"] = [0.0, 0.0, speed]
    data["simulation"].update(simulation)
    return data


@pytest.mark.parametrize("speed", [-1e308, -1e154])
def test_a_start_too_fast_is_refused_naming_the_velocity(speed: float) -> None:
    with pytest.raises(UnresolvedRun) as caught:
        run_case(parse_case(_pw(speed), "normal_pw"))
    err = caught.value
    assert err.loc == ("particles", 0, "velocity") and err.quantity == "motion"
    assert (err.particle, err.step, err.member) == (1, 0, None)
    text = str(err)
    assert text.startswith("particles[0]: its initial velocity of ")
    assert f"{-speed:.6g} m/s" in text
    # the largest time step that resolves it: the radius over the speed
    assert f"resolves it is {RADIUS / -speed:.3g} s" in text


def test_the_largest_resolving_step_is_the_radius_over_the_speed() -> None:
    # 2 m/s: 2.5e-3 s moves the sphere exactly its radius; a step above is refused
    refused = parse_case(_pw(-2.0, timestep=2.6e-3, duration=2.6e-2), "normal_pw")
    with pytest.raises(UnresolvedRun, match=r"resolves it is 0\.0025 s"):
        run_case(refused)
    start = build_scene(parse_case(_pw(-2.0, timestep=2.4e-3, duration=2.4e-2), "normal_pw"))
    Stepper(start, compile_pipeline(start.case)).setup()  # the start passes


def test_a_particle_that_speeds_up_is_refused_at_its_step_naming_the_timestep() -> None:
    # gravity 10 m/s^2 away from the wall from 4 m/s: with 1 ms steps the sphere moves
    # its 5 mm radius in a step from 5 m/s, after some 100 steps
    data = _pw(4.0, timestep=1e-3, duration=0.3, gravity=[0.0, 0.0, 10.0])
    with pytest.raises(UnresolvedRun) as caught:
        run_case(parse_case(data, "normal_pw"))
    err = caught.value
    assert err.loc == ("simulation", "timestep") and 95 <= (err.step or 0) <= 105
    assert f"at step {err.step} its velocity of" in str(err)


def test_allow_unresolved_runs_it_and_records_the_tunnelling() -> None:
    result = run_case(parse_case(_pw(-1e308), "normal_pw"), allow_unresolved=True)
    (w,) = result.warnings
    assert (w.code, w.particle, w.step) == ("tunnelling", 1, 0)
    assert result.scene.particles.x[0, 2] < -1e300  # through the wall: not physics


def _poisoned(name: str, at: int, where: str, value: float = np.nan) -> tuple[UnresolvedRun, int]:
    """normal_pw run with ``where`` of particle 0 set to ``value`` at step ``at`` (from
    the progress callback, every 15 steps here): the refusal, and the step poisoned."""
    scene = build_scene(parse_case(_pw(), name))
    poisoned = []

    def poison(step: int, _steps: int) -> None:
        if step == at:
            p = scene.particles
            {"velocity": p.v, "position": p.x}[where][0, 0] = value
            poisoned.append(step)

    with pytest.raises(UnresolvedRun) as caught:
        run(scene, progress=poison)
    return caught.value, poisoned[0]


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_a_velocity_not_finite_is_refused_at_the_next_step(value: float) -> None:
    err, at = _poisoned("normal_pw", 30, "velocity", value)
    assert err.loc == ("simulation", "timestep")
    assert err.quantity == "velocity" and err.step == at + 1
    assert f"its velocity at step {at + 1} is not finite" in str(err)


def test_a_state_not_finite_is_refused_at_the_next_output_naming_it() -> None:
    # normal_pw outputs every 50 steps: poisoned at step 60, found at 100
    err, at = _poisoned("normal_pw", 60, "position")
    assert err.quantity == "position" and err.step == 100 and at == 60
    assert "position is not finite at step 100" in str(err)


def test_wear_not_finite_is_refused_naming_the_sum() -> None:
    scene = build_scene(parse_case(_pw(), "normal_pw"))
    stepper = Stepper(scene, compile_pipeline(scene.case))
    stepper.setup()
    stepper.check_finite()
    assert stepper.wear is not None
    stepper.wear.attrition[0] = np.inf
    with pytest.raises(UnresolvedRun, match=r"particles\[0\]: attrition is not finite"):
        stepper.check_finite()


def test_an_ensemble_member_refuses_the_run_naming_it() -> None:
    good, bad = parse_case(_pw(), "normal_pw"), parse_case(_pw(-1e154), "normal_pw")
    with pytest.raises(UnresolvedRun) as caught:
        run_members([good, good, bad], numbers=[10, 11, 12])
    assert caught.value.member == 12 and str(caught.value).startswith("member 12 (normal_pw)")


@pytest.mark.parametrize("speed", [-1e308, -1e154])
def test_the_cli_refuses_with_exit_2_and_writes_nothing(speed: float, tmp_path: Path) -> None:
    path = tmp_path / "normal_pw.toml"
    text = (CASES / "normal_pw.toml").read_text()
    path.write_text(
        text.replace("velocity = [0.0, 0.0, -2.0]", f"velocity = [0.0, 0.0, {speed!r}]")
    )
    out = tmp_path / "out"
    r = runner.invoke(cli, ["run", str(path), "--out", str(out), "--quiet"])
    assert r.exit_code == 2, r.output
    assert "refused: particles[0]: its initial velocity" in " ".join(r.output.split())
    assert not out.exists()
    sweep_out = tmp_path / "sweep"
    r = runner.invoke(
        cli,
        [
            "sweep",
            str(path),
            "--vary",
            "simulation.duration=1e-3,1.5e-3",
            "--out",
            str(sweep_out),
            "--quiet",
        ],
    )
    assert r.exit_code == 2, r.output
    assert "refused: member 0 (normal_pw): particles[0]" in " ".join(r.output.split())
    assert not sweep_out.exists()


@pytest.fixture(scope="module")
def client() -> TestClient:
    return TestClient(create_app(Settings()))


@pytest.mark.parametrize("speed", [-1e308, -1e154])
def test_the_service_refuses_with_422_naming_the_velocity(speed: float, client: TestClient) -> None:
    r = client.post("/v1/simulate", json={"case": _pw(speed)})
    assert r.status_code == 422, r.text
    (err,) = r.json()["detail"]
    assert err["field"] == "case.particles[0].velocity"
    assert "its initial velocity" in err["msg"] and "resolves it" in err["msg"]
    axes = [{"path": "simulation.duration", "values": [1e-3, 1.5e-3]}]
    r = client.post("/v1/sweep", json={"case": _pw(speed), "axes": axes})
    assert r.status_code == 422, r.text
    (err,) = r.json()["detail"]
    assert err["field"] == "case.particles[0].velocity"
    assert err["msg"].startswith("member 0 (normal_pw): particles[0]: its initial velocity")


def test_attrition_check_refuses_it_or_with_the_flag_reports_the_tunnelling(
    tmp_path: Path,
) -> None:
    """The exec example engine (refmodel behind the protocol) as the production engine;
    it refuses the scene itself, so the check fails either way: without the flag on the
    reference's refusal (no engine run), with it on the engine's, the tunnelling on the
    case's line."""
    example = ROOT / "tests" / "harness" / "engines" / "programs" / "reference_engine.py"
    wrapper = tmp_path / "engine"
    wrapper.write_text(
        f"#!/bin/sh\nexport PYTHONPATH={shlex.quote(str(ROOT))}\n"
        f'exec {shlex.quote(sys.executable)} {shlex.quote(str(example))} "$@"\n'
    )
    wrapper.chmod(0o755)
    path = tmp_path / "normal_pw.toml"
    text = (CASES / "normal_pw.toml").read_text()
    path.write_text(text.replace("velocity = [0.0, 0.0, -2.0]", "velocity = [0.0, 0.0, -1e308]"))
    base = ["check", str(path), "--engine", f"exec:{wrapper}", "--quiet", "--report"]
    r = runner.invoke(cli, [*base, str(tmp_path / "plain")])
    assert r.exit_code == 1, r.output
    (report,) = json.loads((tmp_path / "plain" / "report.json").read_text())["reports"]
    assert report["error"].startswith("the reference refuses the run: particles[0]")
    assert report["engine_s"] == 0.0 and report["warnings"] == []
    r = runner.invoke(cli, [*base, str(tmp_path / "flagged"), "--allow-unresolved"])
    assert r.exit_code == 1, r.output
    (report,) = json.loads((tmp_path / "flagged" / "report.json").read_text())["reports"]
    assert [w["code"] for w in report["warnings"]] == ["tunnelling"]
    assert report["engine_s"] > 0.0  # the engine ran
    md = (tmp_path / "flagged" / "report.md").read_text()
    assert "## normal_pw: FAIL (warnings: tunnelling)" in md
