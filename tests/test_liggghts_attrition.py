"""The add-on's ``tangential history/attrition`` in LIGGGHTS against the reference.

Each bundled case whose settings the add-on implements is run by
``liggghts-attrition`` and by refmodel at the same time step, through the harness's
cross-check (harness/compare.py): positions, velocities, spins and every per-atom
output the case enables must agree to the default tolerances (docs/harness.md);
where a cap acts, the add-on must land on it exactly, as the reference does."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import CASES, variant

from harness.compare import check_case, shortened
from harness.dumps import read_dump_custom
from harness.engine import run_liggghts
from harness.script import ScriptOptions, addon_supports, write_data, write_script
from refmodel.case import Case, load_case
from refmodel.integrate import run_case

pytestmark = pytest.mark.liggghts

SUPPORTED = sorted(p.stem for p in CASES.glob("*.toml") if addon_supports(load_case(p)))


def test_the_add_on_covers_a_good_share_of_the_cases() -> None:
    assert len(SUPPORTED) >= 12, SUPPORTED


#: the outputs each setting adds to the comparison
OUTPUTS = {
    "output_attrition_separate": ("attrition_erosive", "attrition_abrasive"),
    "coating_attrition": ("coating", "surfaceLiquidContent"),
    "heating_tangential_history": ("frictionalHeatingPower", "frictionalHeat"),
    "change_particle_mass": ("mass",),
    "change_particle_size": ("radius",),
}


@pytest.mark.parametrize("name", SUPPORTED)
def test_attrition_matches_the_reference(
    name: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    """Every per-atom output, through the harness's cross-check (harness/compare.py)."""
    case = variant(name)
    report = check_case(case, "liggghts-attrition", liggghts_attrition, tmp_path)
    assert report.passed, report.failure_message()
    assert report.mechanics_only is None
    compared = {q.name for q in report.quantities}
    expected = {"x", "v", "omega", "attrition", "attritionFlux"}
    s = case.contact.settings
    for attr, outputs in OUTPUTS.items():
        if s.on(attr):
            expected |= set(outputs)
    if s.coating_species_name is not None:
        expected.add("species_mass")
    assert compared >= expected, expected - compared
    attrition = next(q for q in report.quantities if q.name == "attrition")
    assert attrition.scale > 0.0 or name == "force_limit_below"
    limited = s.on("use_attrition_limit") or s.on("coating_attrition")
    if limited or s.coating_species_name is not None:
        # the add-on's cap acted: some particle reached it exactly, as in the reference
        frames = read_dump_custom(tmp_path / ScriptOptions().dump_file)
        cap = run_case(report_case(case)).wear_state
        assert cap is not None
        final = frames[-1].columns["f_attrition"]
        assert np.any(np.abs(final - cap.cap) <= 1e-15 * cap.cap)


def report_case(case: Case) -> Case:
    """The case as the cross-check ran it (assemblies shortened)."""
    return shortened(case)[0]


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
