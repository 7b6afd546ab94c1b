"""Ensembles in a production engine: many one- and two-body members in one process,
compared member by member with the reference's ensemble (refmodel.integrate.ensemble).

LIGGGHTS has no notion of members, so they are made apart in space: each member is
shifted onto a grid point far enough from the others that no two ever come within a
neighbour skin (:func:`spacing`), in the plane of its walls when it has walls. The
members of one process are one valid case (:func:`place`) that the engine's input
writer and runner take unchanged:

- atom types: each distinct set of materials and interactions gets types of its own,
  as in the reference; pairs of types of different sets never meet (their interaction
  is any valid one, the first set's first);
- walls: LIGGGHTS' walls act on every atom, so members run together only when their
  walls are the same (plane, offset, motion and material set): sphere-wall members share
  their walls; members with other walls run in a process of their own;
- the run dumps the set-up and the last step; each member's final state is read back
  and shifted home.

What differs from a member run alone, and why it stays within the single-case
tolerances (1e-9 of each quantity's scale): the shift makes positions round at the
grid's coordinates (about 1e-16 of the ensemble's size, a few cm to m) instead of the
member's; and LIGGGHTS rebuilds its neighbour list for all atoms at once, which clears
the shear history of pairs not touching then (a pair that parts and touches again
between two rebuilds of its own would see it; a one-impact member never does).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from harness.check.compare import SCALE_FLOORS, TINY_SCALE, mechanics_case, tolerance
from harness.engines.dumps import VECTOR_COLUMNS, dumped_column, quantity_columns
from harness.engines.process import EngineError, mpi_launcher
from harness.engines.protocol import ProductionEngine
from refmodel.case.fields import sphere_mass
from refmodel.case.files import parse_case
from refmodel.case.model import Case
from refmodel.integrate.ensemble import (
    MEMBER_ARRAYS,
    MemberResult,
    ensemble_key,
    group_members,
    material_key,
    run_members,
)
from refmodel.integrate.results import RESULT_ARRAYS
from refmodel.integrate.run_warnings import RunWarning
from refmodel.study.runs import advised_members

Array = NDArray[np.float64]

#: members one LIGGGHTS process takes at most
CHUNK = 2048
#: distinct material sets one process takes at most: the script writes T^2 numbers a
#: pair property
MATERIAL_SETS = 16


def _wall_key(case: Case) -> str:
    """The walls a member needs, with their material set (members sharing walls must
    agree on both)."""
    if not case.walls:
        return ""
    walls = [w.model_dump(mode="json") for w in case.walls]
    return json.dumps([walls, material_key(case)], sort_keys=True)


def reach(case: Case) -> float:
    """How far (m) any particle of ``case`` can get from where it starts over the run:
    the speed of all the member's kinetic energy (translational and rotational) given to
    its lightest particle, plus what gravity adds, times the duration."""
    t = case.simulation.duration
    g = math.sqrt(sum(c * c for c in case.simulation.gravity))
    energy, lightest = 0.0, math.inf
    for p in case.bodies:
        m = sphere_mass(p.diameter, p.density)
        v2 = sum(c * c for c in p.velocity)
        w2 = sum(c * c for c in p.omega)
        energy += 0.5 * m * v2 + 0.2 * m * p.radius**2 * w2
        lightest = min(lightest, m)
    speed = math.sqrt(2.0 * energy / lightest) + g * t
    return speed * t


def spacing(cases: Sequence[Case]) -> float:
    """Grid spacing (m) that keeps members apart by more than twice their skin."""
    extent = 0.0
    for c in cases:
        pos = np.array([p.position for p in c.bodies])
        size = float(np.max(np.ptp(pos, axis=0))) if len(pos) > 1 else 0.0
        biggest = max(p.diameter for p in c.bodies)
        extent = max(extent, size + biggest + 2.0 * reach(c) + 2.0 * c.skin)
    return 2.0 * extent


@dataclass(frozen=True)
class Placement:
    """Members as one case: ``offsets`` (M, 3) m, each member's shift; ``first`` and
    ``count``: its atoms (0-based, in the case's order)."""

    case: Case
    offsets: Array
    first: NDArray[np.intp]
    count: NDArray[np.intp]


def _grid(n: int, axes: tuple[int, ...], step: float) -> Array:
    """``n`` grid points (n, 3) m along ``axes``, ``step`` apart, near the origin."""
    side = math.ceil(n ** (1.0 / len(axes)) - 1e-9)
    points = np.zeros((n, 3))
    for k in range(n):
        rest = k
        for a in axes:
            points[k, a] = (rest % side) * step
            rest //= side
    return points


def still_axes(cases: Sequence[Case]) -> list[int]:
    """The coordinate axes along which no member can move: no velocity, gravity or wall
    motion along it, every particle of a member at the same coordinate on it, spins
    about it only, and no wall across it. Members shifted along such an axis keep the
    bits of their motion: the coordinate is the same for all their particles, so every
    difference along it is exactly zero, and the other coordinates are untouched."""
    out = []
    for a in range(3):
        others = [b for b in range(3) if b != a]

        def still(c: Case, a: int = a, others: list[int] = others) -> bool:
            bodies = c.bodies
            return (
                c.simulation.gravity[a] == 0.0
                and len({p.position[a] for p in bodies}) == 1
                and all(p.velocity[a] == 0.0 for p in bodies)
                and all(p.omega[b] == 0.0 for p in bodies for b in others)
                and all(w.axis != a and w.velocity[a] == 0.0 for w in c.walls)
            )

        if all(still(c) for c in cases):
            out.append(a)
    return out


def place(cases: Sequence[Case], name: str = "ensemble", offsets: Array | None = None) -> Placement:
    """One case of ``cases`` placed apart (or shifted by the ``offsets`` (M, 3) m
    given); they must share their ensemble_key and their walls (:func:`groups`).
    Members go in a row along an axis they do not move along, where there is one
    (:func:`still_axes`: their motion keeps its bits), else on a grid in the plane of
    their walls (or in space)."""
    first_case = cases[0]
    key = ensemble_key(first_case)
    if any(ensemble_key(c) != key or _wall_key(c) != _wall_key(first_case) for c in cases):
        raise ValueError("the members of one LIGGGHTS ensemble share their simulation and walls")
    wall_axes = {w.axis for w in first_case.walls}
    still = still_axes(cases)
    axes = tuple(still[:1]) or tuple(a for a in range(3) if a not in wall_axes) or (0,)
    if offsets is None:
        offsets = _grid(len(cases), axes, spacing(cases))
    data = first_case.model_dump(by_alias=True, exclude_unset=True, mode="json")
    for table in ("particles", "particle_blocks", "expect", "check", "materials", "interactions"):
        data.pop(table, None)
    materials: dict[str, Any] = {}
    interactions: dict[str, Any] = {}
    set_base: dict[str, int] = {}
    particles: list[dict[str, Any]] = []
    for m, case in enumerate(cases):
        mk = material_key(case)
        if mk not in set_base:
            base = set_base[mk] = len(materials)
            for t, mat in case.materials.items():
                materials[str(base + int(t))] = mat.model_dump(by_alias=True, exclude_unset=True)
            for pair, inter in case.interactions.items():
                i, j = (int(s) for s in pair.split("-"))
                interactions[f"{base + i}-{base + j}"] = inter.model_dump(
                    by_alias=True, exclude_unset=True
                )
        base = set_base[mk]
        for p in case.bodies:
            d = p.model_dump(by_alias=True, exclude_unset=True, mode="json")
            d.pop("id", None)
            d["type"] = base + p.type
            d["position"] = [float(x + o) for x, o in zip(p.position, offsets[m], strict=True)]
            particles.append(d)
    # pairs of types of different sets never meet: any valid interaction serves
    filler = next(iter(interactions.values()))
    n_types = len(materials)
    for i in range(1, n_types + 1):
        for j in range(i, n_types + 1):
            interactions.setdefault(f"{i}-{j}", filler)
    data.update(materials=materials, interactions=interactions, particles=particles)
    # the comparison needs the last step only: dumped with the set-up, nothing between
    data.setdefault("simulation", {})["output_every"] = first_case.simulation.steps
    if first_case.walls:
        data["walls"] = [
            {**w.model_dump(by_alias=True, exclude_unset=True, mode="json"), "type": w.type}
            for w in first_case.walls
        ]  # the first set's types: every member shares them (_wall_key)
    counts = np.array([len(c.bodies) for c in cases], dtype=np.intp)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.intp)
    return Placement(parse_case(data, name), offsets, first, counts)


def groups(cases: Sequence[Case]) -> list[list[int]]:
    """Member indices in groups one LIGGGHTS process can run (:func:`place`)."""

    def key(case: Case) -> str:
        return json.dumps([ensemble_key(case), _wall_key(case)])

    return group_members(cases, key, CHUNK, MATERIAL_SETS)


#: per-particle quantities compared at the last step (read from the dump by
#: harness.engines.dumps.dumped_column): the state and what a member's result holds
FINAL_QUANTITIES = ("x", "v", "omega", *MEMBER_ARRAYS)


@dataclass
class MemberCheck:
    """One member compared: per quantity (relative error to its scale, tolerance), what
    the engine gave at the last step (dump columns, positions shifted home), and the
    warnings of the reference's run of it (the advisor's and the run's:
    refmodel.study.runs.advised_members)."""

    member: int
    errors: dict[str, tuple[float, float]] = field(default_factory=dict)
    values: dict[str, Array] = field(default_factory=dict, repr=False)
    warnings: tuple[RunWarning, ...] = ()

    @property
    def passed(self) -> bool:
        return all(err <= tol for err, tol in self.errors.values())

    @property
    def worst(self) -> float:
        """The largest error as a fraction of its tolerance."""
        return self.worst_quantity[0]

    @property
    def worst_quantity(self) -> tuple[float, str]:
        """The largest error as a fraction of its tolerance, and its quantity ("" when
        nothing was compared); an error of 0 at a tolerance of 0 is no error."""
        ratios = {
            q: e / t if t > 0 else (0.0 if e == 0 else math.inf)
            for q, (e, t) in self.errors.items()
        }
        name = max(ratios, key=lambda q: ratios[q]) if ratios else ""
        return ratios.get(name, 0.0), name


@dataclass
class EnsembleCheck:
    """A whole ensemble compared, member by member."""

    engine: str
    members: list[MemberCheck]
    processes: int
    #: wall time (s) of the engine's runs
    engine_s: float
    reference_s: float
    mechanics_only: str | None = None
    error: str | None = None
    #: the reference's results, member by member (of the mechanics if mechanics_only)
    reference: list[MemberResult] = field(default_factory=list, repr=False)

    @property
    def passed(self) -> bool:
        return self.error is None and all(m.passed for m in self.members)


def _compare(
    case: Case, ours: MemberResult, columns: dict[str, Array]
) -> dict[str, tuple[float, float]]:
    """Relative error and tolerance of each quantity the dump has, at the last step; the
    scale of a quantity is its largest magnitude at the start or the end (and a floor)."""
    errors = {}
    start = {
        "x": np.array([p.position for p in case.bodies]),
        "v": np.array([p.velocity for p in case.bodies]),
        "omega": np.array([p.omega for p in case.bodies]),
    }
    for quantity in FINAL_QUANTITIES:
        if quantity not in VECTOR_COLUMNS and quantity_columns(quantity)[0] not in columns:
            continue
        lig = dumped_column(columns, quantity)
        ref = np.asarray(getattr(ours, RESULT_ARRAYS.get(quantity, quantity)))
        peak = max(float(np.max(np.abs(ref))), float(np.max(np.abs(start.get(quantity, 0.0)))))
        scale = max(peak, SCALE_FLOORS.get(quantity, TINY_SCALE))
        err = float(np.max(np.abs(ref - lig))) / scale
        errors[quantity] = (err if err == err else math.inf, tolerance(case, quantity))
    return errors


def check_ensemble(
    cases: Sequence[Case],
    engine: ProductionEngine,
    binary: str,
    workroot: Path,
    np_ranks: int = 1,
    timeout_s: float = 600.0,
    progress: Callable[[int, int], None] | None = None,
) -> EnsembleCheck:
    """Run ``cases`` as ensembles (one process a group) in the production ``engine``
    (LIGGGHTS, the add-on, LAMMPS) and as reference ensembles, each member in the
    engine's dialect; compare every member at its last step. ``progress(done, total)``
    counts members."""
    reasons = {engine.mechanics_only_reason(c) for c in cases}
    mechanics_only = next((r for r in reasons if r is not None), None)
    run = list(cases)
    if mechanics_only is not None:
        run = [mechanics_case(c) for c in cases]
    for c in run:
        why = engine.not_runnable(c)
        if why is not None:
            return EnsembleCheck(engine.name, [], 0, 0.0, 0.0, mechanics_only, f"{c.name}: {why}")
    started = time.perf_counter()
    references = [engine.reference_case(c) for c in run]
    # with the advisor's warnings, as a single case's reference run has them
    ours = advised_members(references, run_members(references))
    reference_s = time.perf_counter() - started
    checks: list[MemberCheck | None] = [None] * len(run)
    launcher = mpi_launcher(np_ranks)
    engine_s, done = 0.0, 0
    parts: list[tuple[list[int], Placement]] = []
    for indices in groups(run):
        placed = place([run[n] for n in indices], f"ensemble_{len(parts)}")
        if len(indices) > 1 and engine.not_runnable(placed.case) is not None:
            # members the engine runs one by one but not together (LAMMPS' Hooke takes
            # one stiffness a pair of types): a process each
            parts += [
                ([n], place([run[n]], f"ensemble_{len(parts) + k}")) for k, n in enumerate(indices)
            ]
        else:
            parts.append((indices, placed))
    for g, (indices, placed) in enumerate(parts):
        steps = placed.case.simulation.steps
        try:
            out = engine.run(binary, placed.case, workroot / f"ensemble_{g}", timeout_s, launcher)
            frame = out.frames()[-1]
            problem = None if frame.step == steps else f"the dump ends at step {frame.step}"
        except (EngineError, OSError, ValueError, IndexError) as err:
            problem = str(err).splitlines()[0]
        if problem is not None:
            return EnsembleCheck(
                engine.name,
                [],
                len(parts),
                engine_s,
                reference_s,
                mechanics_only,
                f"group {g}: {problem}",
            )
        engine_s += out.wall_s
        for k, n in enumerate(indices):
            rows = slice(int(placed.first[k]), int(placed.first[k] + placed.count[k]))
            columns = {name: values[rows] for name, values in frame.columns.items()}
            for axis, name in enumerate(VECTOR_COLUMNS["x"]):
                columns[name] = columns[name] - placed.offsets[k, axis]
            checks[n] = MemberCheck(
                n, _compare(run[n], ours[n], columns), columns, ours[n].warnings
            )
        done += len(indices)
        if progress is not None:
            progress(done, len(run))
    return EnsembleCheck(
        engine.name,
        [c for c in checks if c is not None],
        len(parts),
        engine_s,
        reference_s,
        mechanics_only,
        reference=ours,
    )
