"""The reference's mechanics against stock LIGGGHTS 3.8, step for step.

Every bundled case is run with its wear switched off (tangential ``history``, which
stock LIGGGHTS has; a few also with ``no_history``) by LIGGGHTS and by refmodel at
the same time step; every dumped sample of positions, velocities and spins must
agree to 1e-9 of the quantity's scale for two bodies (on this machine they agree
bit for bit). Assemblies are compared over their first ASSEMBLY_HORIZON steps, to
1e-6: a particle's simultaneous contacts are summed in another order than in
LIGGGHTS' neighbour list, and that round-off difference grows with every
collision until trajectories part (granular flow is chaotic)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import CASES, variant

from harness.dumps import read_dump_custom
from harness.engine import run_liggghts
from harness.script import ScriptOptions, write_data, write_script
from refmodel.integrate import run_case

pytestmark = pytest.mark.liggghts

NAMES = sorted(p.stem for p in CASES.glob("*.toml"))
ASSEMBLY_HORIZON = 4000
QUANTITIES = {
    "x": ("x", "y", "z"),
    "v": ("vx", "vy", "vz"),
    "omega": ("omegax", "omegay", "omegaz"),
}


PARAMS = [(n, "history") for n in NAMES] + [
    (n, "no_history") for n in ("oblique_pp_30", "oblique_pw_45", "slide_to_roll", "hooke_pw")
]


@pytest.mark.parametrize(("name", "tangential"), PARAMS)
def test_mechanics_match_stock_liggghts(
    name: str, tangential: str, liggghts: str, tmp_path: Path
) -> None:
    case = variant(name, **{"contact.tangential": tangential, "contact.settings": {}})
    if len(case.bodies) > 2 and case.simulation.steps > ASSEMBLY_HORIZON:
        horizon = ASSEMBLY_HORIZON * case.simulation.timestep
        case = variant(name, **{"contact.tangential": tangential, "contact.settings": {},
                                "simulation.duration": horizon})  # fmt: skip
    options = ScriptOptions()
    script = write_script(case, options)
    out = run_liggghts(liggghts, script, tmp_path, {options.data_file: write_data(case)})
    frames = {f.step: f for f in read_dump_custom(out.workdir / "dump.atoms")}
    result = run_case(case)
    s = result.samples
    rel = 1e-9 if len(case.bodies) <= 2 else 1e-6
    compared = 0
    for n, step in enumerate(s.step):
        if step not in frames:
            continue
        frame = frames[step].columns
        for attr, cols in QUANTITIES.items():
            ours = getattr(s, attr)[n]
            theirs = np.column_stack([frame[c] for c in cols])
            scale = max(np.max(np.abs(np.asarray(getattr(s, attr)))), 1e-3 if attr == "x" else 1e-6)
            err = np.max(np.abs(ours - theirs))
            assert err <= rel * scale, f"{attr} at step {step}: {err:.3g} (scale {scale:.3g})"
        compared += 1
    assert compared >= 2 and s.step[-1] in frames
