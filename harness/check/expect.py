"""The values of ``liggghts-3.8`` entries of ``[[expect]]``: a case's end state measured in
stock LIGGGHTS 3.8.

Stock LIGGGHTS has no wear, so it runs the case's mechanics (``mechanics_case``:
tangential ``history``, wear settings off). That is the case's own motion wherever
wear does not feed back into it, i.e. without changeParticleMass and
changeParticleSize. The quantities are read from the dump frame of the last step.
"""

from __future__ import annotations

from pathlib import Path

from harness.check.compare import mechanics_case
from harness.engines.dumps import dumped_column
from harness.engines.liggghts.engine import LIGGGHTS
from harness.engines.registry import liggghts_engine
from refmodel.case.expectations import EXPECT_QUANTITIES
from refmodel.case.model import Case
from refmodel.case.outputs import STATE_COLUMNS
from refmodel.study.expect import STATE_SCENE_QUANTITIES, scene_value

#: What stock LIGGGHTS gives of the expect vocabulary: the state at the end.
LIGGGHTS_QUANTITIES = (*STATE_COLUMNS, *STATE_SCENE_QUANTITIES)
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
    steps = case.simulation.steps
    run = liggghts_engine(LIGGGHTS).run(binary, mechanics_case(case), workdir)
    last = run.frames()[-1]  # the harness always dumps the last step
    if last.step != steps:
        raise ValueError(f"{case.name}: the dump ends at step {last.step}, not {steps}")
    c = last.columns
    out: dict[tuple[str, int | None], float] = {}
    for row, atom in enumerate(c["id"].astype(int)):
        for q in STATE_COLUMNS:
            out[(q, int(atom))] = float(c[q][row])
    m, r, x, v, w = (dumped_column(c, name) for name in ("mass", "radius", "x", "v", "omega"))
    for q in STATE_SCENE_QUANTITIES:
        out[(q, None)] = scene_value(q, m, r, x, v, w)
    return out
