"""Ensembles: many independent small scenes (members) run as one vectorised run.

A member is a valid case of one or two particles (a sphere and its walls, or two
spheres). :func:`run_members` runs a list of them and gives, for each, what the same
case run alone gives (:func:`run_alone`): its final state and wear, and the outcome of
its first contact (refmodel.integrate.outcome), bit for bit.

How: the members' particles and walls are put side by side into one scene, every
array operation of the step then serving all of them. Only a member's own pairs and
walls are candidate contacts (refmodel.integrate.neighbors.member_pairs), so members never touch
each other wherever they are, and each member rebuilds its neighbours as it would
alone (the rebuild clears pair history). Every per-contact and per-particle operation
of the step is elementwise, and the per-particle sums add a particle's contacts in the
same order as alone, so each member sees the same numbers.

Members may differ in their particles, walls, materials and interactions: each
distinct set of materials and interactions gets atom types of its own, with the
tables LIGGGHTS' formulas give them (block by block). What the step shares must be
equal: members run together only when their simulation (time step, duration,
gravity, effects), contact model and settings, globals and compiled stages are the
same (:func:`ensemble_key`); members that differ there, a sweep of the time step for
one, run as separate ensembles, one per distinct key, in chunks of at most CHUNK
members (memory stays bounded however many members there are).

Units: SI throughout.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from refmodel.case.materials import build_tables
from refmodel.case.model import Case
from refmodel.case.pipeline import compile_pipeline
from refmodel.case.scene import Particles, Scene, build_scene
from refmodel.case.scene import Walls as SceneWalls
from refmodel.contact.properties import PropertyTables
from refmodel.integrate.contract import FixedStepMode
from refmodel.integrate.modes import STANDARD
from refmodel.integrate.outcome import ContactOutcome, FirstContactMeter, Walls, measure
from refmodel.integrate.results import Result, Samples
from refmodel.integrate.run_warnings import RunWarning, UnresolvedRun
from refmodel.integrate.runner import run_case
from refmodel.integrate.stepper import Members, Stepper

Array = NDArray[np.float64]
Index = NDArray[np.intp]

#: Members a vectorised run takes at most: bounds its memory (a few kB a member).
CHUNK = 512
#: Atom types a vectorised run takes at most: its pair tables are TYPES^2 large.
TYPES = 256


@dataclass(frozen=True)
class MemberResult:
    """One member's result: per-particle arrays, one row a particle in the case's
    order (positions m, velocities m/s, spins rad/s, radius m, mass kg, wear as volume
    fractions of the initial volume, species kg, heat J), and its first contact."""

    x: Array  # (n, 3)
    v: Array  # (n, 3)
    omega: Array  # (n, 3)
    radius: Array  # (n,)
    mass: Array  # (n,)
    attrition: Array  # (n,)
    erosive: Array  # (n,)
    abrasive: Array  # (n,)
    coating: Array  # (n,), coating left (coatingAttrition)
    species_mass: Array  # (n,), kg of the coatingSpeciesName species left
    heat: Array  # (n,), J, frictionalHeat
    #: the first contact's outcome; None if the member had no contact (``no_contact``)
    outcome: ContactOutcome | None
    no_contact: str | None = None
    #: what the member's run found about its numbers (refmodel.integrate.run_warnings)
    warnings: tuple[RunWarning, ...] = ()


#: the per-particle outputs a MemberResult holds beside x, v and omega, by their output
#: names (the field of each: refmodel.integrate.results.RESULT_ARRAYS where it differs)
MEMBER_ARRAYS = (
    "radius",
    "mass",
    "attrition",
    "attrition_erosive",
    "attrition_abrasive",
    "coating",
    "species_mass",
    "frictionalHeat",
)
#: the wear outputs of a MemberResult, read from a Result by these names
_WEAR = ("attrition", "erosive", "abrasive", "coating", "species_mass", "heat")


def _wear_of(result: Result) -> dict[str, Array]:
    """The per-particle wear outputs of ``result`` (each Result property builds its array
    anew: read them once)."""
    return {name: getattr(result, name) for name in _WEAR}


def _member_result(
    p: Particles,
    wear: dict[str, Array],
    part: slice,
    outcome: ContactOutcome | None,
    why: str | None,
    found: Sequence[RunWarning] = (),
) -> MemberResult:
    """A MemberResult of particles ``part`` of ``p``, with ``wear`` (:func:`_wear_of`)
    and the warnings ``found``."""
    return MemberResult(
        x=p.x[part].copy(),
        v=p.v[part].copy(),
        omega=p.omega[part].copy(),
        radius=p.radius[part].copy(),
        mass=p.mass[part].copy(),
        **{name: values[part].copy() for name, values in wear.items()},
        outcome=outcome,
        no_contact=why,
        warnings=tuple(found),
    )


def member_result(result: Result, outcome: ContactOutcome | None, why: str | None) -> MemberResult:
    """A MemberResult from a run of the member alone."""
    p = result.scene.particles
    return _member_result(p, _wear_of(result), slice(None), outcome, why, result.warnings)


def run_alone(case: Case, mode: FixedStepMode = STANDARD) -> MemberResult:
    """The member run by itself, the definition an ensemble run must equal."""
    result = run_case(case, mode=mode, trace=True)
    try:
        return member_result(result, measure(result), None)
    except ValueError as err:  # no contact in the run
        return member_result(result, None, str(err))


def ensemble_key(case: Case) -> str:
    """What members must share to run together: the simulation but its sampling, the
    contact model and settings, the globals and the compiled stages."""
    stages = compile_pipeline(case).effects
    sim = case.simulation.model_dump(mode="json", exclude={"output_every", "skin"})
    contact = case.contact.model_dump(mode="json")
    globals_ = case.globals.model_dump(mode="json")
    return json.dumps([sim, contact, globals_, stages], sort_keys=True)


def material_key(case: Case) -> str:
    """A member's materials and interactions: members with the same share atom types."""
    return json.dumps(
        case.model_dump(mode="json", include={"materials", "interactions"}), sort_keys=True
    )


def _combined_tables(sets: list[PropertyTables]) -> tuple[PropertyTables, Index]:
    """The tables of the distinct material sets side by side: set s's types are
    ``offset[s] ...``; entries across sets are never used (nan)."""
    sizes = [len(t.attrition_limit) for t in sets]
    offset = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.intp)
    n = int(sum(sizes))
    out: dict[str, object] = {}
    for name, first in vars(sets[0]).items():
        if isinstance(first, float):  # a global, equal in every member (ensemble_key)
            out[name] = first
        elif first.ndim == 1:
            out[name] = np.concatenate([getattr(t, name) for t in sets])
        else:
            table = np.full((n, n), np.nan)
            for t, o, size in zip(sets, offset, sizes, strict=True):
                table[o : o + size, o : o + size] = getattr(t, name)
            out[name] = table
    return PropertyTables(**out), offset  # type: ignore[arg-type]


@dataclass(frozen=True)
class Ensemble:
    """Members side by side in one scene (:func:`combine`)."""

    cases: tuple[Case, ...]
    scene: Scene
    members: Members
    walls: Walls  # for the meter

    @property
    def first(self) -> Index:
        """Each member's first particle."""
        return np.searchsorted(self.members.particle, np.arange(len(self.cases)))


def combine(cases: Sequence[Case], numbers: Sequence[int] | None = None) -> Ensemble:
    """One scene of ``cases``, which must share their :func:`ensemble_key`; ``numbers``
    name the members in messages (default 0, 1, ...)."""
    named = list(range(len(cases))) if numbers is None else list(numbers)
    key = ensemble_key(cases[0])
    material_sets: dict[str, int] = {}
    set_tables: list[PropertyTables] = []
    scenes, set_of = [], []
    for n, case in enumerate(cases):
        if len(case.bodies) not in (1, 2):
            raise ValueError(
                f"member {n} ({case.name}): an ensemble member has one or two particles, "
                f"not {len(case.bodies)}"
            )
        if n and ensemble_key(case) != key:
            raise ValueError(f"member {n} ({case.name}) cannot run with member 0 (ensemble_key)")
        mk = material_key(case)
        if mk not in material_sets:
            material_sets[mk] = len(set_tables)
            set_tables.append(build_tables(case))
        set_of.append(material_sets[mk])
        scenes.append(build_scene(case))
    tables, offset = _combined_tables(set_tables)
    shift = [offset[s] for s in set_of]
    ps = [s.particles for s in scenes]
    particles = Particles(
        **{
            name: np.concatenate([getattr(p, name) for p in ps])
            for name in vars(ps[0])
            if name != "type"
        },
        type=np.concatenate([p.type + o for p, o in zip(ps, shift, strict=True)]),
    )
    ws = [s.walls for s in scenes]
    walls = SceneWalls(
        axis=np.concatenate([w.axis for w in ws]),
        offset=np.concatenate([w.offset for w in ws]),
        type=np.concatenate([w.type + o for w, o in zip(ws, shift, strict=True)]),
        velocity=np.concatenate([w.velocity for w in ws]).reshape(-1, 3),
    )
    particle_member = np.repeat(np.arange(len(cases)), [p.n for p in ps]).astype(np.intp)
    first = np.searchsorted(particle_member, np.arange(len(cases)))

    def local_label(k: int) -> str:
        m = int(particle_member[k])
        return cases[m].label(k - int(first[m]))

    def label(k: int) -> str:
        m = int(particle_member[k])
        return f"member {named[m]} ({cases[m].name}): {local_label(k)}"

    def origin(k: int) -> tuple[str | int, ...]:
        m = int(particle_member[k])
        return cases[m].origin(k - int(first[m]))

    members = Members(
        particle=particle_member,
        wall=np.repeat(np.arange(len(cases)), [w.n for w in ws]).astype(np.intp),
        skin=np.array([c.skin for c in cases]),
        label=label,
        local_label=local_label,
        origin=origin,
    )
    scene = replace(scenes[0], particles=particles, walls=walls, tables=tables)
    return Ensemble(tuple(cases), scene, members, Walls(walls.axis, walls.offset, walls.velocity))


def run_ensemble(
    cases: Sequence[Case],
    mode: FixedStepMode = STANDARD,
    progress: Callable[[int], None] | None = None,
    numbers: Sequence[int] | None = None,
) -> list[MemberResult]:
    """Run members that share their :func:`ensemble_key` as one vectorised run
    (``numbers`` name them in messages, default 0, 1, ...);
    ``progress(step)`` is called every 100 steps. A member that cannot be physics
    refuses the run (refmodel.integrate.run_warnings.UnresolvedRun, naming the member,
    its ``member`` the member's number), as it would alone: its values are checked
    every 100 steps and at the end."""
    named = list(range(len(cases))) if numbers is None else list(numbers)
    try:
        return _run_ensemble(cases, mode, progress, named)
    except UnresolvedRun as err:
        if err.member is not None:
            err.member = named[err.member]
        raise


def _run_ensemble(
    cases: Sequence[Case],
    mode: FixedStepMode,
    progress: Callable[[int], None] | None,
    numbers: list[int],
) -> list[MemberResult]:
    ens = combine(cases, numbers)
    scene, p = ens.scene, ens.scene.particles
    pipe = compile_pipeline(cases[0])
    stepper = Stepper(scene, pipe, mode=mode, members=ens.members)
    meter = FirstContactMeter(
        ens.members.particle, ens.members.wall, ens.walls, scene.dt, scene.gravity
    )
    stepper.setup()
    stepper.check_finite()
    meter.observe(0, p.x, p.v, p.omega, p.radius)
    for step in range(1, scene.steps + 1):
        stepper.advance()
        meter.observe(step, p.x, p.v, p.omega, p.radius)
        if step % 100 == 0 or step == scene.steps:
            stepper.check_finite()
            if progress is not None and step % 100 == 0:
                progress(step)
    result = Result(
        scene=scene,
        pipeline=pipe,
        wear_state=stepper.wear,
        heating_state=stepper.heating,
        samples=Samples(),
        impacts=stepper.impacts.impacts(),
        diagnostics=None,
        neighbor_builds=0,
        elapsed_s=0.0,
    )
    wear = _wear_of(result)
    out = []
    for m, f in enumerate(ens.first):
        part = slice(int(f), int(f) + len(cases[m].bodies))
        try:
            outcome, why = (
                meter.outcome(
                    m, p.v, p.omega, wear["erosive"], wear["abrasive"], wear["attrition"]
                ),
                None,
            )
        except ValueError as err:
            outcome, why = None, str(err)
        out.append(_member_result(p, wear, part, outcome, why, stepper.warnings(m)))
    return out


def group_members(
    cases: Sequence[Case], key: Callable[[Case], str], most: int, most_sets: int
) -> list[list[int]]:
    """Member indices grouped by ``key``, in member order, in chunks of at most ``most``
    members and ``most_sets`` distinct material sets (:func:`material_key`)."""
    groups: dict[str, list[int]] = {}
    for n, case in enumerate(cases):
        groups.setdefault(key(case), []).append(n)
    chunks: list[list[int]] = []
    for indices in groups.values():
        chunk: list[int] = []
        sets: set[str] = set()
        for n in indices:
            kind = material_key(cases[n])
            if chunk and (len(chunk) >= most or (kind not in sets and len(sets) >= most_sets)):
                chunks.append(chunk)
                chunk, sets = [], set()
            chunk.append(n)
            sets.add(kind)
        chunks.append(chunk)
    return chunks


def run_members(
    cases: Sequence[Case],
    mode: FixedStepMode = STANDARD,
    progress: Callable[[int, int], None] | None = None,
    numbers: Sequence[int] | None = None,
) -> list[MemberResult]:
    """Run every member, vectorised (module docstring), in the order given;
    ``progress(done, total)`` counts members, a running chunk by its steps done.
    ``numbers`` name the members in a refusal (default their positions)."""
    named = list(range(len(cases))) if numbers is None else list(numbers)
    out: list[MemberResult | None] = [None] * len(cases)
    done, total = 0, len(cases)
    # a material set of a two-body member has at most two types
    for chunk in group_members(cases, ensemble_key, CHUNK, TYPES // 2):
        members = [cases[n] for n in chunk]
        steps = members[0].simulation.steps

        def tick(step: int, done: int = done, size: int = len(chunk), steps: int = steps) -> None:
            if progress is not None:
                progress(done + size * step // steps, total)

        ran = run_ensemble(members, mode, tick, [named[n] for n in chunk])
        for n, result in zip(chunk, ran, strict=True):
            out[n] = result
        done += len(chunk)
        if progress is not None:
            progress(done, total)
    assert all(r is not None for r in out)
    return [r for r in out if r is not None]
