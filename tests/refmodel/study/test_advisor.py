"""The time-step advisor (refmodel.advisor) and its command-line use."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import BUNDLED, CASES, approx, variant
from typer.testing import CliRunner

from attrition.cli import app
from refmodel.study import advisor
from refmodel.study.advisor import advise, estimate_speeds

runner = CliRunner()


def test_rayleigh_time_of_glass_by_hand() -> None:
    """Glass, E 48 GPa, nu 0.2, rho 2800 kg/m3, r 10 mm: G = 48e9 / 2.4 = 20 GPa and
    t_R = pi 0.01 sqrt(2800 / 2e10) / (0.1631 0.2 + 0.8766) = 1.2929e-5 s."""
    by_hand = math.pi * 0.01 * math.sqrt(1.4e-7) / 0.90922
    assert by_hand == pytest.approx(1.2929e-5, rel=1e-4)
    got = advisor.rayleigh_time(
        np.array([0.01]), np.array([2800.0]), np.array([4.8e10]), np.array([0.2])
    )
    # the same formula in another order: measured equal to the bit; allow 1e-15 (a few ulps;
    # pytest.approx's own abs 1e-12 would have allowed 8e-8 of these 1.3e-5 s)
    assert got[0] == approx(by_hand, rel=1e-15)
    (glass,) = advise(variant("chung_ooi_1_glass_headon")).types
    assert glass.rayleigh_time == approx(by_hand, rel=1e-15)


def test_rayleigh_time_takes_the_hardest_particle_of_a_type() -> None:
    """t_R grows with r sqrt(rho): of two glass spheres the smaller one decides."""
    smaller = {"particles[1].diameter": 0.01, "particles[1].position": [0.006, 0, 0]}
    case = variant("chung_ooi_1_glass_headon", **smaller)
    (glass,) = advise(case).types
    assert glass.radius == 0.005
    assert glass.rayleigh_time == pytest.approx(0.5 * 1.2929e-5, rel=1e-4)


def test_speed_estimate_parts() -> None:
    assert estimate_speeds(variant("chung_ooi_1_glass_headon")).pairs == 20.0
    plane = estimate_speeds(variant("chung_ooi_2_al_plane"))
    assert (plane.pairs, plane.walls, plane.gravity) == (0.0, 0.2, 0.0)
    # gravity adds g T in a short run, sqrt(2 g H) over the height H in a long one
    g, h = 9.81, 0.100004
    short = variant("chung_ooi_2_al_plane", **{"simulation.gravity": [0.0, 0.0, -g]})
    assert estimate_speeds(short).gravity == pytest.approx(g * 1.0e-3, rel=1e-12)
    long = variant(
        "chung_ooi_2_al_plane", **{"simulation.gravity": [0.0, 0.0, -g], "simulation.duration": 1.0}
    )
    assert estimate_speeds(long).gravity == pytest.approx(math.sqrt(2 * g * h), rel=1e-12)
    sheared = estimate_speeds(variant("sheared_bed"))
    assert sheared.wall_shear == pytest.approx(0.2)


@pytest.mark.parametrize("name", [n for n in BUNDLED if n.startswith("chung_ooi_")])
def test_the_chung_ooi_cases_get_no_warning(name: str) -> None:
    advice = advise(variant(name))
    assert advice.warnings == [] and advice.suggested_timestep is None
    (contact,) = advice.contacts
    assert contact.steps is not None and 300 <= contact.steps <= 500


def test_too_few_steps_a_contact_warns_and_the_suggestion_removes_it() -> None:
    """Test 2's contact lasts 7.3e-4 s: 2e-5 s gives it 37 steps."""
    advice = advise(variant("chung_ooi_2_al_plane", **{"simulation.timestep": 2.0e-5}))
    (warning,) = advice.warnings
    assert "particle 1 - wall 2" in warning
    assert f"fewer than {advisor.MIN_STEPS_PER_CONTACT}" in warning
    assert advice.suggested_timestep is not None
    fixed = advise(
        variant("chung_ooi_2_al_plane", **{"simulation.timestep": advice.suggested_timestep})
    )
    assert fixed.warnings == []


def test_a_timestep_above_a_fifth_of_the_rayleigh_time_warns() -> None:
    """Aluminium, r 0.1 m: t_R = 1.07e-4 s. At 0.01 m/s the contact lasts 1.3e-3 s, so
    2.5e-5 s is still 53 steps a contact but 23 % of t_R."""
    slow = {"particles[0].velocity": [0.0, 0.0, -0.01], "simulation.duration": 3.0e-3}
    advice = advise(variant("chung_ooi_2_al_plane", **slow, **{"simulation.timestep": 2.5e-5}))
    (warning,) = advice.warnings
    assert "Rayleigh time" in warning and "type 1" in warning
    assert advice.suggested_timestep is not None
    assert advice.suggested_timestep <= 0.1 * 1.07e-4
    fixed = advise(
        variant(
            "chung_ooi_2_al_plane", **slow, **{"simulation.timestep": advice.suggested_timestep}
        )
    )
    assert fixed.warnings == []


def _case_file(tmp_path: Path, name: str, timestep: str) -> Path:
    text = (CASES / f"{name}.toml").read_text()
    path = tmp_path / f"{name}.toml"
    path.write_text(text.replace("timestep = 2.0e-6", f"timestep = {timestep}", 1))
    return path


def test_run_warns_on_stderr_and_still_runs(tmp_path: Path) -> None:
    path = _case_file(tmp_path, "chung_ooi_2_al_plane", "2.0e-5")
    result = runner.invoke(app, ["run", str(path), "--quiet", "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    assert "warning:" in result.stderr and "suggested simulation.timestep = 5e-06" in result.stderr
    assert "warning" not in result.stdout
    assert (tmp_path / "out" / "summary.json").exists()


def test_run_of_a_good_case_does_not_warn(tmp_path: Path) -> None:
    path = _case_file(tmp_path, "chung_ooi_2_al_plane", "2.0e-6")
    result = runner.invoke(app, ["run", str(path), "--quiet", "--out", str(tmp_path / "out")])
    assert result.exit_code == 0, result.output
    assert "warning" not in result.stderr


def test_advise_prints_the_table() -> None:
    result = runner.invoke(app, ["advise", str(CASES / "chung_ooi_3_alumina_e.toml")])
    assert result.exit_code == 0, result.output
    assert "Rayleigh" in result.stdout and "particle 1 - wall 2" in result.stdout
    assert "the timestep is fine" in result.stdout
