"""What a production engine's run gives: its frames (one a sampled step, read from
LIGGGHTS' ``dump custom`` files or an exec program's samples.csv), the columns each
quantity is read from, and the quantities a run with given settings is compared on."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from refmodel.case.model import CHECK_QUANTITIES
from refmodel.case.outputs import WEAR_OUTPUTS, wear_outputs
from refmodel.case.tables import ContactSettings, OnOffField

#: dump columns of the vector quantities
VECTOR_COLUMNS = {
    "x": ("x", "y", "z"),
    "v": ("vx", "vy", "vz"),
    "omega": ("omegax", "omegay", "omegaz"),
}
#: the wear outputs compared at every sample, in the order of the comparison's report
#: (frictionalHeat, a sum over the run, is compared at the last step only)
SAMPLED_WEAR = tuple(q for q in CHECK_QUANTITIES if q in WEAR_OUTPUTS and q != "frictionalHeat")
#: the state that attrition changes, each with its setting: (quantity, ContactSettings attribute)
CHANGED_BY: tuple[tuple[str, OnOffField], ...] = (
    ("mass", "change_particle_mass"),
    ("radius", "change_particle_size"),
)


@dataclass
class Frame:
    """One dumped time step: per-atom columns, rows sorted by atom id as read
    (:func:`read_dump_custom`); an engine's run gives them in body order
    (:meth:`in_body_order`)."""

    step: int
    columns: dict[str, NDArray[np.float64]]

    def in_body_order(self, ids: Sequence[int]) -> Frame:
        """This frame with row k the body whose atom id is ``ids[k]`` (the case's
        ``body_ids``: a particle's ``id``, else its 1-based position): how a production
        engine's samples are paired with the reference's particles, by id, never by the
        order a code writes them in. ValueError if the frame's atoms are not those ids."""
        got = self.columns["id"]
        want = np.asarray(ids, dtype=np.float64)
        order = np.argsort(got, kind="stable")
        at = order[np.searchsorted(got[order], want).clip(0, max(len(got) - 1, 0))]
        if len(got) != len(want) or not np.array_equal(got[at], want):
            raise ValueError(
                f"step {self.step}: the atoms are ids {_listed(got)}, not the case's "
                f"{_listed(want)}"
            )
        return Frame(self.step, {name: column[at] for name, column in self.columns.items()})


def _listed(ids: NDArray[np.float64], most: int = 5) -> str:
    shown = ", ".join(str(int(i)) for i in sorted(ids)[:most])
    return shown + (" ..." if len(ids) > most else "")


def read_dump_custom(path: str | Path) -> list[Frame]:
    """All frames of a ``dump custom`` file, in file order."""
    frames: list[Frame] = []
    lines = Path(path).read_text(encoding="ascii").splitlines()
    k = 0
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            step = int(lines[k + 1])
            n = int(lines[k + 3])
            header = lines[k + 8].split()[2:]
            rows = np.array([[float(v) for v in lines[k + 9 + r].split()] for r in range(n)])
            rows = rows.reshape(n, len(header))
            order = np.argsort(rows[:, header.index("id")]) if "id" in header else slice(None)
            frames.append(Frame(step, {h: rows[order, c] for c, h in enumerate(header)}))
            k += 9 + n
        else:
            k += 1
    return frames


def quantity_columns(name: str) -> tuple[str, ...]:
    """The dump columns quantity ``name`` is read from: a vector's three, ``radius`` and
    ``mass`` by their names, a wear output from the add-on's fix (``f_attrition``)."""
    if name in VECTOR_COLUMNS:
        return VECTOR_COLUMNS[name]
    if name in ("radius", "mass"):
        return (name,)
    return (f"f_{name}",)


def dumped_column(frame: dict[str, NDArray[np.float64]], name: str) -> NDArray[np.float64]:
    """Quantity ``name`` (a CHECK_QUANTITIES name, ``x``, ``v``, ``omega``, ``radius`` or
    ``mass``) of one dump frame: an (n, 3) array for a vector, else (n,)."""
    if name in VECTOR_COLUMNS:
        return np.column_stack([frame[c] for c in VECTOR_COLUMNS[name]])
    return frame[quantity_columns(name)[0]]


def compared_quantities(settings: ContactSettings | None) -> tuple[str, ...]:
    """The quantities compared at every sample: the state, and with wear (``settings``,
    those the engine is told; None: the mechanics alone) the wear outputs they enable
    (refmodel.case.outputs.wear_outputs) and the mass and radius where attrition changes
    them."""
    state = tuple(VECTOR_COLUMNS)
    if settings is None:
        return state
    wear = wear_outputs(settings)
    changed = [name for name, setting in CHANGED_BY if settings.on(setting)]
    return (*state, *(q for q in SAMPLED_WEAR if q in wear), *changed)
