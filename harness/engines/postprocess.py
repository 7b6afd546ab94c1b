"""Attrition for a code that has no attrition model: the reference's wear laws and
accounting fed with the per-contact records of a run (docs/harness.md, "Post-processed
wear").

A code that computes only the mechanics (LAMMPS: harness/engines/lammps/contacts.py) dumps, at
every step, one record per touching contact: the particles (or the particle and the
wall), the normal force it applied, and the normal and tangential relative velocities
its force saw. From them this module computes what ``tangential history/attrition``
would have: erosion (refmodel.wear.laws.erosion) at a contact's first step in contact,
abrasion (refmodel.wear.laws.abrasion) ``alpha_a |Fn| |vtr| dt`` every step in contact, the
limits (useVelocityLimit, useForceLimit), and the per-particle accounting of
refmodel.wear.accounting (the cap, attritionLimit, coating and its moisture gate, the
species, the erosive and abrasive parts), sampled as the reference samples its outputs.
Nothing of the laws is written here: every number comes from refmodel's functions, in
the order the reference's stepper calls them.

It lives in the harness, not in refmodel: it reads production codes' output (a record
file, LAMMPS' dumps), and refmodel never reads an engine's files.

It cannot post-process a case whose wear feeds back into the mechanics
(changeParticleMass, changeParticleSize: the code moved the particles without it), nor
heating_tangential_history (no counterpart: the power is LIGGGHTS' formula for its own
history update and cap): :func:`not_post_processable` says why.
"""

from __future__ import annotations

import csv
import math
import os
import tempfile
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from refmodel.case.model import Case
from refmodel.case.outputs import wear_outputs
from refmodel.case.pipeline import Pipeline, StageName, compile_pipeline
from refmodel.case.scene import Scene, build_scene
from refmodel.contact import kinematics
from refmodel.wear.accounting import Ledger, coating_left, species_left
from refmodel.wear.laws import abrasion, erosion

Array = NDArray[np.float64]
Index = NDArray[np.intp]

#: the name of a record file in a run folder
RECORD_FILE = "contacts.csv"
#: the columns of a record file (docs/harness.md): the step, the 1-based particle, its
#: partner particle (0 for a wall) or wall (0 for a pair), the normal force on i (N), the
#: normal relative velocity (m/s), the relative tangential velocity at the contact (m/s)
RECORD_COLUMNS = ("step", "i", "j", "wall", "fn", "vn", "vtx", "vty", "vtz")
INTEGER_COLUMNS = frozenset(("step", "i", "j", "wall"))
#: the settings whose wear would feed back into the mechanics: (stage, keyword)
FEEDBACK_STAGES: tuple[tuple[StageName, str], ...] = (
    ("mass_change", "changeParticleMass"),
    ("size_change", "changeParticleSize"),
)
#: what the post-processed wear is called in reports
# the words reports have always carried (report.json's post_processed): the module is
# harness.engines.postprocess now, the text is kept so that reports stay the same
NOTE = "wear post-processed from the contacts of every step (harness.postprocess)"


class RecordError(ValueError):
    """Malformed contact records: the message names the file and line (or the step),
    the column and what is wrong."""


class NotPostProcessable(ValueError):
    """A case whose wear the post-processor cannot compute (:func:`not_post_processable`)."""


@dataclass(frozen=True)
class ContactRecords:
    """The touching contacts of a run, one record a contact a step (R records), ordered
    by step. Indices are 0-based (a record file's are 1-based); a pair's ``wall`` and a
    wall contact's ``j`` are -1. ``fn`` (N) is the normal force on i along n, signed
    (positive pushes apart); ``vn`` (m/s) is (v_i - v_j).n, negative approaching; ``vt``
    (3, R) m/s the relative tangential velocity at the contact point; n points from j (or
    the wall) to i. Velocities are those the step's force saw (the half step)."""

    step: NDArray[np.int64]
    i: Index
    j: Index
    wall: Index
    fn: Array
    vn: Array
    vt: Array

    def __len__(self) -> int:
        return len(self.step)

    @classmethod
    def empty(cls) -> ContactRecords:
        none = np.zeros(0, dtype=np.intp)
        return cls(
            none.astype(np.int64), none, none, none, np.zeros(0), np.zeros(0), np.zeros((3, 0))
        )

    @classmethod
    def joined(cls, parts: list[ContactRecords]) -> ContactRecords:
        """``parts`` as one, ordered by step; within a step in the order of ``parts``."""
        if not parts:
            return cls.empty()
        whole = cls(
            np.concatenate([p.step for p in parts]),
            np.concatenate([p.i for p in parts]),
            np.concatenate([p.j for p in parts]),
            np.concatenate([p.wall for p in parts]),
            np.concatenate([p.fn for p in parts]),
            np.concatenate([p.vn for p in parts]),
            np.concatenate([p.vt for p in parts], axis=1),
        )
        return whole.take(np.argsort(whole.step, kind="stable"))

    def take(self, which: NDArray[np.intp] | NDArray[np.bool_]) -> ContactRecords:
        """The records ``which`` (indices or a mask), in that order."""
        return ContactRecords(
            self.step[which],
            self.i[which],
            self.j[which],
            self.wall[which],
            self.fn[which],
            self.vn[which],
            self.vt[:, which],
        )


def not_post_processable(case: Case) -> str | None:
    """Why the wear of ``case`` cannot be post-processed from a mechanics-only run (naming
    the setting), else None. Only the stages that run count (``simulation.effects``)."""
    model = case.contact.tangential_model
    if not model.wears:
        return f"contact.tangential {case.contact.tangential}: no wear to post-process"
    pipe = compile_pipeline(case)
    feedback = [keyword for stage, keyword in FEEDBACK_STAGES if pipe.active(stage)]
    if feedback:
        return (
            f"{' and '.join(feedback)} on: the wear feeds back into the mechanics (mass and "
            "size follow the attrition), which a run without it does not see"
        )
    if pipe.active("heating"):
        return (
            "heating_tangential_history on: no post-processed counterpart (the power is "
            "LIGGGHTS' formula for its own history update and Coulomb cap)"
        )
    return None


# -- checking and reading records ------------------------------------------------------


def check_records(
    records: ContactRecords, case: Case, source: str = "records", lines: Index | None = None
) -> None:
    """RecordError unless ``records`` are records of ``case``: steps 0..steps in order,
    particles and walls of the case, one partner each, finite values, each contact at
    most once a step. The message names ``source`` and the record: its file line (from
    ``lines``, one a record) or its step and contact."""
    n, n_walls, steps = len(case.bodies), len(case.walls), case.simulation.steps
    r = records
    if len(r) == 0:
        return

    def fault(k: int, what: str) -> RecordError:
        if lines is not None:
            return RecordError(f"{source} line {lines[k]}: {what}")
        partner = f"j {r.j[k] + 1}" if r.wall[k] < 0 else f"wall {r.wall[k] + 1}"
        return RecordError(f"{source}: step {r.step[k]}, i {r.i[k] + 1}, {partner}: {what}")

    def first(bad: Any) -> int | None:
        found = np.flatnonzero(bad)
        return int(found[0]) if len(found) else None

    if (k := first((r.step < 0) | (r.step > steps))) is not None:
        raise fault(k, f"step {r.step[k]} is not one of 0..{steps}")
    if (k := first(np.diff(r.step) < 0)) is not None:
        raise fault(k + 1, f"step {r.step[k + 1]} after step {r.step[k]}: not ordered by step")
    if (k := first((r.i < 0) | (r.i >= n))) is not None:
        raise fault(k, f"i {r.i[k] + 1} is not one of the bodies 1..{n}")
    pair = r.wall < 0
    if (k := first(pair == (r.j < 0))) is not None:
        raise fault(k, "one of j and wall names the partner, the other is 0")
    if (k := first(pair & ((r.j >= n) | (r.j == r.i)))) is not None:
        raise fault(k, f"j {r.j[k] + 1} is not one of the bodies 1..{n} other than i")
    if (k := first(~pair & (r.wall >= n_walls))) is not None:
        walls = f"one of the walls 1..{n_walls}" if n_walls else "a wall: the case has none"
        raise fault(k, f"wall {r.wall[k] + 1} is not {walls}")
    values = np.vstack((r.fn, r.vn, r.vt))
    if (k := first(~np.all(np.isfinite(values), axis=0))) is not None:
        c = int(np.flatnonzero(~np.isfinite(values[:, k]))[0])
        raise fault(k, f"column {RECORD_COLUMNS[4 + c]}: {values[c, k]} is not finite")
    code = _contact_code(r, n, n_walls)
    order = np.argsort(code, kind="stable")
    if (k := first(np.diff(code[order]) == 0)) is not None:
        again = int(order[k + 1])
        at = f" (first on line {lines[order[k]]})" if lines is not None else ""
        raise fault(again, f"the same contact again at step {r.step[again]}{at}")


def _contact_key(r: ContactRecords, n: int, n_walls: int) -> NDArray[np.int64]:
    """One integer a contact: a pair {i, j} whatever the order, or a particle and a wall."""
    lo, hi = np.minimum(r.i, r.j).astype(np.int64), np.maximum(r.i, r.j).astype(np.int64)
    wall_key = n * n + r.i.astype(np.int64) * max(n_walls, 1) + r.wall
    return np.where(r.wall < 0, lo * n + hi, wall_key)


def _contact_code(r: ContactRecords, n: int, n_walls: int) -> NDArray[np.int64]:
    """One integer a contact and step."""
    keys = n * n + n * max(n_walls, 1)
    return r.step.astype(np.int64) * keys + _contact_key(r, n, n_walls)


def read_records(path: str | Path, case: Case) -> ContactRecords:
    """The records of a record file (docs/harness.md: a header naming the columns
    RECORD_COLUMNS in any order, then one row a touching contact a step, rows ordered by
    step) as records of ``case``; RecordError naming the line and column of a fault."""
    path = Path(path)
    label = path.name
    try:
        handle = path.open(newline="", encoding="utf-8")
    except OSError as err:
        raise RecordError(f"{label}: cannot be read: {err.strerror}") from None
    with handle:
        rows = csv.reader(handle)
        header = [h.strip() for h in next(rows, [])]
        if not header:
            raise RecordError(f"{label} is empty: no header row")
        known = ", ".join(RECORD_COLUMNS)
        for name in header:
            if name not in RECORD_COLUMNS:
                raise RecordError(f"{label}: unknown column {name!r} (the columns: {known})")
            if header.count(name) > 1:
                raise RecordError(f"{label}: column {name!r} twice in the header")
        for name in RECORD_COLUMNS:
            if name not in header:
                raise RecordError(f"{label}: no column {name} (the columns: {known})")
        at = [header.index(name) for name in RECORD_COLUMNS]
        ints: list[list[int]] = []
        reals: list[list[float]] = []
        lines: list[int] = []
        for row in rows:
            line = rows.line_num
            if not row:
                continue
            if len(row) != len(header):
                raise RecordError(
                    f"{label} line {line}: {len(row)} fields, the header has {len(header)}"
                )
            where = f"{label} line {line}"
            ints.append([_integer(row[at[c]], where, RECORD_COLUMNS[c]) for c in range(4)])
            reals.append([_real(row[at[c]], where, RECORD_COLUMNS[c]) for c in range(4, 9)])
            lines.append(line)
    if not ints:
        return ContactRecords.empty()
    whole = np.array(ints, dtype=np.int64)
    real = np.array(reals, dtype=float)
    numbered = np.array(lines, dtype=np.intp)
    # 0 is "none" only for j and wall; below it nothing is (then neither partner reads -1)
    for c, name, least in ((1, "i", 1), (2, "j", 0), (3, "wall", 0)):
        bad = np.flatnonzero(whole[:, c] < least)
        if len(bad):
            k = int(bad[0])
            raise RecordError(
                f"{label} line {numbered[k]}: {name} {whole[k, c]} is not "
                + ("a body number (from 1)" if least else "0 (none) or a number from 1")
            )
    records = ContactRecords(
        step=whole[:, 0].copy(),
        i=(whole[:, 1] - 1).astype(np.intp),
        j=(whole[:, 2] - 1).astype(np.intp),
        wall=(whole[:, 3] - 1).astype(np.intp),
        fn=real[:, 0].copy(),
        vn=real[:, 1].copy(),
        vt=np.ascontiguousarray(real[:, 2:5].T),
    )
    check_records(records, case, label, numbered)
    return records


def _integer(text: str, where: str, column: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise RecordError(f"{where}, column {column}: {text!r} is not an integer") from None


def _real(text: str, where: str, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise RecordError(f"{where}, column {column}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise RecordError(f"{where}, column {column}: {text.strip()} is not finite")
    return value


def write_records(path: str | Path, records: ContactRecords) -> None:
    """``records`` as a record file at ``path`` (1-based numbers, values that read back to
    the same doubles), written to a temporary name and renamed."""
    r = records

    def rows() -> Iterator[str]:
        yield ",".join(RECORD_COLUMNS)
        numbers = (r.i + 1, r.j + 1, r.wall + 1)
        values = (r.fn, r.vn, *r.vt)  # Python floats: repr reads back to the same double
        columns = [a.tolist() for a in (r.step, *numbers, *values)]
        for step, *row in zip(*columns, strict=True):
            yield f"{step}," + ",".join(map(repr, row))

    _write_whole(Path(path), rows())


def _write_whole(path: Path, lines: Iterable[str]) -> None:
    """``lines`` as a text file at ``path``, written to a temporary name and renamed, so
    that a failure leaves no half-written file."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w", newline="", encoding="ascii") as out:
            for line in lines:
                out.write(line + "\n")
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


# -- the wear ------------------------------------------------------------------------------


@dataclass
class WearSamples:
    """The post-processed wear at the reference's sample steps: per sample, per particle
    (N,), attrition, attritionFlux (1/s) and the erosive and abrasive parts (volume
    fractions of the initial volume), as refmodel.integrate.results.Samples holds them; the
    outputs named as the reference names them (:meth:`outputs`)."""

    scene: Scene
    pipeline: Pipeline
    step: list[int] = field(default_factory=list)
    attrition: list[Array] = field(default_factory=list)
    flux: list[Array] = field(default_factory=list)
    erosive: list[Array] = field(default_factory=list)
    abrasive: list[Array] = field(default_factory=list)

    def outputs(self, k: int) -> dict[str, Array]:
        """Sample ``k``'s outputs by their names (``attrition``, ``attritionFlux``, and
        with their settings ``attrition_erosive``, ``attrition_abrasive``, ``coating``,
        ``surfaceLiquidContent``, ``species_mass``: R16), derived as the reference's
        outputs are (refmodel.integrate.results.Result)."""
        p, told = self.scene.particles, self.pipeline.staged_settings(self.scene.case).settings
        a = self.attrition[k]
        values = {
            "attrition": lambda: a,
            "attritionFlux": lambda: self.flux[k],
            "attrition_erosive": lambda: self.erosive[k],
            "attrition_abrasive": lambda: self.abrasive[k],
            "coating": lambda: coating_left(p.coating0, a),
            "surfaceLiquidContent": lambda: p.surface_liquid.copy(),
            "species_mass": lambda: species_left(p.species0, a, p.mass0),
        }
        # the heating outputs are not post-processed (not_post_processable)
        return {name: values[name]() for name in wear_outputs(told) if name in values}


def post_process(case: Case, records: ContactRecords) -> WearSamples:
    """The wear of ``case`` from the contact records of a run of its mechanics, sampled at
    the reference's sample steps (step 0, every output_every steps, the last step).
    NotPostProcessable if the case's wear cannot be (:func:`not_post_processable`);
    RecordError if the records are not the case's (:func:`check_records`)."""
    reason = not_post_processable(case)
    if reason is not None:
        raise NotPostProcessable(reason)
    check_records(records, case)
    scene, pipe = build_scene(case), compile_pipeline(case)
    ledger = Ledger(scene, pipe)
    index, values, step_of = _requests(scene, pipe, records.take(records.step >= 1))
    bounds = np.searchsorted(step_of, np.arange(scene.steps + 2))
    out = WearSamples(scene, pipe)
    _sample(out, ledger, 0)
    for s in range(1, scene.steps + 1):
        if ledger.wear is not None:  # the set-up evaluation (step 0) wears nothing: R9
            a, b = bounds[s], bounds[s + 1]
            ledger.settle(index[a:b], values[a:b])
        if s % scene.output_every == 0 or s == scene.steps:
            _sample(out, ledger, s)
    return out


def _sample(out: WearSamples, ledger: Ledger, step: int) -> None:
    """Sample the totals as refmodel.integrate.runner.record does."""
    w, n = ledger.wear, out.scene.particles.n

    def kept(values: Array | None) -> Array:
        return np.zeros(n) if values is None else values.copy()

    out.step.append(step)
    out.attrition.append(kept(None if w is None else w.attrition))
    out.flux.append(kept(None if w is None else w.flux))
    out.erosive.append(kept(None if w is None else w.erosive))
    out.abrasive.append(kept(None if w is None else w.abrasive))


def first_steps(records: ContactRecords, n: int, n_walls: int) -> NDArray[np.bool_]:
    """Whether each record is its contact's first step in contact (R1): the contact has
    no record at the step before. Records of step 0 (the set-up evaluation, which wears
    nothing: R9) must have been left out, so that every contact at step 1 is new."""
    code = _contact_code(records, n, n_walls)
    keys = n * n + n * max(n_walls, 1)
    present = np.sort(code)
    before = code - keys
    at = np.minimum(np.searchsorted(present, before), max(len(present) - 1, 0))
    return ~(present[at] == before) if len(present) else np.zeros(0, dtype=bool)


def _requests(
    scene: Scene, pipe: Pipeline, r: ContactRecords
) -> tuple[Index, Array, NDArray[np.int64]]:
    """Every step's wear requests as refmodel.integrate.stepper.Stepper makes them: flat indices
    ``row * N + particle`` (rows of refmodel.wear.accounting.Ledger), values and their steps,
    ordered by step and within a step as the stepper orders them (particle pairs, then
    walls; in each, erosion of i, of j, abrasion of i, of j), so that the per-particle
    sums add in the same order."""
    p, w, t, dt = scene.particles, scene.walls, scene.tables, scene.dt
    settings = scene.case.contact.settings
    n = p.n
    pair = r.wall < 0
    ti = p.type[r.i]
    tj = p.type[np.maximum(r.j, 0)]
    if w.n:
        tj = np.where(pair, tj, w.type[np.maximum(r.wall, 0)])
    # (the records they come from, their values, the particles and the Ledger row)
    parts: list[tuple[Index, Array, Index, int]] = []
    if pipe.active("erosion"):
        k = np.flatnonzero(first_steps(r, n, w.n))
        u = np.abs(r.vn[k])
        a_e = t.erosive_severity[ti[k], tj[k]]
        u0 = t.velocity_limit[ti[k], tj[k]] if settings.on("use_velocity_limit") else None
        i = r.i[k]
        parts.append((k, erosion(u, p.density[i], 2.0 * p.radius[i], a_e, u0), i, Ledger.EROSIVE))
        kp = pair[k]
        j = r.j[k][kp]
        u0j = None if u0 is None else u0[kp]
        xi_j = erosion(u[kp], p.density[j], 2.0 * p.radius[j], a_e[kp], u0j)
        parts.append((k[kp], xi_j, j, Ledger.EROSIVE))
    if pipe.active("abrasion"):
        ds = np.sqrt(kinematics.dot(r.vt, r.vt)) * dt
        fmin = t.force_limit[ti, tj] if settings.on("use_force_limit") else None
        xi = abrasion(r.fn, ds, t.abrasive_severity[ti, tj], fmin, out=np.empty(len(r)))
        every = np.arange(len(r), dtype=np.intp)
        parts.append((every, xi, r.i, Ledger.ABRASIVE))
        parts.append((every[pair], xi[pair], r.j[pair], Ledger.ABRASIVE))  # the same for j
    if not parts:
        return np.zeros(0, np.intp), np.zeros(0), np.zeros(0, np.int64)
    which = np.concatenate([rec for rec, _, _, _ in parts])
    part = np.concatenate([np.full(len(rec), k) for k, (rec, _, _, _) in enumerate(parts)])
    values = np.concatenate([v for _, v, _, _ in parts])
    index = np.concatenate([ix + row * n for _, _, ix, row in parts]).astype(np.intp)
    # by step, then pairs before walls, then the part, then the record's order
    order = np.lexsort((which, part, ~pair[which], r.step[which]))
    return index[order], values[order], r.step[which][order]


def write_samples(path: str | Path, wear: WearSamples) -> None:
    """``wear`` as CSV at ``path``: a header, then one row a particle a sample (``step``,
    the 1-based ``id``, then the outputs of :meth:`WearSamples.outputs`, values that read
    back to the same doubles: the wear columns of harness/engines/exec_engine.py's samples.csv),
    written to a temporary name and renamed."""
    names = list(wear.outputs(0))

    def rows() -> Iterator[str]:
        yield ",".join(["step", "id", *names])
        for k, step in enumerate(wear.step):
            values = wear.outputs(k)
            columns = [values[c].tolist() for c in names]
            for i in range(wear.scene.particles.n):
                yield f"{step},{i + 1}," + ",".join(repr(column[i]) for column in columns)

    _write_whole(Path(path), rows())
