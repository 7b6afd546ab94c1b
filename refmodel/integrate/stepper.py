"""Velocity Verlet in the order of LIGGGHTS 3.8 (``fix nve/sphere``), with the
contact forces and the wear of the active stages.

The :class:`Stepper`: a scene's state advanced one step at a time (candidates, forces,
wear, the kicks and drift). Its parts share the stepper's per-contact and per-particle
arrays on the hot path; the jobs that stand alone are modules of their own (neighbors,
groups, results, modes, and refmodel.integrate.runner: the loop that runs a scene to
its result and samples it).

One run:

- set-up: forces at t = 0 without updating contact history or wear
  (LIGGGHTS' ``update->setupflag`` makes ``shearupdate`` 0);
- each step: ``v += dt/2 f/m``, ``x += dt v``, ``w += dt/2 T/(0.4 m r^2)``;
  forces (pairs, then walls, then gravity), updating history and wear;
  ``v += dt/2 f/m``, ``w += dt/2 T/(0.4 m r^2)``; then, at the end of the step, the
  particles' size and mass follow their attrition when those stages are on.

Candidate contacts come from :mod:`refmodel.integrate.neighbors`: every pair for a few
bodies, else a neighbour list with a skin, checked after the position update as
LIGGGHTS does. Every per-contact quantity is a NumPy array over the touching
contacts; per-particle sums are ``np.bincount``.

The contact laws are the case's sub-models (refmodel.contact.registry) in the case's
dialect (``contact.dialect``, refmodel.contact.dialect), resolved once when the stepper
is built: the stepper asks them which history slots and coefficients they need. The
fixed-step integration modes of refmodel.integrate.modes (``standard``, LIGGGHTS' step, and
``synchronised``) differ in the velocity that moves the tangential spring; the stepper
asks its mode for it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from refmodel.case.pipeline import Pipeline
from refmodel.case.scene import Scene
from refmodel.contact import kinematics
from refmodel.contact.base import NormalForce
from refmodel.contact.kinematics import INERTIA, Kinematics, ParticleColumns
from refmodel.integrate.contract import FixedStepMode
from refmodel.integrate.groups import Group, WallSet
from refmodel.integrate.neighbors import (
    Candidates,
    MemberRebuilds,
    NeighborList,
    Neighbors,
    all_pairs,
    all_walls,
    member_pairs,
    member_walls,
)
from refmodel.integrate.resolution import ResolutionCheck
from refmodel.integrate.results import Diagnostics, ImpactLog
from refmodel.integrate.run_warnings import RunWarning
from refmodel.wear.accounting import Ledger, follow_attrition
from refmodel.wear.laws import abrasion, erosion

Array = NDArray[np.float64]


Index = NDArray[np.intp]


#: The wear's history slot: whether a contact has eroded (R1). It is cleared as soon as
#: the contact is not touching; the tangential model's own slots are cleared at once for
#: a wall contact but for a particle pair only at the next neighbour rebuild, as
#: LIGGGHTS 3.8 does (docs/model.md, "Contact history").
ERODED = "eroded"
#: Scenes with at most this many particles test every pair instead of a neighbour list.
ALL_PAIRS_MAX = 16


#: Contacts per chunk of the per-contact stages: small enough to stay in cache.
CHUNK = 65536


#: the force on i and on j of a pair: df and -df
SIGNS = np.array([[1.0], [-1.0]])


class Requests:
    """One step's wear requests and heating power, per contact, in the order the
    contacts make them: flat indices ``row * N + particle`` (rows of
    :class:`refmodel.wear.accounting.Ledger`) and values, summed once at the end."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.index: list[Index] = []
        self.values: list[Array] = []

    def add(self, row: int, index: Index, values: Array) -> None:
        self.index.append(index + row * self.n)
        self.values.append(values)

    def flat(self) -> tuple[Index, Array]:
        if not self.index:
            return np.zeros(0, dtype=np.intp), np.zeros(0)
        return np.concatenate(self.index), np.concatenate(self.values)


@dataclass(frozen=True)
class Members:
    """An ensemble's layout (refmodel.integrate.ensemble): the independent member each particle
    and each wall belongs to (non-decreasing), and each member's neighbour skin (m).
    Only a member's own pairs and walls are candidates, and each member rebuilds its
    neighbours as it would alone."""

    particle: Index  # (N,)
    wall: Index  # (W,)
    skin: Array  # (M,)
    #: names particle k for a warning or a refusal (its member and its case label)
    label: Callable[[int], str]
    #: particle k's case label within its member (a warning record's, as alone)
    local_label: Callable[[int], str]
    #: particle k's field in its member's case (Case.origin)
    origin: Callable[[int], tuple[str | int, ...]]

    @property
    def n(self) -> int:
        return len(self.skin)


class Stepper:
    """Advances one scene in time. ``forces`` is the force evaluation of one step.

    ``neighbors``: "all" tests every pair, "list" keeps a neighbour list with a skin,
    "auto" picks "all" for at most ALL_PAIRS_MAX particles. ``mode``: a fixed-step mode
    (refmodel.integrate.modes, ``synchronised`` ...), or None for LIGGGHTS' own step, as
    fix nve/sphere and LIGGGHTS' history model take it (what the ``standard`` mode is).
    ``members``: the scene is an ensemble of independent members (``neighbors`` is then
    ignored). ``contact_series``: keep, per particle, the
    normal force (N) and the largest overlap (m) of its contacts in the last force
    evaluation (``contact_normal_force``, ``contact_overlap``), for the time series.
    ``allow_unresolved``: a particle moving more than its radius in a step is the
    ``tunnelling`` warning instead of a refusal (refmodel.integrate.resolution)."""

    def __init__(
        self,
        scene: Scene,
        pipeline: Pipeline,
        neighbors: Neighbors = "auto",
        diagnostics: bool = False,
        mode: FixedStepMode | None = None,
        members: Members | None = None,
        contact_series: bool = False,
        allow_unresolved: bool = False,
    ) -> None:
        self.mode = mode
        self.members = members
        self.scene = scene
        self.pipe = pipeline
        # the dialect's models and kinematics, resolved once (refmodel.contact.dialect)
        mech = scene.case.contact.mechanics
        self.normal, self.tangential, self.geometry = mech.normal, mech.tangential, mech.geometry
        self.clear_pairs_apart = mech.clear_pairs_apart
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
        # the slots a candidate loses when it does not touch: the wear's flag always
        # (_flag_first_touch), the tangential model's at once for walls (_touching_walls),
        # for pairs at a neighbour rebuild (LIGGGHTS)
        self.cleared_at_rebuild = tuple(self.tangential.slots)
        self.pairs, self.wall_candidates = self._candidates()
        for c in (self.pairs, self.wall_candidates):
            for name, (width, dtype) in self.slots.items():
                c.add_history(name, width, dtype)
        # an ensemble's pair candidates are for good: the member of each, for its rebuilds
        self._pair_member = None if members is None else members.particle[self.pairs.i]
        self.ledger = Ledger(scene, pipeline)
        self.wear, self.heating = self.ledger.wear, self.ledger.heating
        self.impacts = ImpactLog()
        case = scene.case
        self.resolution = ResolutionCheck(
            scene.dt,
            self.normal.tangent_factor,
            label=case.label if members is None else members.label,
            ids=p.ids,
            member=np.zeros(p.n, np.intp) if members is None else members.particle,
            origin=case.origin if members is None else members.origin,
            local_label=case.label if members is None else members.local_label,
            allow_unresolved=allow_unresolved,
            ensemble=members is not None,
        )
        self.step = 0
        # the particles' v and omega as one (2, N, 3) array, for the half kicks
        self.motion = np.stack((p.v, p.omega))
        p.v, p.omega = self.motion
        self.loads = np.zeros((2, p.n, 3))  # the last force evaluation's forces, torques
        self.f, self.torque = self.loads
        self.contact_series = contact_series
        self.contact_normal_force = np.zeros(p.n)
        self.contact_overlap = np.zeros(p.n)
        # the pair candidates a neighbour rebuild reached this step (None: no rebuild):
        # _touching clears the shear of those that do not touch
        self.rebuilt: NDArray[np.bool_] | None = None
        self._contact_settings()
        self._pair_constants: tuple[Candidates, Index, Array] | None = None
        self._wall_set: WallSet | None = None
        #: (6, 1) offsets of force x, y, z and torque x, y, z in a flat (6 N) sum
        self._sum_rows = (np.arange(6) * p.n)[:, None]
        self._walls_touched = True  # whether a wall candidate touched at the last evaluation
        #: per kind (0 pairs, 1 walls): the candidates touching for the first time, or None
        self._fresh: dict[int, NDArray[np.bool_] | None] = {}
        # the factors of the half kick of v (row 0) and of omega (row 1), (2, N, 1), and
        # the radii and masses (2, N): filled by _mass_terms
        self.kick, self.rm = np.empty((2, p.n, 1)), np.empty((2, p.n))
        self._mass_terms()

    def _contact_settings(self) -> None:
        """The rows of a contact's constants (:attr:`Group.constants`), gathered once per
        set of candidates from the type-pair tables: the normal model's
        (NormalModel.constants), then the friction and the wear's coefficients; and the
        stages and settings the step asks for, looked up once."""
        settings = self.scene.case.contact.settings
        k = self.normal.constants(self.scene.tables, np.zeros(1, np.intp), np.zeros(1, np.intp))
        self.k_mu = len(k)
        self.k_erosive, self.k_velocity, self.k_abrasive, self.k_force = range(
            self.k_mu + 1, self.k_mu + 5
        )
        self.extra: list[str] = ["friction"]
        if self.wear is not None:
            self.extra += ["erosive_severity", "velocity_limit", "abrasive_severity", "force_limit"]
        active = self.pipe.active
        self.erosion, self.abrasion = active("erosion"), active("abrasion")
        self.mass_change, self.size_change = active("mass_change"), active("size_change")
        self.use_velocity_limit = settings.on("use_velocity_limit")
        self.use_force_limit = settings.on("use_force_limit")

    def _constants(self, ti: Index, tj: Index, wall: bool = False) -> Array:
        t = self.scene.tables
        normal = (self.normal.wall_constants if wall else self.normal.constants)(t, ti, tj)
        return np.concatenate((normal, t.pair_rows(self.extra, ti, tj)))

    def _mass_terms(self) -> None:
        """The half kick's factors and the weight, per particle: constant unless the
        size or the mass changes (refreshed by :meth:`_end_of_step`); the radii and
        masses as one (2, N) array for the contacts' gathers."""
        p, dtf = self.scene.particles, 0.5 * self.scene.dt
        np.divide(dtf, p.mass, out=self.kick[0, :, 0])
        np.divide(dtf / INERTIA, p.radius * p.radius * p.mass, out=self.kick[1, :, 0])
        self.weight = p.mass * self.scene.gravity[:, None]  # (3, N)
        self.rm[0], self.rm[1] = p.radius, p.mass
        self._rm_of = (p.radius, p.mass)

    def _radii_masses(self) -> Array:
        """(2, N) the particles' radii and masses, for the contacts' gathers (built
        again should the arrays have been replaced from outside)."""
        p = self.scene.particles
        if self._rm_of[0] is not p.radius or self._rm_of[1] is not p.mass:
            self._mass_terms()
        return self.rm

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
                assert self._pair_member is not None
                self.rebuilt = due[self._pair_member]
            return
        if not self.neighbor_list.needs_rebuild(p.x):
            return
        pairs, walls = self._candidates()
        self.pairs.carry_history_to(pairs)
        self.wall_candidates.carry_history_to(walls)
        self.pairs, self.wall_candidates = pairs, walls
        self.rebuilt = np.ones(len(pairs), dtype=bool)

    # -- one force evaluation ---------------------------------------------------------

    def _pairs_gathered(self) -> tuple[Index, Array]:
        """i and j of the pair candidates as rows (2, C), and their constants: once per
        set."""
        pc, cached = self.pairs, self._pair_constants
        if cached is None or cached[0] is not pc:
            t = self.scene.particles.type
            cached = (pc, np.stack((pc.i, pc.j)), self._constants(t[pc.i], t[pc.j]))
            self._pair_constants = cached
        return cached[1], cached[2]

    def _walls_gathered(self) -> WallSet:
        """The wall candidates' constants and geometry: once per set."""
        wc, w, cached = self.wall_candidates, self.scene.walls, self._wall_set
        if cached is None or cached.candidates is not wc:
            k, axis = wc.j, w.axis[wc.j]
            cached = WallSet(
                candidates=wc,
                constants=self._constants(self.scene.particles.type[wc.i], w.type[k], wall=True),
                axis=axis,
                offset=w.offset[k],
                velocity=np.ascontiguousarray(w.velocity[k].T),
                flat=wc.i * 3 + axis,
                on_axis=np.arange(3)[:, None] == axis,
                none=np.full(len(wc), -1, dtype=np.intp),
            )
            self._wall_set = cached
        return cached

    def _touching(self, update_history: bool) -> list[Group]:
        """The touching pairs and wall contacts, as groups. Candidates that do not
        touch lose their erosion flag, wall contacts also their tangential history, and
        after a neighbour rebuild pairs that do not touch lose theirs."""
        p = self.scene.particles
        pc = self.pairs
        groups: list[Group] = []
        nc = len(pc)
        if not nc:
            self.rebuilt = None
            return groups + self._touching_walls(update_history)
        ij, const = self._pairs_gathered()
        xg = p.x.T.take(ij, axis=1)  # (3, 2, C)
        d = xg[:, 0] - xg[:, 1]
        rsq = kinematics.dot(d, d)
        rg = p.radius.take(ij)
        pair_touch = kinematics.pair_touching(rsq, rg[0] + rg[1])
        if self.rebuilt is not None or self.clear_pairs_apart:
            # LIGGGHTS clears at a rebuild, LAMMPS at once (the dialect's pair_history)
            lose = ~pair_touch if self.clear_pairs_apart else ~pair_touch & self.rebuilt
            self.rebuilt = None
            for name in self.cleared_at_rebuild:
                pc.history[name][..., lose] = 0
        self._flag_first_touch(0, pc, pair_touch, update_history)
        pt = pair_touch.nonzero()[0]
        if len(pt) == nc:  # every candidate touches: their arrays as they are
            groups.append(
                Group(pc, pt, ij[0], ij[1], const, ij=ij, delta=d, rsq=rsq, geometry=self.geometry)
            )
        elif len(pt):
            ijt = ij.take(pt, axis=1)
            groups.append(
                Group(
                    pc,
                    pt,
                    ijt[0],
                    ijt[1],
                    const.take(pt, axis=1),
                    ij=ijt,
                    delta=d.take(pt, axis=1),
                    rsq=rsq[pt],
                    geometry=self.geometry,
                )
            )
        return groups + self._touching_walls(update_history)

    def _touching_walls(self, update_history: bool) -> list[Group]:
        """The touching wall contacts, as :meth:`_touching`'s groups."""
        p, wc = self.scene.particles, self.wall_candidates
        if not len(wc):
            return []
        ws = self._walls_gathered()
        along = p.x.take(ws.flat) - ws.offset
        distance = np.abs(along)
        wall_touch = kinematics.wall_touching(distance - p.radius.take(wc.i))
        wt = wall_touch.nonzero()[0]
        every = len(wt) == len(wc)
        if self._walls_touched and not every:  # else nothing to clear
            apart = ~wall_touch
            for name in self.tangential.slots:
                np.copyto(wc.history[name], 0, where=apart)
        self._walls_touched = bool(len(wt))
        self._flag_first_touch(1, wc, wall_touch, update_history)
        if every:  # every candidate touches: their arrays as they are
            return [
                Group(
                    wc,
                    wt,
                    wc.i,
                    ws.none,
                    ws.constants,
                    wall=wc.j,
                    axis=ws.axis,
                    offset=ws.offset,
                    along=along,
                    distance=distance,
                    on_axis=ws.on_axis,
                    velocity=ws.velocity,
                    geometry=self.geometry,
                )
            ]
        if not len(wt):
            return []
        return [
            Group(
                wc,
                wt,
                wc.i[wt],
                ws.none[wt],
                ws.constants.take(wt, axis=1),
                wall=wc.j[wt],
                axis=ws.axis[wt],
                offset=ws.offset[wt],
                along=along[wt],
                distance=distance[wt],
                on_axis=ws.on_axis.take(wt, axis=1),
                velocity=ws.velocity.take(wt, axis=1),
                geometry=self.geometry,
            )
        ]

    def _flag_first_touch(
        self, kind: int, c: Candidates, touch: NDArray[np.bool_], update_history: bool
    ) -> None:
        """The erosion flag (ERODED) of candidates ``c``: cleared where they do not touch;
        in an evaluation that updates history, set where they touch, the candidates
        touching for the first time kept in ``self._fresh[kind]`` for the wear."""
        if ERODED not in c.history:
            return
        eroded = c.history[ERODED]
        if update_history:
            fresh = touch > eroded
            self._fresh[kind] = fresh if np.count_nonzero(fresh) else None
            np.copyto(eroded, touch)
        else:
            eroded &= touch

    def forces(self, update_history: bool) -> None:
        """Forces and torques at the current positions and (half-step) velocities:
        particle pairs first, then walls, then gravity, as LIGGGHTS adds them.

        Contacts go through the stages CHUNK at a time, so that the temporaries of
        the many NumPy operations stay in the processor's cache. A group's forces and
        torques on its particles are summed by one ``np.bincount`` (a particle's in
        contact order, i of every pair, then j)."""
        s, p = self.scene, self.scene.particles
        n = p.n
        requests = Requests(n)
        mode = self.mode
        half_step = mode.half_step(p, s.dt) if update_history and mode is not None else None
        if self.contact_series:  # this evaluation's, refilled by _chunk
            self.contact_normal_force = np.zeros(n)
            self.contact_overlap = np.zeros(n)
        total: Array | None = None
        for g in self._touching(update_history):
            m = len(g)
            if m <= CHUNK:  # one chunk: its arrays as they are
                df, tor, lever = self._chunk(g, update_history, requests, half_step)
            else:
                df, tor = np.empty((3, m)), np.empty((3, m))
                lever = np.empty((2 if g.wall is None else 1, m))
                for start in range(0, m, CHUNK):
                    sl = slice(start, min(start + CHUNK, m))
                    df[:, sl], tor[:, sl], lever[:, sl] = self._chunk(
                        g.part(sl), update_history, requests, half_step
                    )
            if g.wall is None:  # each pair adds to i and to j
                assert g.ij is not None
                index = g.ij.ravel()  # i of every pair, then j
                weights = np.empty((2, 3, 2, m))
                np.multiply(df[:, None, :], SIGNS, out=weights[0])  # df on i, -df on j
                np.multiply(tor[:, None, :], -lever, out=weights[1])  # -cri tor, -crj tor
            else:
                index = g.i
                weights = np.concatenate((df, tor * -lever[0]))
            flat = (index + self._sum_rows).ravel()
            summed = np.bincount(flat, weights=weights.ravel(), minlength=6 * n)
            sums = summed.astype(np.float64, copy=False).reshape(2, 3, n)
            if total is None:
                total = sums
            else:
                total += sums
        if total is None:
            total = np.zeros((2, 3, n))
        if update_history and (self.wear is not None or self.heating is not None):
            self.ledger.settle(*requests.flat())
        total[0] += self.weight
        self.loads = total.transpose(0, 2, 1)  # (2, N, 3): force, torque
        self.f, self.torque = self.loads

    def _chunk(
        self,
        g: Group,
        update_history: bool,
        requests: Requests,
        half_step: ParticleColumns | None = None,
    ) -> tuple[Array, Array, Array]:
        """The stages for the contacts of group ``g`` (a chunk): their force on i, the
        cross product en x Ft, and the lever arms (cri, crj; cri alone for walls). With
        ``half_step`` the spring and the abrasion move with the velocity the mode takes
        there (refmodel.integrate.contract)."""
        kin = g.kinematics(self.motion.transpose(0, 2, 1), self._radii_masses())
        hist, const, touching = g.candidates.history, g.constants, g.touching
        gathered = len(g) != len(g.candidates)  # else the slots are the history itself
        slots = {
            name: hist[name].take(touching, axis=-1) if gathered else hist[name]
            for name in self.tangential.slots
        }
        cn = self.normal.force_from(
            const[: self.k_mu], self.scene.tables, kin.deltan, kin.vn, kin.reff, kin.meff
        )
        if half_step is None:
            slip = kin.vtr
        else:
            assert self.mode is not None  # a half step is the mode's
            slip = self.mode.slip_velocity(g, half_step, kin)
        tan = self.tangential.force(
            kin,
            cn,
            slots,
            const[self.k_mu],
            self.scene.dt,
            update_history,
            self.heating is not None,
            slip,
        )
        pair = g.wall is None
        if self.contact_series:
            # outputs only, off the force path: both particles of a pair feel the contact
            for k in (kin.i, kin.j) if pair else (kin.i,):
                np.add.at(self.contact_normal_force, k, cn.fn)
                np.maximum.at(self.contact_overlap, k, kin.deltan)
        if update_history:
            radii = kin.radii
            r_small = kin.reff if radii is None else np.minimum(radii[0], radii[1])
            self.resolution.contacts(self.step, kin.i, cn.kn, cn.kt, kin.meff, kin.deltan, r_small)
            if gathered:
                for name, values in slots.items():
                    hist[name][..., touching] = values
            if "contact_steps" in hist:
                hist["contact_steps"][touching] += 1
                hist["max_overlap"][touching] = np.maximum(
                    hist["max_overlap"][touching], kin.deltan
                )
            if self.wear is not None:
                # |slip|^2: the law's |vtr|^2 when the spring slides with vtr
                slip_sq = tan.vtr_sq if slip is kin.vtr else None
                self._wear(g, kin, cn, const, requests, slip, slip_sq)
            if self.heating is not None:
                # each surface of a contact takes half its dissipated power (docs/model.md)
                half = 0.5 * tan.p_diss
                requests.add(Ledger.POWER, kin.i, half)
                if pair:
                    requests.add(Ledger.POWER, kin.j, half)
        df = cn.fn * kin.en + tan.ft
        lever = kin.cri[None, :] if kin.levers is None else kin.levers
        return df, kinematics.cross(kin.en, tan.ft), lever

    def _wear(
        self,
        g: Group,
        kin: Kinematics,
        cn: NormalForce,
        const: Array,
        requests: Requests,
        slip: Array,
        slip_sq: Array | None = None,
    ) -> None:
        """Erosion (first step of each contact) and abrasion requests of a chunk;
        ``slip`` (3, C) m/s is the relative tangential velocity that slides, ``slip_sq``
        its squared length if known."""
        p, dt = self.scene.particles, self.scene.dt
        pair = g.wall is None
        fresh = self._fresh.get(0 if pair else 1)
        if self.erosion and fresh is not None:
            k = fresh[g.touching].nonzero()[0]  # a contact's first step in contact
            if len(k):
                u = np.abs(kin.vn[k])
                a_e = const[self.k_erosive, k]
                u0 = const[self.k_velocity, k] if self.use_velocity_limit else None
                i = kin.i[k]
                xi_i = erosion(u, p.density[i], 2.0 * p.radius[i], a_e, u0)
                requests.add(Ledger.EROSIVE, i, xi_i)
                none = np.full(len(k), -1, dtype=np.intp)
                if pair:
                    j = kin.j[k]
                    xi_j = erosion(u, p.density[j], 2.0 * p.radius[j], a_e, u0)
                    requests.add(Ledger.EROSIVE, j, xi_j)
                    self.impacts.add(self.step, i, j, none, u, xi_i, xi_j)
                else:
                    assert g.wall is not None
                    wall = g.wall[k]
                    self.impacts.add(self.step, i, none, wall, u, xi_i, np.zeros(len(k)))
        if self.abrasion:
            ds = np.sqrt(kinematics.dot(slip, slip) if slip_sq is None else slip_sq) * dt
            fmin = const[self.k_force] if self.use_force_limit else None
            xi = abrasion(cn.fn, ds, const[self.k_abrasive], fmin, out=np.empty(len(ds)))
            requests.add(Ledger.ABRASIVE, kin.i, xi)
            if pair:  # both particles of a pair lose the same fraction
                requests.add(Ledger.ABRASIVE, kin.j, xi)

    # -- integration ------------------------------------------------------------------

    def _half_kick(self) -> None:
        """v += dt/2 f/m and w += dt/2 T/(0.4 m r^2), in LIGGGHTS' arithmetic: both as
        one product and one sum, on the particles' v and omega held together."""
        self.motion += self.kick * self.loads

    def setup(self) -> None:
        """The forces at the start, once the initial velocities are checked."""
        p = self.scene.particles
        self.resolution.start(p.v, p.radius)
        self.forces(update_history=False)

    def check_finite(self) -> None:
        """Refuse the run if a state, load, wear or heat value is not finite
        (refmodel.integrate.resolution): at outputs and at the end, not every step."""
        p, w, h = self.scene.particles, self.wear, self.heating
        values: dict[str, Array | None] = {
            "position": p.x,
            "velocity": p.v,
            "omega": p.omega,
            "force": self.f,
            "torque": self.torque,
            "radius": p.radius,
            "mass": p.mass,
        }
        if w is not None:
            values.update(
                attrition=w.attrition, attritionFlux=w.flux, erosive=w.erosive, abrasive=w.abrasive
            )
        if h is not None:
            values.update(frictionalHeatingPower=h.power, frictionalHeat=h.heat)
        self.resolution.finite(self.step, {k: v for k, v in values.items() if v is not None})

    def warnings(self, member: int = 0) -> list[RunWarning]:
        """The warnings of the run so far (of ``member`` in an ensemble)."""
        return self.resolution.warnings(member)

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
        mass, size = self.mass_change, self.size_change
        if (mass or size) and self.ledger.attrition_changed:  # else r and m are as they were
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
