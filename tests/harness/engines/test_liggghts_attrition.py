"""The add-on's ``tangential history/attrition`` in LIGGGHTS against the reference.

Each bundled case whose settings the add-on implements is run by
``liggghts-attrition`` and by refmodel at the same time step, through the harness's
cross-check (harness/check/compare.py): positions, velocities, spins and every per-atom
output the case enables must agree to the default tolerances (docs/harness.md);
where a cap acts, the add-on must land on it exactly, as the reference does."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import BUNDLED, CASES, variant

from harness.check.compare import check_case, shortened
from harness.engines.dumps import read_dump_custom
from harness.engines.liggghts.engine import run_liggghts
from harness.engines.liggghts.script import (
    ScriptOptions,
    addon_unsupported,
    write_data,
    write_script,
)
from harness.engines.process import mpi_launcher
from harness.engines.registry import production_engine
from refmodel.case.fields import sphere_mass
from refmodel.case.files import load_case
from refmodel.case.model import Case
from refmodel.integrate.runner import run_case

pytestmark = pytest.mark.liggghts

SUPPORTED = [n for n in BUNDLED if addon_unsupported(load_case(CASES / f"{n}.toml")) is None]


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
    """Every per-atom output, through the harness's cross-check (harness/check/compare.py)."""
    case = variant(name)
    report = check_case(case, production_engine("liggghts-attrition"), liggghts_attrition, tmp_path)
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


def _dumps(
    binary: str, case: Case, work: Path, tangential: str | None = None, ranks: int = 1
) -> dict[int, dict[str, np.ndarray]]:
    options = ScriptOptions(tangential=tangential)
    launcher = mpi_launcher(ranks)
    run_liggghts(
        binary,
        write_script(case, options),
        work,
        {options.data_file: write_data(case)},
        launcher=launcher,
    )
    return {f.step: f.columns for f in read_dump_custom(work / options.dump_file)}


NO_FEEDBACK = [
    n
    for n in SUPPORTED
    if not any(
        load_case(CASES / f"{n}.toml").contact.settings.on(k)
        for k in ("change_particle_mass", "change_particle_size")
    )
]
STATE = ("x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz")


@pytest.mark.parametrize("name", NO_FEEDBACK)
def test_trajectories_equal_stock_history_where_wear_does_not_feed_back(
    name: str, liggghts: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    """Wear on, no mass or size change: the add-on's trajectories are stock LIGGGHTS'
    ``history`` trajectories, bit for bit (its mechanics are that class)."""
    case = report_case(variant(name))
    stock = _dumps(liggghts, case, tmp_path / "stock", tangential="history")
    addon = _dumps(liggghts_attrition, case, tmp_path / "addon")
    assert stock.keys() == addon.keys()
    for step in stock:
        for c in STATE:
            assert np.array_equal(stock[step][c], addon[step][c]), (step, c)


#: (case, tolerance on attrition relative to its scale) for 1 against 2 MPI ranks
RANKS = [
    ("oblique_pp_30", 1e-12),
    ("normal_pw", 1e-12),
    ("headon_pp_damped", 1e-12),
    ("colliding_cloud", 1e-9),
]


@pytest.mark.parametrize(("name", "rel"), RANKS)
def test_one_and_two_ranks_give_the_same_attrition(
    name: str, rel: float, liggghts_attrition: str, tmp_path: Path
) -> None:
    """Contacts across the processor boundary and ghost atoms count once per particle.
    Assemblies: the two decompositions sum contacts in another order, so round-off
    (1e-9 of the scale over the first 4,000 steps) is allowed there."""
    case = report_case(variant(name))
    one = _dumps(liggghts_attrition, case, tmp_path / "one")
    two = _dumps(liggghts_attrition, case, tmp_path / "two", ranks=2)
    assert one.keys() == two.keys()
    scale = max(float(np.max(np.abs(f["f_attrition"]))) for f in one.values())
    assert scale > 0.0
    for step in one:
        err = np.max(np.abs(one[step]["f_attrition"] - two[step]["f_attrition"]))
        assert err <= rel * scale, (step, err, scale)


#: (case, simulation.effects, the stage it leaves out): the add-on must run the stages
#: the reference runs (harness.engines.liggghts.script.addon_settings), wear included
EFFECTS = [
    ("oblique_pw_45", ["abrasion"], "erosion"),
    ("oblique_pw_45", ["erosion"], "abrasion"),
    ("attrition_limit_reached", ["abrasion"], "attrition_limit"),
    ("coating_moisture", ["abrasion"], "coating"),
    ("heating_sliding", ["abrasion"], "heating"),
    ("species_mass_size", ["abrasion", "species"], "mass_change"),
]


@pytest.mark.parametrize(
    ("name", "effects", "left_out"), EFFECTS, ids=[f"{n}-without-{s}" for n, _, s in EFFECTS]
)
def test_effects_are_checked_with_wear(
    name: str, effects: list[str], left_out: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    """A case with simulation.effects is checked with its wear: the add-on, told only
    the stages the reference runs, agrees with it on every output those stages give."""
    case = report_case(variant(name, **{"simulation.effects": effects}))
    report = check_case(case, production_engine("liggghts-attrition"), liggghts_attrition, tmp_path)
    assert report.passed, report.failure_message()
    assert report.mechanics_only is None
    compared = {q.name for q in report.quantities}
    assert {"attrition", "attritionFlux"} <= compared
    outputs = {
        "coating": {"coating", "surfaceLiquidContent"},
        "heating": {"frictionalHeatingPower", "frictionalHeat"},
        "mass_change": {"mass"},
    }
    assert not outputs.get(left_out, set()) & compared
    script = (tmp_path / "in.liggghts").read_text()
    if left_out in ("erosion", "abrasion"):
        # that severity is written as zero for every type pair
        prop = {"erosion": "erosiveWearSeverity", "abrasion": "abrasiveWearSeverity"}[left_out]
        (line,) = [ln for ln in script.splitlines() if f" {prop} peratomtypepair " in ln]
        assert all(float(v) == 0.0 for v in line.split()[7:]), line
    final = read_dump_custom(tmp_path / ScriptOptions().dump_file)[-1].columns
    if left_out == "heating":
        assert "heating_tangential_history on" not in script
        assert "f_frictionalHeatingPower" not in final
    elif left_out == "mass_change":
        # the add-on, told changeParticleMass off, keeps the worn sphere's initial mass
        p = case.bodies[0]
        assert final["f_attrition"][0] > 0.0
        assert final["mass"][0] == sphere_mass(p.diameter, p.density)
        assert "changeParticleMass" not in script
    elif left_out in ("erosion", "abrasion"):
        # the part left out is zero, the other one wears (outputAttritionSeparate on)
        kept = {"erosion": "abrasive", "abrasion": "erosive"}[left_out]
        assert np.all(final[f"f_attrition_{left_out[:-3]}ive"] == 0.0)
        assert np.all(final[f"f_attrition_{kept}"] > 0.0)
    elif left_out == "coating":
        # without the coating stage there is no moisture gate: the wet sphere (the
        # second, above maxMoisture) wears too, and no cap of its coating holds it
        assert np.all(final["f_attrition"] > 0.0)
        assert final["f_attrition"].max() > max(p.coating or 0.0 for p in case.bodies)
    if left_out == "attrition_limit":
        # uncapped, the sliding sphere wears past its attritionLimit
        limit = case.material(1).attrition_limit
        assert limit is not None and final["f_attrition"].max() > limit
        assert "useAttritionLimit" not in script
