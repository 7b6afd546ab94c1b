"""Velocity Verlet in the order of LIGGGHTS 3.8 (``fix nve/sphere``), with the
contact forces and the wear of the active stages.

One run:

- set-up: forces at t = 0 without updating contact history or wear
  (LIGGGHTS' ``update->setupflag`` makes ``shearupdate`` 0);
- each step: ``v += dt/2 f/m``, ``x += dt v``, ``w += dt/2 T/(0.4 m r^2)``;
  forces (pairs, then walls, then gravity), updating history and wear;
  ``v += dt/2 f/m``, ``w += dt/2 T/(0.4 m r^2)``; then, at the end of the step, the
  particles' size and mass follow their attrition when those stages are on.

Candidate contacts come from :mod:`refmodel.neighbors`: every pair for a few
bodies, else a neighbour list with a skin, checked after the position update as
LIGGGHTS does. Every per-contact quantity is a NumPy array over the touching
contacts; per-particle sums are ``np.bincount``.

The contact laws are the case's sub-models (refmodel.contact.registry): the stepper
asks them which history slots and coefficients they need. The fixed-step integration
modes of refmodel.modes (``standard``, LIGGGHTS' step, and ``synchronised``) differ in
the velocity that moves the tangential spring; the stepper asks its mode for it.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from . import modes
from .accounting import HeatingState, WearState, follow_attrition
from .case import Case
from .contact import kinematics
from .contact.base import NormalForce, TangentialForce
from .contact.kinematics import Kinematics, ParticleColumns
from .modes import FixedStepMode
from .neighbors import (
    Candidates,
    MemberRebuilds,
    NeighborList,
    all_pairs,
    all_walls,
    member_pairs,
    member_walls,
)
from .pipeline import Pipeline, compile_pipeline
from .resolution import ResolutionCheck
from .scene import Scene, build_scene
from .wear import abrasion, erosion

Array = NDArray[np.float64]
Index = NDArray[np.intp]
INERTIA = 0.4  # moment of inertia of a solid sphere, in units of m r^2
#: Scenes with at most this many particles test every pair instead of a neighbour list.
ALL_PAIRS_MAX = 16
#: Contacts per chunk of the per-contact stages: small enough to stay in cache.
CHUNK = 65536
#: The wear's history slot: whether a contact has eroded (R1). It is cleared as soon as
#: the contact is not touching; the tangential model's own slots are cleared at once for
#: a wall contact but for a particle pair only at the next neighbour rebuild, as
#: LIGGGHTS 3.8 does (docs/model.md, "Contact history").
ERODED = "eroded"


@dataclass
class Impact:
    """One erosion event: a contact's first step in contact."""

    step: int
    i: int
    j: int  # partner particle, -1 for a wall
    wall: int  # wall index, -1 for a particle pair
    u: float  # m/s, normal relative speed the model saw
    xi_i: float  # erosive fraction requested for particle i
    xi_j: float  # and for j (0 for a wall)


@dataclass
class Impacts:
    """All erosion events of a run, as arrays (one entry an impact)."""

    step: NDArray[np.int64]
    i: Index
    j: Index
    wall: Index
    u: Array
    xi_i: Array
    xi_j: Array

    def __len__(self) -> int:
        return len(self.step)

    def __getitem__(self, k: int) -> Impact:
        return Impact(
            int(self.step[k]),
            int(self.i[k]),
            int(self.j[k]),
            int(self.wall[k]),
            float(self.u[k]),
            float(self.xi_i[k]),
            float(self.xi_j[k]),
        )

    def __iter__(self) -> Iterator[Impact]:
        return (self[k] for k in range(len(self)))


class ImpactLog:
    """Collects impacts step by step without a Python loop over contacts."""

    FIELDS = ("step", "i", "j", "wall", "u", "xi_i", "xi_j")

    def __init__(self) -> None:
        self.parts: list[tuple[NDArray, ...]] = []

    def add(
        self, step: int, i: Index, j: Index, wall: Index, u: Array, xi_i: Array, xi_j: Array
    ) -> None:
        self.parts.append((np.full(len(i), step, dtype=np.int64), i, j, wall, u, xi_i, xi_j))

    def impacts(self) -> Impacts:
        if not self.parts:
            none = np.zeros(0, dtype=np.intp)
            return Impacts(none.astype(np.int64), none, none, none, *[np.zeros(0)] * 3)
        step, i, j, wall, u, xi_i, xi_j = (np.concatenate(c) for c in zip(*self.parts, strict=True))
        return Impacts(step, i, j, wall, u, xi_i, xi_j)


@dataclass
class Samples:
    """Time series, one row a sample: ``step`` (S,), per-particle arrays (S, N[, 3])."""

    step: list[int] = field(default_factory=list)
    x: list[Array] = field(default_factory=list)
    v: list[Array] = field(default_factory=list)
    omega: list[Array] = field(default_factory=list)
    radius: list[Array] = field(default_factory=list)
    mass: list[Array] = field(default_factory=list)
    attrition: list[Array] = field(default_factory=list)
    flux: list[Array] = field(default_factory=list)
    erosive: list[Array] = field(default_factory=list)
    abrasive: list[Array] = field(default_factory=list)
    heating_power: list[Array] = field(default_factory=list)
    #: with ``contact_series`` only (else empty): per particle, the sum of its contacts'
    #: normal forces (N, signed, positive repulsive) and their largest overlap (m)
    normal_force: list[Array] = field(default_factory=list)
    overlap: list[Array] = field(default_factory=list)


@dataclass
class Trajectory:
    """Every step's state, for measuring a few-body run (:func:`refmodel.outcome.measure`):
    ``step`` (S,), ``x`` m, ``v`` m/s, ``omega`` rad/s, ``radius`` m, each (S, N[, 3]),
    from the set-up (step 0) to the last step; velocities at full steps."""

    step: NDArray[np.int64]
    x: Array
    v: Array
    omega: Array
    radius: Array


class TrajectoryRecorder:
    """Collects the state after every step: a few small copies a step, for few bodies."""

    def __init__(self) -> None:
        self.rows: list[tuple[int, Array, Array, Array, Array]] = []

    def add(self, stepper: Stepper) -> None:
        p = stepper.scene.particles
        self.rows.append((stepper.step, p.x.copy(), p.v.copy(), p.omega.copy(), p.radius.copy()))

    def trajectory(self) -> Trajectory:
        step, x, v, omega, radius = zip(*self.rows, strict=True)
        return Trajectory(
            np.array(step, dtype=np.int64),
            np.stack(x),
            np.stack(v),
            np.stack(omega),
            np.stack(radius),
        )


@dataclass
class Diagnostics:
    """Per candidate contact (pairs, then walls): steps in contact and largest overlap (m).

    With a neighbour list they follow a candidate across rebuilds while it stays a
    candidate."""

    contact_steps: NDArray[np.int64]
    max_overlap: Array


@dataclass
class Result:
    """What one run produced. Per-particle outputs of stages that did not run are zeros."""

    scene: Scene
    pipeline: Pipeline
    wear_state: WearState | None
    heating_state: HeatingState | None
    samples: Samples
    impacts: Impacts
    diagnostics: Diagnostics | None
    neighbor_builds: int
    elapsed_s: float
    #: every step's state (``run(..., trace=True)``), else None
    trajectory: Trajectory | None = None
    #: the fixed-step integration mode (refmodel.modes)
    mode: str = modes.DEFAULT

    def _or_zeros(self, state: WearState | HeatingState | None, name: str) -> Array:
        """``state.name``, or zeros per particle where that stage did not run."""
        value = None if state is None else getattr(state, name)
        return np.zeros(self.scene.particles.n) if value is None else value

    @property
    def attrition(self) -> Array:
        """Volume fraction lost, per particle."""
        return self._or_zeros(self.wear_state, "attrition")

    @property
    def flux(self) -> Array:
        """attritionFlux of the last step, 1/s."""
        return self._or_zeros(self.wear_state, "flux")

    @property
    def erosive(self) -> Array:
        return self._or_zeros(self.wear_state, "erosive")

    @property
    def abrasive(self) -> Array:
        return self._or_zeros(self.wear_state, "abrasive")

    @property
    def heating_power(self) -> Array:
        """W, the last step's frictional heating power."""
        return self._or_zeros(self.heating_state, "power")

    @property
    def heat(self) -> Array:
        """J, cumulative frictional heat."""
        return self._or_zeros(self.heating_state, "heat")

    @property
    def coating(self) -> Array:
        """Coating left, as a fraction of the particle volume (coatingAttrition)."""
        p = self.scene.particles
        return np.maximum(p.coating0 - self.attrition, 0.0)

    @property
    def species_mass(self) -> Array:
        """kg of the coating species left (coatingSpeciesName)."""
        p = self.scene.particles
        return np.maximum(p.species0 - self.attrition * p.mass0, 0.0)

    @property
    def contact_steps(self) -> NDArray[np.int64]:
        assert self.diagnostics is not None, "run with diagnostics=True"
        return self.diagnostics.contact_steps

    @property
    def max_overlap(self) -> Array:
        assert self.diagnostics is not None, "run with diagnostics=True"
        return self.diagnostics.max_overlap


def _sum_per_particle(n: int, index: Index, weights: Array) -> Array:
    """Sum of ``weights`` (C,) or (3, C) per particle ``index`` (C,), in contact
    order; (N,) or (N, 3)."""
    if weights.ndim == 1:
        return np.bincount(index, weights=weights, minlength=n).astype(np.float64, copy=False)
    return np.column_stack([np.bincount(index, weights=row, minlength=n) for row in weights])


@dataclass
class Group:
    """The touching contacts of one kind in one force evaluation: particle pairs
    (``wall`` None) or particle-wall contacts (``wall``: the wall of each).
    Kinematics are computed a chunk at a time (:meth:`kinematics`)."""

    candidates: Candidates
    touching: Index  # their indices among the candidates
    i: Index
    j: Index  # partner particle (pairs)
    tj: Index  # 0-based type of the partner (particle or wall)
    wall: Index | None = None
    delta: Array | None = None  # pairs: x_i - x_j, (3, C)
    rsq: Array | None = None  # pairs: |delta|^2
    axis: Index | None = None  # walls
    offset: Array | None = None  # walls
    velocity: Array | None = None  # walls, (3, C)

    def __len__(self) -> int:
        return len(self.touching)

    def kinematics(self, cols: ParticleColumns, sl: slice) -> Kinematics:
        if self.wall is None:
            assert self.delta is not None and self.rsq is not None
            return kinematics.pair_contacts(
                self.i[sl], self.j[sl], cols, delta=self.delta[:, sl], rsq=self.rsq[sl]
            )
        assert self.axis is not None and self.offset is not None and self.velocity is not None
        return kinematics.wall_contacts(
            self.i[sl], self.axis[sl], self.offset[sl], self.velocity[:, sl], cols
        )

    def kinematics_at(self, cols: ParticleColumns, sl: slice) -> Kinematics:
        """Kinematics of contacts ``sl`` with the particles at ``cols`` (another time
        level than the one the group was found at; the overlap may be negative)."""
        if self.wall is None:
            return kinematics.pair_contacts(self.i[sl], self.j[sl], cols)
        return self.kinematics(cols, sl)


class Requests:
    """One step's wear requests and heating power, per contact; summed per particle
    once at the end (:meth:`total`)."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.parts: dict[str, list[tuple[Index, Array]]] = {}

    def add(self, kind: str, index: Index, values: Array) -> None:
        self.parts.setdefault(kind, []).append((index, values))

    def total(self, kind: str) -> Array | None:
        """Per-particle sum of ``kind``, None if nothing was added."""
        parts = self.parts.get(kind)
        if not parts:
            return None
        index = np.concatenate([ix for ix, _ in parts])
        return _sum_per_particle(self.n, index, np.concatenate([v for _, v in parts]))


@dataclass(frozen=True)
class Members:
    """An ensemble's layout (refmodel.ensemble): the independent member each particle
    and each wall belongs to (non-decreasing), and each member's neighbour skin (m).
    Only a member's own pairs and walls are candidates, and each member rebuilds its
    neighbours as it would alone."""

    particle: Index  # (N,)
    wall: Index  # (W,)
    skin: Array  # (M,)
    #: names particle k for a warning (a member's case label)
    label: Callable[[int], str]

    @property
    def n(self) -> int:
        return len(self.skin)


class Stepper:
    """Advances one scene in time. ``forces`` is the force evaluation of one step.

    ``neighbors``: "all" tests every pair, "list" keeps a neighbour list with a skin,
    "auto" picks "all" for at most ALL_PAIRS_MAX particles. ``mode``: a fixed-step mode
    of refmodel.modes, "standard" (as fix nve/sphere and LIGGGHTS' history model) or
    "synchronised". ``members``: the scene is an ensemble of independent members
    (``neighbors`` is then ignored). ``contact_series``: keep, per particle, the
    normal force (N) and the largest overlap (m) of its contacts in the last force
    evaluation (``contact_normal_force``, ``contact_overlap``), for the time series."""

    def __init__(
        self,
        scene: Scene,
        pipeline: Pipeline,
        neighbors: str = "auto",
        diagnostics: bool = False,
        mode: str = modes.DEFAULT,
        members: Members | None = None,
        contact_series: bool = False,
    ) -> None:
        self.mode: FixedStepMode = modes.fixed_step_mode(mode)
        self.members = members
        self.scene = scene
        self.pipe = pipeline
        contact = scene.case.contact
        self.normal, self.tangential = contact.normal_model, contact.tangential_model
        p = scene.particles
        self.use_list = members is None and (
            neighbors == "list" or (neighbors == "auto" and p.n > ALL_PAIRS_MAX)
        )
        self.member_rebuilds = (
            None if members is None else MemberRebuilds.start(members.particle, members.skin, p.x)
        )
        # rebuild events matter even when every pair is a candidate: they clear history
        self.neighbor_list = NeighborList(scene.skin)
        self.slots: dict[str, tuple[int | None, type]] = dict(self.tangential.slots)
        if pipeline.active("erosion"):
            self.slots[ERODED] = (None, bool)
        if diagnostics:
            self.slots["contact_steps"] = (None, np.int64)
            self.slots["max_overlap"] = (None, float)
        # the slots a candidate loses when it does not touch: the wear's flag always, the
        # tangential model's at once for walls, for pairs at a neighbour rebuild (LIGGGHTS)
        flag = (ERODED,) if ERODED in self.slots else ()
        model_slots = tuple(self.tangential.slots)
        self.cleared_pairs, self.cleared_walls = flag, (*flag, *model_slots)
        self.cleared_at_rebuild = model_slots
        self.pairs, self.wall_candidates = self._candidates()
        for c in (self.pairs, self.wall_candidates):
            for name, (width, dtype) in self.slots.items():
                c.add_history(name, width, dtype)
        self.wear = WearState.for_scene(scene, pipeline)
        self.heating = HeatingState.for_scene(scene, pipeline)
        self.impacts = ImpactLog()
        label = scene.case.label if members is None else members.label
        self.resolution = ResolutionCheck(scene.dt, self.normal.tangent_factor, label)
        self.step = 0
        self.f = np.zeros((p.n, 3))
        self.torque = np.zeros((p.n, 3))
        self.contact_series = contact_series
        self.contact_normal_force = np.zeros(p.n)
        self.contact_overlap = np.zeros(p.n)
        # the pair candidates a neighbour rebuild reached this step (None: no rebuild):
        # _touching clears the shear of those that do not touch
        self.rebuilt: NDArray[np.bool_] | None = None
        self._mass_terms()

    def _mass_terms(self) -> None:
        """The half kick's factors and the weight, per particle: constant unless the
        size or the mass changes (refreshed by :meth:`_end_of_step`)."""
        p, dtf = self.scene.particles, 0.5 * self.scene.dt
        self.dtfm = (dtf / p.mass)[:, None]
        self.dtirotate = ((dtf / INERTIA) / (p.radius * p.radius * p.mass))[:, None]
        self.weight = p.mass[:, None] * self.scene.gravity

    # -- candidates ------------------------------------------------------------------

    def _candidates(self) -> tuple[Candidates, Candidates]:
        p, w = self.scene.particles, self.scene.walls
        if self.members is not None:  # every member's own pairs and walls, for good
            m = self.members
            return member_pairs(m.particle, m.n), member_walls(m.particle, m.wall, m.n)
        built = self.neighbor_list.build(p.x, p.radius, w.axis, w.offset)
        return built if self.use_list else (all_pairs(p.n), all_walls(p.n, w.n))

    def _update_neighbors(self) -> None:
        """A rebuild, when due: new candidates keep the history of the old ones, and
        pairs not touching now lose theirs (LIGGGHTS copies history at a rebuild only
        for pairs closer than the sum of their radii): :meth:`_touching` clears their
        shear in the force evaluation that follows, where it tests the same distance."""
        p = self.scene.particles
        if self.member_rebuilds is not None:
            due = self.member_rebuilds.due(p.x)
            if due.any():
                assert self.members is not None
                self.rebuilt = due[self.members.particle[self.pairs.i]]
            return
        if not self.neighbor_list.needs_rebuild(p.x):
            return
        pairs, walls = self._candidates()
        self.pairs.carry_history_to(pairs)
        self.wall_candidates.carry_history_to(walls)
        self.pairs, self.wall_candidates = pairs, walls
        self.rebuilt = np.ones(len(pairs), dtype=bool)

    # -- one force evaluation ---------------------------------------------------------

    def _columns(self) -> ParticleColumns:
        p = self.scene.particles
        return ParticleColumns.of(p.x, p.v, p.omega, p.radius, p.mass)

    def _touching(self, cols: ParticleColumns) -> list[Group]:
        """The touching pairs and wall contacts, as groups. Candidates that do not
        touch lose their erosion flag, wall contacts also their tangential history, and
        after a neighbour rebuild pairs that do not touch lose theirs."""
        p, w = self.scene.particles, self.scene.walls
        pc, wc = self.pairs, self.wall_candidates
        d = np.take(cols.x, pc.i, axis=1) - np.take(cols.x, pc.j, axis=1)
        rsq = kinematics.dot(d, d)
        radsum = np.take(p.radius, pc.i) + np.take(p.radius, pc.j)
        pair_touch = kinematics.pair_touching(rsq, radsum)
        axis = w.axis[wc.j]
        wall_touch = kinematics.wall_touching(
            kinematics.wall_gap(p.x[wc.i, axis], w.offset[wc.j], p.radius[wc.i])
        )
        cleared = [(pc, ~pair_touch, self.cleared_pairs), (wc, ~wall_touch, self.cleared_walls)]
        if self.rebuilt is not None:
            cleared.append((pc, ~pair_touch & self.rebuilt, self.cleared_at_rebuild))
            self.rebuilt = None
        for c, lose, names in cleared:
            for name in names:
                c.history[name][..., lose] = 0
        groups = []
        pt = np.flatnonzero(pair_touch)
        if len(pt):
            j = pc.j[pt]
            groups.append(
                Group(pc, pt, pc.i[pt], j, p.type[j], delta=np.take(d, pt, axis=1), rsq=rsq[pt])
            )
        wt = np.flatnonzero(wall_touch)
        if len(wt):
            k = wc.j[wt]
            groups.append(
                Group(
                    wc,
                    wt,
                    wc.i[wt],
                    np.full(len(wt), -1, dtype=np.intp),
                    w.type[k],
                    wall=k,
                    axis=axis[wt],
                    offset=w.offset[k],
                    velocity=np.ascontiguousarray(w.velocity[k].T),
                )
            )
        return groups

    def forces(self, update_history: bool) -> None:
        """Forces and torques at the current positions and (half-step) velocities:
        particle pairs first, then walls, then gravity, as LIGGGHTS adds them.

        Contacts go through the stages CHUNK at a time, so that the temporaries of
        the many NumPy operations stay in the processor's cache."""
        s, p = self.scene, self.scene.particles
        n = p.n
        f, torque = np.zeros((n, 3)), np.zeros((n, 3))
        requests = Requests(n)
        cols = self._columns()
        half_step = self.mode.half_step(p, s.dt) if update_history else None
        if self.contact_series:  # this evaluation's, refilled by _chunk
            self.contact_normal_force = np.zeros(n)
            self.contact_overlap = np.zeros(n)
        for g in self._touching(cols):
            m = len(g)
            if m <= CHUNK:  # one chunk: its arrays as they are
                df, tor, cri, crj = self._chunk(
                    g, cols, slice(0, m), update_history, requests, half_step
                )
            else:
                df, tor = np.empty((3, m)), np.empty((3, m))
                cri, crj = np.empty(m), np.empty(m)
                for start in range(0, m, CHUNK):
                    sl = slice(start, min(start + CHUNK, m))
                    df[:, sl], tor[:, sl], cri[sl], crj[sl] = self._chunk(
                        g, cols, sl, update_history, requests, half_step
                    )
            if g.wall is None:  # each pair adds to i and to j
                index = np.concatenate([g.i, g.j])
                f += _sum_per_particle(n, index, np.concatenate([df, -df], axis=1))
                lever = np.concatenate([cri, crj])
                torque += _sum_per_particle(n, index, -lever * np.concatenate([tor, tor], axis=1))
            else:
                f += _sum_per_particle(n, g.i, df)
                torque += _sum_per_particle(n, g.i, -cri * tor)
        if update_history and self.wear is not None:
            self.wear.apply(requests.total("erosive"), requests.total("abrasive"), s.dt)
        if update_history and self.heating is not None:
            power = requests.total("power")
            self.heating.apply(np.zeros(n) if power is None else power, s.dt)
        f += self.weight
        self.f, self.torque = f, torque

    def _chunk(
        self,
        g: Group,
        cols: ParticleColumns,
        sl: slice,
        update_history: bool,
        requests: Requests,
        half_step: ParticleColumns | None = None,
    ) -> tuple[Array, Array, Array, Array]:
        """The stages for contacts ``sl`` of group ``g``: their force on i, the
        cross product en x Ft, and the two lever arms. With ``half_step`` the spring and
        the abrasion move with the velocity the mode takes there (refmodel.modes)."""
        p = self.scene.particles
        kin = g.kinematics(cols, sl)
        touching, hist, tj = g.touching[sl], g.candidates.history, g.tj[sl]
        ti = p.type[kin.i]
        cn = self._normal(kin, ti, tj)
        slots = {name: np.take(hist[name], touching, axis=-1) for name in self.tangential.slots}
        slip = kin.vtr if half_step is None else self.mode.slip_velocity(g, half_step, sl, kin)
        tan = self._tangential(kin, cn, slots, ti, tj, update_history, slip)
        if self.contact_series:
            # outputs only, off the force path: both particles of a pair feel the contact
            for k in (kin.i,) if g.wall is not None else (kin.i, kin.j):
                np.add.at(self.contact_normal_force, k, cn.fn)
                np.maximum.at(self.contact_overlap, k, kin.deltan)
        if update_history:
            j = kin.j if g.wall is None else None
            self.resolution.contacts(
                self.step, kin.i, j, cn.kn, cn.kt, kin.meff, kin.deltan, p.radius
            )
            for name, values in slots.items():
                hist[name][..., touching] = values
            if "contact_steps" in hist:
                hist["contact_steps"][touching] += 1
                hist["max_overlap"][touching] = np.maximum(
                    hist["max_overlap"][touching], kin.deltan
                )
            if self.wear is not None:
                self._wear(g, sl, kin, cn, ti, tj, requests, slip)
            if self.heating is not None:
                # each surface of a contact takes half its dissipated power (docs/model.md)
                half = 0.5 * tan.p_diss
                requests.add("power", kin.i, half)
                if g.wall is None:
                    requests.add("power", kin.j, half)
        df = cn.fn * kin.en + tan.ft
        return df, kinematics.cross(kin.en, tan.ft), kin.cri, kin.crj

    def _normal(self, kin: Kinematics, ti: Index, tj: Index) -> NormalForce:
        """The normal model's force, with its per-pair and global coefficients."""
        coefficients = self.normal.coefficients(self.scene.tables, ti, tj)
        return self.normal.force(kin.deltan, kin.vn, kin.reff, kin.meff, **coefficients)

    def _tangential(
        self,
        kin: Kinematics,
        cn: NormalForce,
        slots: dict[str, Array],
        ti: Index,
        tj: Index,
        update_history: bool,
        slip: Array,
    ) -> TangentialForce:
        mu = self.scene.tables.friction[ti, tj]
        return self.tangential.force(
            kin, cn, slots, mu, self.scene.dt, update_history, self.heating is not None, slip
        )

    def _wear(
        self,
        g: Group,
        sl: slice,
        kin: Kinematics,
        cn: NormalForce,
        ti: Index,
        tj: Index,
        requests: Requests,
        slip: Array,
    ) -> None:
        """Erosion (first step of each contact) and abrasion requests of a chunk;
        ``slip`` (3, C) m/s is the relative tangential velocity that slides."""
        p, t, dt = self.scene.particles, self.scene.tables, self.scene.dt
        settings = self.scene.case.contact.settings
        pair = g.wall is None
        if self.pipe.active("erosion"):
            eroded, touching = g.candidates.history[ERODED], g.touching[sl]
            k = np.flatnonzero(~eroded[touching])  # a contact's first step in contact
            eroded[touching] = True
            if len(k):
                u = np.abs(kin.vn[k])
                a_e = t.erosive_severity[ti[k], tj[k]]
                u0 = t.velocity_limit[ti[k], tj[k]] if settings.on("use_velocity_limit") else None
                i = kin.i[k]
                xi_i = erosion(u, p.density[i], 2.0 * p.radius[i], a_e, u0)
                requests.add("erosive", i, xi_i)
                none = np.full(len(k), -1, dtype=np.intp)
                if pair:
                    j = kin.j[k]
                    xi_j = erosion(u, p.density[j], 2.0 * p.radius[j], a_e, u0)
                    requests.add("erosive", j, xi_j)
                    self.impacts.add(self.step, i, j, none, u, xi_i, xi_j)
                else:
                    assert g.wall is not None
                    wall = g.wall[sl][k]
                    self.impacts.add(self.step, i, none, wall, u, xi_i, np.zeros(len(k)))
        if self.pipe.active("abrasion"):
            ds = np.sqrt(kinematics.dot(slip, slip)) * dt
            fmin = t.force_limit[ti, tj] if settings.on("use_force_limit") else None
            xi = abrasion(cn.fn, ds, t.abrasive_severity[ti, tj], fmin)
            requests.add("abrasive", kin.i, xi)
            if pair:  # both particles of a pair lose the same fraction
                requests.add("abrasive", kin.j, xi)

    # -- integration ------------------------------------------------------------------

    def _half_kick(self) -> None:
        """v += dt/2 f/m and w += dt/2 T/(0.4 m r^2), in LIGGGHTS' arithmetic."""
        p = self.scene.particles
        p.v += self.dtfm * self.f
        p.omega += self.dtirotate * self.torque

    def setup(self) -> None:
        self.forces(update_history=False)

    def advance(self) -> None:
        """One velocity-Verlet step, as fix nve/sphere."""
        self.step += 1
        self._half_kick()
        p = self.scene.particles
        self.resolution.motion(self.step, p.v, p.radius)
        p.x += self.scene.dt * p.v
        self._update_neighbors()
        self.forces(update_history=True)
        self._half_kick()
        self._end_of_step()

    def _end_of_step(self) -> None:
        if self.wear is None:
            return
        mass, size = self.pipe.active("mass_change"), self.pipe.active("size_change")
        if mass or size:
            follow_attrition(self.scene.particles, self.wear.attrition, mass, size)
            self._mass_terms()

    def diagnostics(self) -> Diagnostics | None:
        if "contact_steps" not in self.slots:
            return None
        pc, wc = self.pairs, self.wall_candidates
        return Diagnostics(
            contact_steps=np.concatenate(
                [pc.history["contact_steps"], wc.history["contact_steps"]]
            ),
            max_overlap=np.concatenate([pc.history["max_overlap"], wc.history["max_overlap"]]),
        )


def record(samples: Samples, stepper: Stepper) -> None:
    p, n = stepper.scene.particles, stepper.scene.particles.n
    w, h = stepper.wear, stepper.heating

    def kept(values: Array | None) -> Array:
        return np.zeros(n) if values is None else values.copy()

    samples.step.append(stepper.step)
    samples.x.append(p.x.copy())
    samples.v.append(p.v.copy())
    samples.omega.append(p.omega.copy())
    samples.radius.append(p.radius.copy())
    samples.mass.append(p.mass.copy())
    samples.attrition.append(kept(None if w is None else w.attrition))
    samples.flux.append(kept(None if w is None else w.flux))
    samples.erosive.append(kept(None if w is None else w.erosive))
    samples.abrasive.append(kept(None if w is None else w.abrasive))
    samples.heating_power.append(kept(None if h is None else h.power))
    if stepper.contact_series:
        samples.normal_force.append(stepper.contact_normal_force.copy())
        samples.overlap.append(stepper.contact_overlap.copy())


def run(
    scene: Scene,
    pipeline: Pipeline | None = None,
    progress: Callable[[int, int], None] | None = None,
    neighbors: str = "auto",
    diagnostics: bool = False,
    mode: str = modes.DEFAULT,
    trace: bool = False,
    contact_series: bool = False,
) -> Result:
    """Run ``scene`` for its number of steps. ``progress(step, steps)`` is called some
    200 times, and at least every 100 steps. The scene's particle arrays are advanced in
    place. ``mode``: see :class:`Stepper`; ``trace`` keeps every step's state
    (``Result.trajectory``); ``contact_series`` samples each particle's normal contact
    force (N) and overlap (m) with the time series (``Samples.normal_force``,
    ``Samples.overlap``)."""
    pipe = pipeline or compile_pipeline(scene.case)
    stepper = Stepper(
        scene,
        pipe,
        neighbors=neighbors,
        diagnostics=diagnostics,
        mode=mode,
        contact_series=contact_series,
    )
    samples = Samples()
    recorder = TrajectoryRecorder() if trace else None
    start = time.perf_counter()
    stepper.setup()
    record(samples, stepper)
    if recorder is not None:
        recorder.add(stepper)
    # some 200 calls a run, and at least one every 100 steps: a caller that stops the
    # run from it (the service's wall-clock limit) is heard within 100 steps
    every = max(1, min(scene.steps // 200, 100))
    for step in range(1, scene.steps + 1):
        stepper.advance()
        if recorder is not None:
            recorder.add(stepper)
        if step % scene.output_every == 0 or step == scene.steps:
            record(samples, stepper)
        if progress is not None and step % every == 0:
            progress(step, scene.steps)
    elapsed = time.perf_counter() - start
    return Result(
        scene=scene,
        pipeline=pipe,
        wear_state=stepper.wear,
        heating_state=stepper.heating,
        samples=samples,
        impacts=stepper.impacts.impacts(),
        diagnostics=stepper.diagnostics(),
        neighbor_builds=stepper.neighbor_list.builds,
        elapsed_s=elapsed,
        trajectory=None if recorder is None else recorder.trajectory(),
        mode=mode,
    )


def run_case(
    case: Case,
    progress: Callable[[int, int], None] | None = None,
    neighbors: str = "auto",
    diagnostics: bool = False,
    mode: str = modes.DEFAULT,
    trace: bool = False,
    contact_series: bool = False,
) -> Result:
    """Build the scene of a validated case and run it (:func:`run` has the options)."""
    return run(
        build_scene(case),
        progress=progress,
        neighbors=neighbors,
        diagnostics=diagnostics,
        mode=mode,
        trace=trace,
        contact_series=contact_series,
    )
