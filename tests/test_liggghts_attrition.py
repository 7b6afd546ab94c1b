"""The add-on's ``tangential history/attrition`` in LIGGGHTS against the reference.

Each bundled case whose settings the add-on implements is run by
``liggghts-attrition`` and by refmodel at the same time step; the per-atom
``attrition`` of every dumped sample must agree to 1e-9 of its scale for two
bodies, and to 1e-6 over the first ASSEMBLY_HORIZON steps of an assembly (see
test_liggghts_mechanics.py for why)."""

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
    scale = max(float(np.max(np.asarray(s.attrition))), 1e-300)
    compared = 0
    for n, step in enumerate(s.step):
        if step not in frames:
            continue
        pairs = [(s.attrition[n], "f_attrition")]
        if case.contact.settings.on("output_attrition_separate"):
            pairs += [
                (s.erosive[n], "f_attrition_erosive"),
                (s.abrasive[n], "f_attrition_abrasive"),
            ]
        for ours, column in pairs:
            err = np.max(np.abs(ours - frames[step][column]))
            assert err <= rel * scale, f"{column} at step {step}: {err:.3g} (scale {scale:.3g})"
        compared += 1
    assert compared >= 2 and s.step[-1] in frames
    assert np.max(np.asarray(s.attrition)) > 0.0 or name == "force_limit_below"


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
