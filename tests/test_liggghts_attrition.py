"""The add-on's ``tangential history/attrition`` in LIGGGHTS against the reference.

Each bundled case whose settings the add-on implements is run by
``liggghts-attrition`` and by refmodel at the same time step; the per-atom
``attrition`` (and ``attritionFlux``, the separate erosive / abrasive parts, the
coating and surfaceLiquidContent, the frictional heating power where the case
has them) of every dumped sample must agree to 1e-9 of its scale for two bodies,
and to 1e-6 over the first ASSEMBLY_HORIZON steps of an assembly (see
test_liggghts_mechanics.py for why); the cumulative frictionalHeat is compared
at the last step (the reference keeps only its final value)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import CASES, variant

from harness.dumps import read_dump_custom
from harness.engine import run_liggghts
from harness.script import ScriptOptions, addon_supports, write_data, write_script
from refmodel.case import load_case
from refmodel.integrate import run_case

pytestmark = pytest.mark.liggghts

ASSEMBLY_HORIZON = 4000
SUPPORTED = sorted(p.stem for p in CASES.glob("*.toml") if addon_supports(load_case(p)))


def test_the_add_on_covers_a_good_share_of_the_cases() -> None:
    assert len(SUPPORTED) >= 12, SUPPORTED


def _shortened(name: str) -> object:
    case = variant(name)
    if len(case.bodies) > 2 and case.simulation.steps > ASSEMBLY_HORIZON:
        case = variant(name, **{"simulation.duration": ASSEMBLY_HORIZON * case.simulation.timestep})
    return case


@pytest.mark.parametrize("name", SUPPORTED)
def test_attrition_matches_the_reference(
    name: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    case = _shortened(name)
    options = ScriptOptions()
    out = run_liggghts(
        liggghts_attrition, write_script(case, options), tmp_path,
        {options.data_file: write_data(case)},
    )  # fmt: skip
    frames = {f.step: f.columns for f in read_dump_custom(out.workdir / options.dump_file)}
    result = run_case(case)
    s = result.samples
    rel = 1e-9 if len(case.bodies) <= 2 else 1e-6
    settings = case.contact.settings
    p = result.scene.particles

    def scale_of(series: list[np.ndarray]) -> float:
        return max(float(np.max(np.abs(np.asarray(series)))), 1e-300)

    # column -> (reference per sample, scale)
    expected: dict[str, tuple[list[np.ndarray], float]] = {
        "f_attrition": (s.attrition, scale_of(s.attrition)),
        "f_attritionFlux": (s.flux, scale_of(s.flux)),
    }
    if settings.on("output_attrition_separate"):
        scale = expected["f_attrition"][1]
        expected["f_attrition_erosive"] = (s.erosive, scale)
        expected["f_attrition_abrasive"] = (s.abrasive, scale)
    if settings.on("coating_attrition"):
        coating = [np.maximum(p.coating0 - a, 0.0) for a in s.attrition]
        liquid = [p.surface_liquid for _ in s.step]
        expected["f_coating"] = (coating, scale_of(coating))
        expected["f_surfaceLiquidContent"] = (liquid, scale_of(liquid))
    if settings.on("heating_tangential_history"):
        expected["f_frictionalHeatingPower"] = (s.heating_power, scale_of(s.heating_power))
    if settings.coating_species_name is not None:
        species = [np.maximum(p.species0 - a * p.mass0, 0.0) for a in s.attrition]
        expected["f_species_mass"] = (species, scale_of(species))
    if settings.on("change_particle_mass"):
        expected["mass"] = (s.mass, scale_of(s.mass))
    if settings.on("change_particle_size"):
        expected["radius"] = (s.radius, scale_of(s.radius))
    compared = 0
    for n, step in enumerate(s.step):
        if step not in frames:
            continue
        for column, (series, scale) in expected.items():
            err = np.max(np.abs(series[n] - frames[step][column]))
            assert err <= rel * scale, f"{column} at step {step}: {err:.3g} (scale {scale:.3g})"
        compared += 1
    assert compared >= 2 and s.step[-1] in frames
    assert np.max(np.asarray(s.attrition)) > 0.0 or name == "force_limit_below"
    if settings.on("heating_tangential_history"):
        heat = frames[s.step[-1]]["f_frictionalHeat"]
        scale = max(float(np.max(np.abs(result.heat))), 1e-300)
        assert scale > 1e-300
        assert np.max(np.abs(result.heat - heat)) <= rel * scale
    limited = settings.on("use_attrition_limit") or settings.on("coating_attrition")
    if limited or settings.coating_species_name is not None:
        # the cap acted: some particle reached it exactly
        cap = result.wear_state.cap if result.wear_state is not None else None
        assert cap is not None
        assert np.any(np.abs(frames[s.step[-1]]["f_attrition"] - cap) <= 1e-15 * cap)


def test_the_clamp_cases_are_supported() -> None:
    """The per-step accounting (fix attrition/step) covers the cap, coating, heating,
    species and mass / size change."""
    for name in (
        "attrition_limit_reached",
        "coating_moisture",
        "heating_sliding",
        "species_mass_size",
    ):
        assert name in SUPPORTED, name


def test_mechanics_of_the_add_on_are_stock_history(
    liggghts: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    """With wear on, the add-on's trajectories are bit for bit stock LIGGGHTS' history."""
    case = variant("oblique_pw_45")
    columns = ("x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz")
    runs = {}
    for binary, tangential in ((liggghts, "history"), (liggghts_attrition, None)):
        options = ScriptOptions(tangential=tangential)
        work = tmp_path / (tangential or "attrition")
        run_liggghts(
            binary, write_script(case, options), work, {options.data_file: write_data(case)}
        )
        runs[binary] = {f.step: f.columns for f in read_dump_custom(work / options.dump_file)}
    stock, addon = runs[liggghts], runs[liggghts_attrition]
    assert stock.keys() == addon.keys()
    for step in stock:
        for c in columns:
            assert np.array_equal(stock[step][c], addon[step][c]), (step, c)
