"""The values of ``liggghts-3.8`` entries of ``[[expect]]``: a case's end state measured in
stock LIGGGHTS 3.8.

Stock LIGGGHTS has no wear, so it runs the case's mechanics (``mechanics_case``:
tangential ``history``, wear settings off). That is the case's own motion wherever
wear does not feed back into it, i.e. without changeParticleMass and
changeParticleSize. The quantities are read from the dump frame of the last step.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from refmodel.case import EXPECT_QUANTITIES, Case
from refmodel.output import STATE_COLUMNS

from .compare import mechanics_case
from .engine import run_case_liggghts

#: What stock LIGGGHTS gives of the expect vocabulary: the state at the end.
LIGGGHTS_QUANTITIES = (
    *STATE_COLUMNS,
    "momentum_x",
    "momentum_y",
    "momentum_z",
    "com_x",
    "com_y",
    "com_z",
    "kinetic_energy",
)
assert set(LIGGGHTS_QUANTITIES) <= set(EXPECT_QUANTITIES)


def liggghts_values(case: Case, binary: str, workdir: Path) -> dict[tuple[str, int | None], float]:
    """Every LIGGGHTS_QUANTITIES value of ``case`` at its last step in stock LIGGGHTS
    (``binary``), keyed by (quantity, particle id or None). Runs in ``workdir``."""
    s = case.contact.settings
    if s.on("change_particle_mass") or s.on("change_particle_size"):
        raise ValueError(
            f"{case.name}: with changeParticleMass or changeParticleSize the "
            "wear moves the particles; stock LIGGGHTS has no wear"
        )
    steps, every = case.simulation.steps, case.simulation.output_every
    if steps % every:
        raise ValueError(f"{case.name}: the last step {steps} is not dumped (output_every {every})")
    last = run_case_liggghts(binary, mechanics_case(case), workdir).frames()[-1]
    if last.step != steps:
        raise ValueError(f"{case.name}: the dump ends at step {last.step}, not {steps}")
    c = last.columns
    out: dict[tuple[str, int | None], float] = {}
    for row, atom in enumerate(c["id"].astype(int)):
        for q in LIGGGHTS_QUANTITIES[:11]:
            out[(q, int(atom))] = float(c[q][row])
    m, r = c["mass"], c["radius"]
    v = np.stack([c["vx"], c["vy"], c["vz"]], axis=1)
    w = np.stack([c["omegax"], c["omegay"], c["omegaz"]], axis=1)
    for k, axis in enumerate("xyz"):
        out[(f"momentum_{axis}", None)] = math.fsum(m * v[:, k])
        out[(f"com_{axis}", None)] = math.fsum(m * c[axis]) / math.fsum(m)
    out[("kinetic_energy", None)] = math.fsum(
        [
            *(0.5 * m * np.einsum("ij,ij->i", v, v)),
            *(0.2 * m * r**2 * np.einsum("ij,ij->i", w, w)),
        ]
    )
    return out
