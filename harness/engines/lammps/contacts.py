"""LAMMPS' contacts of every step as the post-processor's records (harness.engines.postprocess).

LAMMPS has no attrition model; its wear is post-processed. What a record needs is what
the step's force saw (docs/model.md, "Wear in the lammps dialect"), and LAMMPS dumps
the end of the step: ``LammpsOptions(contacts=True)`` adds a binary ``dump custom`` of
every atom at every step (:data:`ATOM_COLUMNS`, with each wall fix's contact flag and
the force it applied along its axis, :func:`contact_columns`), and from it:

- the half-step velocities: fix nve/sphere's second half kick undone in its own
  arithmetic, v - (dtf/m) f and w - (dtf/0.4/(r r m)) T with dtf = dt/2
  (fix_nve_sphere.cpp:117-135), to the last bit or one rounding of it;
- the touching pairs, by pair_granular's own test ``rsq < radsum*radsum`` on the
  positions (which the force saw: x moves before the force), candidates from the
  reference's neighbour search (every pair for a few bodies);
- a pair's normal force recomputed with the lammps dialect's normal law from those
  positions and half-step velocities (exact to a rounding of the velocities): LAMMPS
  writes no pair force of the step (``compute pair/local`` evaluates ``single()`` at
  output time with the end-of-step velocities, and the per-atom force sums all the
  contacts and gravity);
- a wall contact's normal force as fix wall/gran applied it (its ``contacts`` array,
  fix_wall_gran.cpp:1498-1501: on a plane wall the tangential force has no component
  along the axis, so the axial force is Fn times the normal's sign, exactly); the
  touching atoms are those the fix flagged (``rsq <= rad*rad``);
- vn and the slip vtr = vt - (R_i w_i + R_j w_j) x n in the lammps dialect's kinematics
  (refmodel.contact.kinematics, ``slip_arm = radius``), the wall's shear velocity in
  the relative velocity.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from harness.engines.postprocess import ContactRecords, check_records
from harness.engines.protocol import in_dialect
from refmodel.case.model import Case
from refmodel.case.outputs import STATE_COLUMNS
from refmodel.case.scene import Scene, build_scene
from refmodel.contact import kinematics
from refmodel.contact.dialect import LAMMPS_NAME
from refmodel.contact.kinematics import INERTIA, ParticleColumns
from refmodel.integrate.neighbors import NeighborList, all_pairs
from refmodel.integrate.stepper import ALL_PAIRS_MAX

Array = NDArray[np.float64]
Index = NDArray[np.intp]

#: the per-atom columns of the contacts dump, before the wall fixes'
ATOM_COLUMNS = ("id", *STATE_COLUMNS[:9], "fx", "fy", "fz", "tqx", "tqy", "tqz", "radius", "mass")
assert STATE_COLUMNS[:9] == ("x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz")
_X, _V, _W, _F, _T, _R, _M = 1, 4, 7, 10, 13, 16, 17
#: the binary dump's marker of its format (dump_custom.cpp format_magic_string_binary)
MAGIC = b"DUMPCUSTOM"
REVISION = 2


class ContactDumpError(ValueError):
    """A contacts dump that is not what the writer asked LAMMPS for."""


def contact_columns(case: Case, fixes: list[tuple[str, int, int]]) -> tuple[str, ...]:
    """The columns of the contacts dump of ``case`` with the wall fixes ``fixes`` (fix ID,
    wall number from 1, particle type; harness.engines.lammps.script.wall_fixes): the atoms', then
    each fix's contact flag (``f_ID[1]``) and the force it applied along its wall's axis
    (``f_ID[2+axis]``)."""
    columns = list(ATOM_COLUMNS)
    for fix_id, k, _ in fixes:
        axis = case.walls[k - 1].axis
        columns += [f"f_{fix_id}[1]", f"f_{fix_id}[{2 + axis}]"]
    return tuple(columns)


@dataclass
class BinaryDump:
    """The frames of a binary ``dump custom``: ``step`` (S,), ``columns`` (their names)
    and ``data`` (S, N, F), atoms sorted by id."""

    step: NDArray[np.int64]
    columns: tuple[str, ...]
    data: Array


def read_binary_dump(path: str | Path) -> BinaryDump:
    """A binary ``dump custom`` of LAMMPS 20220106 (dump_custom.cpp ``header_binary``,
    ``write_binary``: per frame a header, then per rank its rows as doubles), every frame
    with the same atoms and columns; ContactDumpError naming what is wrong."""
    path = Path(path)
    label = path.name
    if path.stat().st_size == 0:
        raise ContactDumpError(f"{label} is empty")
    # mapped, not read: the frames are copied out once (as a plain array: cheaper slices)
    raw = np.asarray(np.memmap(path, dtype=np.uint8, mode="r"))
    at = 0
    steps: list[int] = []
    #: per frame, where its values are: (byte offset, count) of each rank's chunk
    spans: list[list[tuple[int, int]]] = []
    shape: tuple[int, int] | None = None
    columns = ""

    def take(dtype: str, count: int = 1) -> NDArray:
        nonlocal at
        size = np.dtype(dtype).itemsize * count
        if at + size > len(raw):
            raise ContactDumpError(f"{label}: ends inside frame {len(steps) + 1}")
        out = raw[at : at + size].view(dtype)
        at += size
        return out

    while at < len(raw):
        marker = int(take("<i8")[0])
        if marker != -len(MAGIC) or take("u1", len(MAGIC)).tobytes() != MAGIC:
            raise ContactDumpError(f"{label}: frame {len(steps) + 1} is no binary dump custom")
        endian, revision = (int(v) for v in take("<i4", 2))
        if endian != 1 or revision != REVISION:
            raise ContactDumpError(
                f"{label}: endian {endian}, revision {revision}: not LAMMPS 20220106's "
                f"format (1, {REVISION})"
            )
        step, n = (int(v) for v in take("<i8", 2))
        triclinic = int(take("<i4")[0])
        take("<i4", 6)  # boundary flags
        take("<f8", 9 if triclinic else 6)  # box
        nfield = int(take("<i4")[0])
        take("u1", int(take("<i4")[0]))  # unit style (with dump_modify units)
        if take("u1")[0]:  # the time (with dump_modify time)
            take("<f8")
        names = take("u1", int(take("<i4")[0])).tobytes().decode("ascii")
        if shape is None:
            shape, columns = (n, nfield), names
        elif names != columns or (n, nfield) != shape:
            raise ContactDumpError(f"{label}: the atoms or the columns change at step {step}")
        chunks = []
        for _ in range(int(take("<i4")[0])):
            count = int(take("<i4")[0])
            chunks.append((at, count))
            take("<f8", count)
        if sum(c for _, c in chunks) != n * nfield:
            raise ContactDumpError(f"{label}: step {step} has not {n} x {nfield} values")
        steps.append(step)
        spans.append(chunks)
    assert shape is not None
    data = np.empty((len(steps), shape[0] * shape[1]))
    for row, chunks in zip(data, spans, strict=True):
        filled = 0
        for offset, count in chunks:
            row[filled : filled + count] = raw[offset : offset + 8 * count].view("<f8")
            filled += count
    step_array = np.array(steps, dtype=np.int64)
    return BinaryDump(step_array, tuple(columns.split()), data.reshape(len(steps), *shape))


def contact_records(
    case: Case, path: str | Path, fixes: list[tuple[str, int, int]]
) -> ContactRecords:
    """The records of every touching contact at steps 1..steps of LAMMPS' run of ``case``
    from its contacts dump at ``path`` (the wall fixes ``fixes``, as the script has them):
    pairs, then wall contacts, each step. ContactDumpError if the dump is not that run's."""
    dump = read_binary_dump(path)
    expected = contact_columns(case, fixes)
    label = Path(path).name
    if dump.columns != expected:
        raise ContactDumpError(
            f"{label}: columns {' '.join(dump.columns)}, not {' '.join(expected)}"
        )
    steps = case.simulation.steps
    if not np.array_equal(dump.step, np.arange(steps + 1)):
        raise ContactDumpError(f"{label}: steps {_span(dump.step)}, not every step 0..{steps}")
    ids = np.asarray(case.body_ids, dtype=np.float64)
    n = len(ids)
    d = dump.data[1:]  # the set-up evaluation (step 0) wears nothing
    by_id = np.sort(ids)
    if d.shape[1] != n or not np.array_equal(d[:, :, 0], np.broadcast_to(by_id, d.shape[:2])):
        raise ContactDumpError(f"{label}: not the case's {n} atom ids, sorted by id, at every step")
    # sorted by id, as dumped, to body order (the case's, the scene's): pairs by id
    d = d[:, np.searchsorted(by_id, ids)]
    lammps = in_dialect(case, LAMMPS_NAME)  # LAMMPS' kinematics and law
    scene = build_scene(lammps)
    state = _half_step(scene, d)
    records = ContactRecords.joined(
        [_pairs(scene, lammps, d, state), _walls(scene, lammps, d, state, fixes)]
    )
    check_records(records, case, label)
    return records


def _span(step: NDArray[np.int64]) -> str:
    return f"{step[0]}..{step[-1]} ({len(step)})" if len(step) else "none"


def _half_step(scene: Scene, d: Array) -> ParticleColumns:
    """Every step's state as the force saw it, the (S, N) states flattened to S N
    columns (k = s N + i): the positions as dumped, v and omega before the second half
    kick, as fix nve/sphere computes it (dtfm = dtf / rmass, dtirotate = dtfrotate /
    (radius radius rmass), dtfrotate = dtf / inertia), undone."""
    dtf = 0.5 * scene.dt
    r, m = d[:, :, _R], d[:, :, _M]
    dtfm = (dtf / m)[:, :, None]
    dtirotate = ((dtf / INERTIA) / (r * r * m))[:, :, None]
    v = d[:, :, _V : _V + 3] - dtfm * d[:, :, _F : _F + 3]
    w = d[:, :, _W : _W + 3] - dtirotate * d[:, :, _T : _T + 3]
    x = d[:, :, _X : _X + 3]
    flat = len(d) * d.shape[1]
    return ParticleColumns.of(
        x.reshape(flat, 3), v.reshape(flat, 3), w.reshape(flat, 3), r.ravel(), m.ravel()
    )


def _pair_blocks(scene: Scene, d: Array) -> list[tuple[int, int, Index, Index]]:
    """(first step row, end row, i, j): the candidate pairs of each block of steps. A few
    bodies: every pair throughout; else the reference's neighbour list on LAMMPS'
    positions, rebuilt when a particle moved more than half the skin (so a pair that
    touches anywhere in a block is among its candidates)."""
    n, rows = d.shape[1], len(d)
    if n <= ALL_PAIRS_MAX:
        every = all_pairs(n)
        return [(0, rows, every.i, every.j)]
    p, w = scene.particles, scene.walls
    neighbors = NeighborList(scene.skin)
    starts: list[int] = []
    found: list[tuple[Index, Index]] = []
    for s in range(rows):
        x = d[s, :, _X : _X + 3]
        if neighbors.needs_rebuild(x):
            pairs, _ = neighbors.build(x, p.radius, w.axis, w.offset)
            starts.append(s)
            found.append((pairs.i, pairs.j))
    ends = [*starts[1:], rows]
    return [(a, b, i, j) for a, b, (i, j) in zip(starts, ends, found, strict=True)]


def _pairs(scene: Scene, case: Case, d: Array, state: ParticleColumns) -> ContactRecords:
    """The touching pairs of every step: pair_granular's touch test, the lammps dialect's
    kinematics and normal force at the half step."""
    mech, t, p = case.contact.mechanics, scene.tables, scene.particles
    n = d.shape[1]
    parts = []
    for first, end, ci, cj in _pair_blocks(scene, d):
        base = (np.arange(first, end, dtype=np.intp) * n)[:, None]
        pi, pj = (base + ci).ravel(), (base + cj).ravel()
        delta = state.x.take(pi, axis=1) - state.x.take(pj, axis=1)
        rsq = kinematics.dot(delta, delta)
        radsum = state.radius[pi] + state.radius[pj]
        touch = np.flatnonzero(kinematics.pair_touching(rsq, radsum))
        if not len(touch):
            continue
        pi, pj = pi[touch], pj[touch]
        kin = mech.geometry.pair(
            np.stack((pi, pj)), delta[:, touch], rsq[touch], state.vw, state.rm
        )
        i, j = pi % n, pj % n
        constants = mech.normal.constants(t, p.type[i], p.type[j])
        fn = mech.normal.force_from(constants, t, kin.deltan, kin.vn, kin.reff, kin.meff).fn
        step = (pi // n + 1).astype(np.int64)
        parts.append(ContactRecords(step, i, j, np.full(len(i), -1, np.intp), fn, kin.vn, kin.vtr))
    return ContactRecords.joined(parts)


def _walls(
    scene: Scene, case: Case, d: Array, state: ParticleColumns, fixes: list[tuple[str, int, int]]
) -> ContactRecords:
    """The atoms each wall fix flagged in contact, every step: the normal force it applied
    (its axial force times the normal's sign), the lammps dialect's kinematics at the
    half step with the wall's velocity. Ordered by step, particle and wall, as the
    reference's wall candidates."""
    geometry, w, n = case.contact.mechanics.geometry, scene.walls, d.shape[1]
    parts = []
    for c, (_, k, _) in enumerate(fixes):
        flag, force = d[:, :, len(ATOM_COLUMNS) + 2 * c], d[:, :, len(ATOM_COLUMNS) + 2 * c + 1]
        flat = np.flatnonzero(flag.ravel() != 0.0)
        if not len(flat):
            continue
        wall = k - 1
        axis = np.full(len(flat), w.axis[wall], dtype=np.intp)
        offset = np.full(len(flat), w.offset[wall])
        velocity = np.repeat(w.velocity[wall][:, None], len(flat), axis=1)
        kin = geometry.wall_contacts(flat.astype(np.intp), axis, offset, velocity, state)
        fn = force.ravel()[flat] * kin.en[w.axis[wall]]  # n is +-1 along the axis
        step = (flat // n + 1).astype(np.int64)
        walls = np.full(len(flat), wall, dtype=np.intp)
        i, none = (flat % n).astype(np.intp), np.full(len(flat), -1, np.intp)
        parts.append(ContactRecords(step, i, none, walls, fn, kin.vn, kin.vtr))
    if not parts:
        return ContactRecords.empty()
    joined = ContactRecords.joined(parts)
    return joined.take(np.lexsort((joined.wall, joined.i, joined.step)))
