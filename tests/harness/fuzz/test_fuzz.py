"""``attrition fuzz`` (harness/fuzz/): random scenes across the keyword space in every
production engine, and the shrinking of a disagreement to a small case file.

The engines' runs: 200 random two-body scenes each with the default seed (issue 14:
at least 200 a engine in ``make test``; ``make fuzz`` runs 10,000 with a seed from the
clock). A planted disagreement (a wrapped add-on whose abrasion is 0.1 % off) is found
and shrunk to a case that still needs abrasion, and the case file written reproduces it
with ``attrition check`` (and passes with the real binary).
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from conftest import planted_engine
from typer.testing import CliRunner

from attrition.cli import app
from harness.engines.registry import production_engine
from harness.fuzz.draw import SWITCHES, draw, random_family
from harness.fuzz.run import DEFAULT_SEED
from harness.fuzz.shrink import shrink
from refmodel.case.files import bundled_cases, parse_case
from refmodel.case.model import Case
from refmodel.case.writer import case_toml

runner = CliRunner()
N_ENGINE = 200


def _drawn(engine: str = "liggghts-attrition", n: int = 320, seed: int = 7) -> list[Case]:
    return draw(production_engine(engine), n, seed).cases


def test_the_same_seed_draws_the_same_scenes() -> None:
    a = [random_family(np.random.default_rng(3), [f"s{k}" for k in range(4)]) for _ in "ab"]
    assert a[0] == a[1]
    other = random_family(np.random.default_rng(4), [f"s{k}" for k in range(4)])
    assert other != a[0]


def test_scenes_cover_the_keyword_space() -> None:
    """Over a few hundred scenes: both normal models, sphere-sphere and sphere-wall,
    every switch on and off, a coating and a species, the velocity limit within 1 % of
    the normal speed and well away from it, spin and no spin, out-of-plane impacts."""
    cases = _drawn()
    normals = {c.contact.normal for c in cases}
    assert normals == {"hertz", "hooke"}
    kinds = {bool(c.walls) for c in cases}
    assert kinds == {True, False}
    for keyword in SWITCHES:
        field = next(
            f
            for f, info in type(cases[0].contact.settings).model_fields.items()
            if info.alias == keyword
        )
        states = {cases_k.contact.settings.on(field) for cases_k in cases}
        assert states == {True, False}, keyword
    assert any(c.contact.settings.on("coating_attrition") for c in cases)
    assert any(c.contact.settings.coating_species_name for c in cases)
    edges = far = 0
    for c in cases:
        if not c.contact.settings.on("use_velocity_limit"):
            continue
        p = c.bodies[0]
        target = c.bodies[1].velocity if len(c.bodies) == 2 else (0.0, 0.0, 0.0)
        axis = 2 if c.walls else 0
        u_n = abs(p.velocity[axis] - target[axis])
        limit = c.interaction(1, c.walls[0].type if c.walls else c.bodies[1].type).velocity_limit
        assert limit is not None
        ratio = limit / u_n
        edges += abs(ratio - 1.0) <= 0.01
        far += abs(ratio - 1.0) > 0.05
    assert edges > 5 and far > 5, (edges, far)
    assert any(any(p.omega) for c in cases for p in c.bodies)
    assert any(not any(p.omega) for c in cases for p in c.bodies)
    assert any(p.velocity[2] != 0.0 for c in cases if not c.walls for p in c.bodies)


def test_scenes_touch_within_the_run_and_resolve_their_contact() -> None:
    """Each scene's bodies start apart and close at their normal speed, so that they
    touch within the run; the step resolves the contact (the advisor's count)."""
    from refmodel.study import advisor

    for c in _drawn(n=64):
        p = c.bodies[0]
        if c.walls:
            gap, closing = p.position[2] - p.radius, -p.velocity[2]
        else:
            q = c.bodies[1]
            gap = q.position[0] - p.position[0] - p.radius - q.radius
            closing = p.velocity[0] - q.velocity[0]
        assert gap > 0.0 and closing > 0.0, c.name
        flight = gap / closing
        assert flight < c.simulation.duration, c.name
        steps = [x.steps for x in advisor.advise(c).contacts if x.steps is not None]
        assert min(steps) >= 20, (c.name, steps)


def test_engine_refusals_are_drawn_again() -> None:
    """LAMMPS has no frictional heating nor mass and size change: its scenes never ask
    for them, and the draws it refused are counted by reason."""
    drawn = draw(production_engine("lammps"), 64, 5)
    assert len(drawn.cases) == 64
    assert drawn.refused, "some draws must have been refused"
    for c in drawn.cases:
        assert production_engine("lammps").not_runnable(c) is None
    assert all(reason.startswith("contact.") for reason in drawn.refused), drawn.refused


@pytest.mark.parametrize("path", bundled_cases(), ids=lambda p: p.stem)
def test_case_files_read_back_to_the_same_data(path: Path) -> None:
    """refmodel.case.writer writes TOML that tomllib reads back to the same dict."""
    data = tomllib.loads(path.read_text())
    assert tomllib.loads(case_toml(data, "a comment\nof two lines")) == data


def test_a_drawn_scene_written_and_read_is_the_same_case() -> None:
    drawn = draw(production_engine("lammps"), 16, 2)
    for c, data in zip(drawn.cases, drawn.data, strict=True):
        back = tomllib.loads(case_toml(data))
        assert parse_case(back, c.name) == c
        # floats come back bit for bit
        assert back == data


def test_shrinking_keeps_what_the_disagreement_needs() -> None:
    """A predicate standing for an engine that gets abrasion under a force limit wrong:
    the shrunk scene keeps abrasion and the force limit, drops every other setting and
    the spin, and is still a valid case that disagrees."""

    def disagrees(case: Case) -> bool:
        settings = case.contact.settings
        inter = case.interaction(1, case.walls[0].type if case.walls else case.bodies[1].type)
        return settings.on("use_force_limit") and bool(inter.abrasive_wear_severity)

    drawn = draw(production_engine("liggghts-attrition"), 160, 11)
    start = next(
        (
            d
            for c, d in zip(drawn.cases, drawn.data, strict=True)
            if disagrees(c) and len(d["contact"]["settings"]) >= 3
        ),
        None,
    )
    assert start is not None
    small, checks = shrink(start, disagrees)
    case = parse_case(small, small["name"])
    assert disagrees(case)
    assert set(small["contact"]["settings"]) == {"useForceLimit"}
    assert all(not any(p.get("omega", [0.0])) for p in small["particles"])
    assert all(i.get("erosiveWearSeverity", 0.0) == 0.0 for i in small["interactions"].values())
    assert 0 < checks <= 80


# -- the engines --------------------------------------------------------------------------


def _fuzz(engine: str, binary: str, out: Path, *extra: str) -> dict[str, object]:
    result = runner.invoke(
        app,
        [
            "fuzz",
            "--engine",
            engine,
            "--binary",
            binary,
            "--n",
            str(N_ENGINE),
            "--out",
            str(out),
            "--quiet",
            *extra,
        ],
    )
    summary = json.loads((out / "fuzz.json").read_text())
    assert result.exit_code == 0, result.output
    return summary


@pytest.mark.parametrize("engine", ["liggghts-attrition", "liggghts"])
def test_random_scenes_agree_in_liggghts(
    engine: str, liggghts: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    binary = liggghts_attrition if engine == "liggghts-attrition" else liggghts
    summary = _fuzz(engine, binary, tmp_path)
    assert summary["seed"] == DEFAULT_SEED and summary["scenes"] == N_ENGINE
    assert summary["disagreements"] == []
    # the ensemble is a screen: what differs there must be rare
    assert len(summary["differ_in_ensemble_only"]) <= N_ENGINE // 20


@pytest.mark.lammps
def test_random_scenes_agree_in_lammps(lammps: str, tmp_path: Path) -> None:
    summary = _fuzz("lammps", lammps, tmp_path)
    assert summary["disagreements"] == []
    assert len(summary["differ_in_ensemble_only"]) <= N_ENGINE // 20
    assert summary["refused_draws"]  # heating, mass and size change: LAMMPS has none


@pytest.mark.parametrize("engine", ["liggghts-attrition", "lammps"])
def test_random_assemblies_agree(
    engine: str, liggghts_attrition: str, lammps: str, tmp_path: Path
) -> None:
    """--assemblies: 8 to 32 spheres on a floor, each scene checked alone."""
    binary = liggghts_attrition if engine == "liggghts-attrition" else lammps
    summary = _fuzz(engine, binary, tmp_path, "--assemblies", "--n", "16")
    assert summary["kinds"] == {"assembly": 16}
    assert summary["disagreements"] == []


def test_assemblies_collide_and_wear() -> None:
    """Most drawn assemblies wear several of their spheres within their run."""
    from refmodel.integrate.runner import run_case

    cases = draw(production_engine("liggghts-attrition"), 6, 1, assemblies=True).cases
    worn = [int(np.count_nonzero(run_case(c).samples.attrition[-1])) for c in cases]
    assert all(8 <= len(c.bodies) <= 32 for c in cases)
    assert sum(w >= 2 for w in worn) >= 4, worn


def _abrasion_off_by(wrapper: Path, real: str, factor: float) -> Path:
    """The add-on, but every abrasiveWearSeverity it is given times ``factor``."""
    return planted_engine(
        wrapper,
        real,
        "words[:2] == ['fix', 'abrasiveWearSeverity']",
        "' '.join(words[:7] + [repr(float(w) * " + repr(factor) + ") for w in words[7:]])",
    )


def test_a_planted_disagreement_is_found_and_shrunk(
    liggghts_attrition: str, tmp_path: Path
) -> None:
    """Abrasion 0.1 % off in the engine: the scenes that abrade disagree; the first is
    shrunk to a case that still abrades (and needs nothing else of the model's wear);
    its case file fails ``attrition check`` with the planted engine and passes with the
    real one."""
    planted = _abrasion_off_by(tmp_path / "planted.sh", liggghts_attrition, 1.001)
    out = tmp_path / "found"
    result = runner.invoke(
        app,
        ["fuzz", "--binary", str(planted), "--n", "32", "--seed", "3", "--out", str(out)]
        + ["--shrink", "1", "--quiet"],
    )
    assert result.exit_code == 1, result.output
    summary = json.loads((out / "fuzz.json").read_text())
    found = summary["disagreements"]
    assert found and found[0]["shrunk"] and found[0]["confirmed_alone"]
    assert "abrasiveWearSeverity" in found[0]["uses"]
    assert "erosiveWearSeverity" not in found[0]["uses"]
    shrunk = out / found[0]["file"]
    data = tomllib.loads(shrunk.read_text())
    assert len(data["contact"].get("settings", {})) <= 1  # outputAttritionSeparate at most
    again = runner.invoke(app, ["check", str(shrunk), "--binary", str(planted), "--quiet"])
    assert again.exit_code == 1, again.output
    real = runner.invoke(app, ["check", str(shrunk), "--binary", liggghts_attrition, "--quiet"])
    assert real.exit_code == 0, real.output
    assert math.isfinite(found[0]["ratio_to_tolerance"])


def test_bad_arguments_are_refused() -> None:
    for args, message in (
        (["--n", "0"], "--n must be at least 1"),
        (["--shrink", "-1"], "--shrink at least 0"),
        (["--seed", "soon"], "--seed: 'soon' is neither"),
        (["--engine", "nope"], "unknown engine"),
    ):
        result = runner.invoke(app, ["fuzz", *args])
        assert result.exit_code == 2 and message in result.output, result.output
