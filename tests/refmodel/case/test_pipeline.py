"""The compiled pipeline: which stages a scene runs, why the others are left out, and
that a stage left out allocates nothing (no per-particle totals, no contact history)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from conftest import variant

from refmodel.case.model import Case
from refmodel.case.pipeline import Pipeline, compile_pipeline
from refmodel.case.scene import build_scene
from refmodel.integrate.runner import run_case
from refmodel.integrate.stepper import Stepper

SETTINGS = "contact.settings."
MECHANICS = ("contact_detection", "normal_force", "tangential_force")
#: tangential history without any of history/attrition's settings
HISTORY = {"contact.tangential": "history", "contact.settings": {}}


def _reason(pipe: Pipeline, name: str) -> str:
    (stage,) = [s for s in pipe.stages if s.name == name]
    return stage.reason


def _assert_stages(pipe: Pipeline, active: set[str], inactive: dict[str, str]) -> None:
    """``active`` run; each of ``inactive`` does not, with that fragment in its reason."""
    names = [s.name for s in pipe.stages]
    assert len(names) == len(set(names))
    assert set(pipe.effects) == active | set(MECHANICS)
    for name, fragment in inactive.items():
        assert not pipe.active(name), name
        assert fragment in _reason(pipe, name), (name, _reason(pipe, name))


def _severity_zero(name: str, field: str) -> Case:
    """A bundled case with ``field`` zero on every type pair."""
    pairs = variant(name).interactions
    return variant(name, **{f"interactions.{key}.{field}": 0.0 for key in pairs})


def test_the_mechanics_always_run() -> None:
    pipe = compile_pipeline(variant("oblique_pp_30", **HISTORY))
    for name in MECHANICS:
        assert pipe.active(name)
    assert "history" in _reason(pipe, "tangential_force")
    assert pipe.stages[0].name == "contact_detection"


def test_bundled_case_with_erosion_and_abrasion() -> None:
    pipe = compile_pipeline(variant("stream_on_layer"))
    _assert_stages(
        pipe,
        {"erosion", "abrasion"},
        {
            "attrition_limit": "useAttritionLimit is off",
            "coating": "coatingAttrition is off",
            "species": "coatingSpeciesName is off",
            "mass_change": "changeParticleMass is off",
            "size_change": "changeParticleSize is off",
            "heating": "heating_tangential_history is off",
        },
    )
    assert pipe.wear


@pytest.mark.rule("R17")
def test_tangential_history_has_no_wear_stage() -> None:
    pipe = compile_pipeline(variant("oblique_pp_30", **HISTORY))
    wear = (
        "erosion",
        "abrasion",
        "attrition_limit",
        "coating",
        "species",
        "mass_change",
        "size_change",
    )
    _assert_stages(pipe, set(), {name: "history" for name in wear})
    assert not pipe.wear


@pytest.mark.rule("R17")
@pytest.mark.parametrize(
    ("field", "off", "on"),
    [
        ("erosiveWearSeverity", "erosion", "abrasion"),
        ("abrasiveWearSeverity", "abrasion", "erosion"),
    ],
)
def test_a_severity_zero_everywhere_switches_its_stage_off(field: str, off: str, on: str) -> None:
    pipe = compile_pipeline(_severity_zero("stream_on_layer", field))
    _assert_stages(pipe, {on}, {off: f"{field} is zero for every type pair"})


def test_a_severity_non_zero_on_one_pair_keeps_its_stage() -> None:
    changes = {f"interactions.{key}.erosiveWearSeverity": 0.0 for key in ("1-1", "1-2")}
    assert compile_pipeline(variant("stream_on_layer", **changes)).active("erosion")


def test_both_severities_zero_leave_the_limits_without_a_stage() -> None:
    zero = {f"interactions.1-1.{f}": 0.0 for f in ("erosiveWearSeverity", "abrasiveWearSeverity")}
    case = variant("attrition_limit_reached", **zero)
    pipe = compile_pipeline(case)
    _assert_stages(pipe, set(), {"attrition_limit": "no erosion or abrasion stage runs"})
    assert not pipe.wear


def test_effects_restrict_the_stages() -> None:
    pipe = compile_pipeline(variant("stream_on_layer", **{"simulation.effects": ["erosion"]}))
    _assert_stages(pipe, {"erosion"}, {"abrasion": "not listed in simulation.effects"})


def test_effects_cannot_switch_a_stage_on() -> None:
    case = variant("stream_on_layer", **{"simulation.effects": ["erosion", "abrasion", "heating"]})
    pipe = compile_pipeline(case)
    _assert_stages(pipe, {"erosion", "abrasion"}, {"heating": "heating_tangential_history is off"})


def test_coating_attrition_on() -> None:
    pipe = compile_pipeline(variant("coating_moisture"))
    _assert_stages(
        pipe,
        {"abrasion", "coating"},
        {"erosion": "erosiveWearSeverity is zero", "species": "coatingSpeciesName is off"},
    )
    assert "coatingAttrition on" in _reason(pipe, "coating")


def test_species_with_mass_and_size_change() -> None:
    pipe = compile_pipeline(variant("species_mass_size"))
    _assert_stages(
        pipe,
        {"abrasion", "species", "mass_change", "size_change"},
        {"coating": "coatingAttrition is off", "erosion": "erosiveWearSeverity is zero"},
    )
    assert "coat" in _reason(pipe, "species")


def test_species_left_out_by_effects() -> None:
    case = variant("species_mass_size", **{"simulation.effects": ["abrasion", "species"]})
    pipe = compile_pipeline(case)
    _assert_stages(
        pipe,
        {"abrasion", "species"},
        {"mass_change": "not listed in simulation.effects", "size_change": "not listed"},
    )


@pytest.mark.rule("R15", "R17")
def test_heating_with_tangential_history() -> None:
    pipe = compile_pipeline(variant("heating_sliding", **{"contact.tangential": "history"}))
    _assert_stages(pipe, {"heating"}, {"erosion": "history", "abrasion": "history"})
    assert "heating_tangential_history on" in _reason(pipe, "heating")


def test_heating_left_out_by_effects() -> None:
    pipe = compile_pipeline(variant("heating_sliding", **{"simulation.effects": ["abrasion"]}))
    _assert_stages(pipe, {"abrasion"}, {"heating": "not listed in simulation.effects"})


def test_staged_settings_switch_off_the_stages_left_out() -> None:
    """What the LIGGGHTS add-on is told: the setting of a stage left out off, the
    severity of a wear stage left out zero; the stages that run keep theirs."""
    case = variant("species_mass_size", **{"simulation.effects": ["abrasion", "species"]})
    staged = compile_pipeline(case).staged_settings(case)
    s = staged.settings
    assert s.coating_species_name == case.contact.settings.coating_species_name is not None
    assert s.change_particle_mass == s.change_particle_size == "off"
    assert staged.zeroed == {"erosive_wear_severity"}
    case = variant("heating_sliding", **{"simulation.effects": ["heating"]})
    staged = compile_pipeline(case).staged_settings(case)
    assert staged.settings.on("heating_tangential_history")
    assert staged.zeroed == {"erosive_wear_severity", "abrasive_wear_severity"}


def test_explain_lists_every_stage() -> None:
    pipe = compile_pipeline(variant("stream_on_layer"))
    lines = pipe.explain().splitlines()
    assert len(lines) == len(pipe.stages)
    for line, stage in zip(lines, pipe.stages, strict=True):
        assert line.startswith("+" if stage.active else "-")
        assert stage.name in line and stage.reason in line


# -- a stage that is off is not allocated -------------------------------------------------


def _stepper(case: Case) -> Stepper:
    return Stepper(build_scene(case), compile_pipeline(case))


def _history_keys(case: Case) -> tuple[set[str], set[str]]:
    stepper = _stepper(case)
    return set(stepper.pairs.history), set(stepper.wall_candidates.history)


SHORT: dict[str, Any] = {"simulation.duration": 1.0e-3}


def test_erosion_off_allocates_no_erosive_totals_and_no_eroded_history() -> None:
    case = variant("pressed_sliding_pair", **SHORT)  # erosiveWearSeverity 0
    assert not compile_pipeline(case).active("erosion")
    result = run_case(case)
    assert result.wear_state is not None and result.wear_state.erosive is None
    assert result.wear_state.abrasive is not None
    pairs, walls = _history_keys(case)
    assert "eroded" not in pairs and "eroded" not in walls
    assert "shear" in pairs and "shear" in walls


def test_erosion_on_allocates_the_eroded_history() -> None:
    case = variant("pressed_sliding_pair", **{"interactions.1-1.erosiveWearSeverity": 1.0e-7})
    assert compile_pipeline(case).active("erosion")
    pairs, walls = _history_keys(case)
    assert "eroded" in pairs and "eroded" in walls


def test_abrasion_off_allocates_no_abrasive_totals() -> None:
    case = variant("oblique_pp_30", **{"interactions.1-1.abrasiveWearSeverity": 0.0})
    result = run_case(case)
    assert result.wear_state is not None
    assert result.wear_state.abrasive is None and result.wear_state.erosive is not None


def test_no_wear_allocates_no_wear_state() -> None:
    result = run_case(variant("pressed_sliding_pair", **SHORT, **HISTORY))
    assert result.wear_state is None
    assert np.all(result.attrition == 0.0)


def test_heating_off_allocates_no_heating_state() -> None:
    result = run_case(variant("slide_to_roll", **SHORT))
    assert result.heating_state is None
    assert np.all(result.heat == 0.0)


def test_heating_on_allocates_the_heating_state() -> None:
    result = run_case(variant("heating_sliding", **SHORT))
    assert result.heating_state is not None
    assert result.heat[0] > 0.0


def test_no_history_keeps_no_shear() -> None:
    case = variant(
        "pressed_sliding_pair", **{"contact.tangential": "no_history", "contact.settings": {}}
    )
    pairs, walls = _history_keys(case)
    assert "shear" not in pairs and "shear" not in walls
    assert "eroded" not in pairs


def test_diagnostics_off_keeps_no_diagnostics() -> None:
    case = variant("pressed_sliding_pair", **SHORT)
    pairs, walls = _history_keys(case)
    assert pairs == {"shear"} and walls == {"shear"}
    assert run_case(case).diagnostics is None
