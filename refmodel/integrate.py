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
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .accounting import HeatingState, WearState
from .case import Case
from .contact import kinematics, normal, tangential
from .contact.kinematics import Kinematics
from .neighbors import Candidates, NeighborList, all_pairs, all_walls
from .pipeline import Pipeline, compile_pipeline
from .scene import Scene, build_scene
from .wear import abrasion, erosion

Array = NDArray[np.float64]
Index = NDArray[np.intp]
INERTIA = 0.4  # moment of inertia of a solid sphere, in units of m r^2
#: Scenes with at most this many particles test every pair instead of a neighbour list.
ALL_PAIRS_MAX = 16
#: History cleared as soon as a contact is not touching. LIGGGHTS 3.8 clears a wall
#: contact's shear at once, but a particle pair's shear only at the next neighbour
#: rebuild (see docs/model.md, "Contact history"); erosion's flag always at once.
CLEARED_AT_ONCE = {"pairs": ("eroded",), "walls": ("shear", "eroded")}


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
            int(self.step[k]), int(self.i[k]), int(self.j[k]), int(self.wall[k]),
            float(self.u[k]), float(self.xi_i[k]), float(self.xi_j[k]),
        )  # fmt: skip

    def __iter__(self) -> Iterator[Impact]:
        return (self[k] for k in range(len(self)))


class ImpactLog:
    """Collects impacts step by step without a Python loop over contacts."""

    FIELDS = ("step", "i", "j", "wall", "u", "xi_i", "xi_j")

    def __init__(self) -> None:
        self.parts: list[tuple[NDArray, ...]] = []

    def add(self, step: int, i: Index, j: Index, wall: Index, u: Array, xi_i: Array,
            xi_j: Array) -> None:  # fmt: skip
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

    def _zeros(self) -> Array:
        return np.zeros(self.scene.particles.n)

    @property
    def attrition(self) -> Array:
        """Volume fraction lost, per particle."""
        return self._zeros() if self.wear_state is None else self.wear_state.attrition

    @property
    def flux(self) -> Array:
        """attritionFlux of the last step, 1/s."""
        return self._zeros() if self.wear_state is None else self.wear_state.flux

    @property
    def erosive(self) -> Array:
        w = self.wear_state
        return self._zeros() if w is None or w.erosive is None else w.erosive

    @property
    def abrasive(self) -> Array:
        w = self.wear_state
        return self._zeros() if w is None or w.abrasive is None else w.abrasive

    @property
    def heating_power(self) -> Array:
        """W, the last step's frictional heating power."""
        return self._zeros() if self.heating_state is None else self.heating_state.power

    @property
    def heat(self) -> Array:
        """J, cumulative frictional heat."""
        return self._zeros() if self.heating_state is None else self.heating_state.heat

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
    """Sum of ``weights`` (C,) or (C, 3) per particle ``index`` (C,), in contact order."""
    if weights.ndim == 1:
        return np.bincount(index, weights=weights, minlength=n).astype(np.float64, copy=False)
    return np.column_stack(
        [np.bincount(index, weights=weights[:, d], minlength=n) for d in range(weights.shape[1])]
    )


class Stepper:
    """Advances one scene in time. ``forces`` is the force evaluation of one step.

    ``neighbors``: "all" tests every pair, "list" keeps a neighbour list with a skin,
    "auto" picks "all" for at most ALL_PAIRS_MAX particles."""

    def __init__(
        self, scene: Scene, pipeline: Pipeline, neighbors: str = "auto",
        diagnostics: bool = False,
    ) -> None:  # fmt: skip
        self.scene = scene
        self.pipe = pipeline
        p = scene.particles
        self.use_list = neighbors == "list" or (neighbors == "auto" and p.n > ALL_PAIRS_MAX)
        # rebuild events matter even when every pair is a candidate: they clear history
        self.neighbor_list = NeighborList(scene.skin)
        self.slots: dict[str, tuple[int | None, type]] = {}
        if scene.case.contact.tangential != "no_history":
            self.slots["shear"] = (3, float)
        if pipeline.active("erosion"):
            self.slots["eroded"] = (None, bool)
        if diagnostics:
            self.slots["contact_steps"] = (None, np.int64)
            self.slots["max_overlap"] = (None, float)
        self.pairs, self.wall_candidates = self._candidates()
        for c in (self.pairs, self.wall_candidates):
            for name, (width, dtype) in self.slots.items():
                c.add_history(name, width, dtype)
        self.wear = WearState.for_scene(scene, pipeline)
        self.heating = HeatingState.for_scene(scene, pipeline)
        self.impacts = ImpactLog()
        self.step = 0
        self.f = np.zeros((p.n, 3))
        self.torque = np.zeros((p.n, 3))

    # -- candidates ------------------------------------------------------------------

    def _candidates(self) -> tuple[Candidates, Candidates]:
        p, w = self.scene.particles, self.scene.walls
        built = self.neighbor_list.build(p.x, p.radius, w.axis, w.offset)
        return built if self.use_list else (all_pairs(p.n), all_walls(p.n, w.n))

    def _update_neighbors(self) -> None:
        """A rebuild, when due: new candidates keep the history of the old ones, and
        pairs not touching now lose theirs (LIGGGHTS copies history at a rebuild only
        for pairs closer than the sum of their radii)."""
        p = self.scene.particles
        if not self.neighbor_list.needs_rebuild(p.x):
            return
        pairs, walls = self._candidates()
        self.pairs.carry_history_to(pairs)
        self.wall_candidates.carry_history_to(walls)
        self.pairs, self.wall_candidates = pairs, walls
        if "shear" in pairs.history:
            d = p.x[pairs.i] - p.x[pairs.j]
            radsum = p.radius[pairs.i] + p.radius[pairs.j]
            pairs.history["shear"][np.einsum("ij,ij->i", d, d) >= radsum * radsum] = 0.0

    # -- one force evaluation ---------------------------------------------------------

    def _touching(self) -> tuple[Kinematics, Index, Index]:
        """Kinematics of the touching contacts (pairs first, then walls) and the
        candidate indices of the touching pairs and walls. Candidates that do not
        touch lose the history of CLEARED_AT_ONCE."""
        p, w = self.scene.particles, self.scene.walls
        pc, wc = self.pairs, self.wall_candidates
        d = p.x[pc.i] - p.x[pc.j]
        radsum = p.radius[pc.i] + p.radius[pc.j]
        pair_touch = np.einsum("ij,ij->i", d, d) < radsum * radsum  # strict, as pair_gran
        axis = w.axis[wc.j]
        gap = np.abs(p.x[wc.i, axis] - w.offset[wc.j]) - p.radius[wc.i]
        wall_touch = gap <= 0.0  # inclusive, as fix wall/gran
        for c, touch, kind in ((pc, pair_touch, "pairs"), (wc, wall_touch, "walls")):
            for name in CLEARED_AT_ONCE[kind]:
                if name in c.history:
                    c.history[name][~touch] = 0
        pt, wt = np.flatnonzero(pair_touch), np.flatnonzero(wall_touch)
        kin = kinematics.concatenate(
            kinematics.pair_contacts(pc.i[pt], pc.j[pt], p.x, p.v, p.omega, p.radius, p.mass),
            kinematics.wall_contacts(
                wc.i[wt],
                axis[wt],
                w.offset[wc.j[wt]],
                w.velocity[wc.j[wt]],
                p.x,
                p.v,
                p.omega,
                p.radius,
                p.mass,
            ),  # fmt: skip
        )
        return kin, pt, wt

    def _history(self, name: str, pt: Index, wt: Index) -> NDArray:
        return np.concatenate(
            [self.pairs.history[name][pt], self.wall_candidates.history[name][wt]]
        )

    def _set_history(self, name: str, pt: Index, wt: Index, values: NDArray) -> None:
        self.pairs.history[name][pt] = values[: len(pt)]
        self.wall_candidates.history[name][wt] = values[len(pt) :]

    def forces(self, update_history: bool) -> None:
        """Forces and torques at the current positions and (half-step) velocities."""
        s, p = self.scene, self.scene.particles
        kin, pt, wt = self._touching()
        n_pair = len(pt)
        if len(kin.i) == 0:
            self.f = np.zeros((p.n, 3))
            self.torque = np.zeros((p.n, 3))
            if update_history and self.wear is not None:
                self.wear.quiet_step()
            if update_history and self.heating is not None:
                self.heating.apply(np.zeros(p.n), s.dt)
        else:
            ti = p.type[kin.i]
            tj = np.concatenate([p.type[kin.j[:n_pair]], s.walls.type[self.wall_candidates.j[wt]]])
            cn = self._normal(kin, ti, tj)
            shear = self._history("shear", pt, wt) if "shear" in self.slots else None
            tan = self._tangential(kin, cn, shear, ti, tj, update_history)
            if update_history:
                if shear is not None:
                    self._set_history("shear", pt, wt, shear)
                if "contact_steps" in self.slots:
                    self._set_history("contact_steps", pt, wt,
                                      self._history("contact_steps", pt, wt) + 1)  # fmt: skip
                    overlap = np.maximum(self._history("max_overlap", pt, wt), kin.deltan)
                    self._set_history("max_overlap", pt, wt, overlap)
                if self.wear is not None:
                    self._wear(kin, cn, pt, wt, ti, tj)
                if self.heating is not None:
                    self._heating(kin, n_pair, tan.p_diss)
            df = cn.fn[:, None] * kin.en + tan.ft
            tor = kinematics.cross(kin.en, tan.ft)
            # LIGGGHTS' order: each pair adds to i and to j, then the walls add to i
            index = np.concatenate([kin.i[:n_pair], kin.j[:n_pair], kin.i[n_pair:]])
            self.f = _sum_per_particle(
                p.n, index, np.concatenate([df[:n_pair], -df[:n_pair], df[n_pair:]])
            )
            lever = np.concatenate([kin.cri[:n_pair], kin.crj[:n_pair], kin.cri[n_pair:]])
            tor_all = np.concatenate([tor[:n_pair], tor[:n_pair], tor[n_pair:]])
            self.torque = _sum_per_particle(p.n, index, -lever[:, None] * tor_all)
        self.f += p.mass[:, None] * s.gravity

    def _normal(self, kin: Kinematics, ti: Index, tj: Index) -> normal.NormalForce:
        t = self.scene.tables
        if self.scene.case.contact.normal == "hertz":
            return normal.hertz(
                kin.deltan, kin.vn, kin.reff, kin.meff,
                t.youngs_eff[ti, tj], t.shear_eff[ti, tj], t.beta_eff[ti, tj],
            )  # fmt: skip
        return normal.hooke(
            kin.deltan, kin.vn, kin.reff, kin.meff,
            t.youngs_eff[ti, tj], t.restitution_log[ti, tj], t.characteristic_velocity,
        )  # fmt: skip

    def _tangential(
        self, kin: Kinematics, cn: normal.NormalForce, shear: Array | None, ti: Index,
        tj: Index, update_history: bool,
    ) -> tangential.TangentialForce:  # fmt: skip
        mu = self.scene.tables.friction[ti, tj]
        if shear is None:
            return tangential.no_history(kin.vtr, cn.fn, cn.gammat, mu)
        return tangential.history(
            shear, kin.vtr, kin.en, cn.fn, cn.kt, cn.gammat, mu, self.scene.dt, update_history,
            heating=self.heating is not None,
        )  # fmt: skip

    def _wear(
        self, kin: Kinematics, cn: normal.NormalForce, pt: Index, wt: Index, ti: Index,
        tj: Index,
    ) -> None:  # fmt: skip
        """Erosion and abrasion requests of this step, summed per particle, then capped."""
        assert self.wear is not None
        p, t, dt = self.scene.particles, self.scene.tables, self.scene.dt
        settings = self.scene.case.contact.settings
        n, n_pair = p.n, len(pt)
        req_e = req_a = None
        if self.pipe.active("erosion"):
            eroded = self._history("eroded", pt, wt)
            self._set_history("eroded", pt, wt, np.ones(len(eroded), dtype=bool))
            k = np.flatnonzero(~eroded)  # a contact's first step in contact
            if len(k):
                u = np.abs(kin.vn[k])
                a_e = t.erosive_severity[ti[k], tj[k]]
                u0 = t.velocity_limit[ti[k], tj[k]] if settings.on("use_velocity_limit") else None
                i = kin.i[k]
                xi_i = erosion(u, p.density[i], 2.0 * p.radius[i], a_e, u0)
                is_pair = k < n_pair
                j = np.where(is_pair, kin.j[k], 0)
                xi_j = np.where(is_pair, erosion(u, p.density[j], 2.0 * p.radius[j], a_e, u0), 0.0)
                req_e = _sum_per_particle(n, np.concatenate([i, j]), np.concatenate([xi_i, xi_j]))
                wall_of = np.concatenate([np.full(n_pair, -1), self.wall_candidates.j[wt]])
                self.impacts.add(self.step, i, np.where(is_pair, j, -1), wall_of[k], u, xi_i, xi_j)
        if self.pipe.active("abrasion"):
            ds = np.sqrt(np.einsum("ij,ij->i", kin.vtr, kin.vtr)) * dt
            fmin = t.force_limit[ti, tj] if settings.on("use_force_limit") else None
            xi = abrasion(cn.fn, ds, t.abrasive_severity[ti, tj], fmin)
            index = np.concatenate([kin.i, kin.j[:n_pair]])
            req_a = _sum_per_particle(n, index, np.concatenate([xi, xi[:n_pair]]))
        self.wear.apply(req_e, req_a, dt)

    def _heating(self, kin: Kinematics, n_pair: int, p_diss: Array) -> None:
        """Each surface of a contact takes half its dissipated power (docs/model.md)."""
        assert self.heating is not None
        half = 0.5 * p_diss
        index = np.concatenate([kin.i, kin.j[:n_pair]])
        power = _sum_per_particle(
            self.scene.particles.n, index, np.concatenate([half, half[:n_pair]])
        )
        self.heating.apply(power, self.scene.dt)

    # -- integration ------------------------------------------------------------------

    def _half_kick(self) -> None:
        """v += dt/2 f/m and w += dt/2 T/(0.4 m r^2), in LIGGGHTS' arithmetic."""
        p, dtf = self.scene.particles, 0.5 * self.scene.dt
        dtfm = dtf / p.mass
        p.v += dtfm[:, None] * self.f
        dtirotate = (dtf / INERTIA) / (p.radius * p.radius * p.mass)
        p.omega += dtirotate[:, None] * self.torque

    def setup(self) -> None:
        self.forces(update_history=False)

    def advance(self) -> None:
        """One velocity-Verlet step, as fix nve/sphere."""
        self.step += 1
        self._half_kick()
        self.scene.particles.x += self.scene.dt * self.scene.particles.v
        self._update_neighbors()
        self.forces(update_history=True)
        self._half_kick()
        self._end_of_step()

    def _end_of_step(self) -> None:
        if self.wear is None:
            return
        p, a = self.scene.particles, self.wear.attrition
        if self.pipe.active("size_change"):
            p.radius = p.radius0 * np.cbrt(1.0 - a)
        if self.pipe.active("mass_change"):
            p.mass = p.mass0 * (1.0 - a)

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


def run(
    scene: Scene,
    pipeline: Pipeline | None = None,
    progress: Callable[[int, int], None] | None = None,
    neighbors: str = "auto",
    diagnostics: bool = False,
) -> Result:
    """Run ``scene`` for its number of steps. ``progress(step, steps)`` is called now
    and then. The scene's particle arrays are advanced in place."""
    pipe = pipeline or compile_pipeline(scene.case)
    stepper = Stepper(scene, pipe, neighbors=neighbors, diagnostics=diagnostics)
    samples = Samples()
    start = time.perf_counter()
    stepper.setup()
    record(samples, stepper)
    every = max(1, scene.steps // 200)
    for step in range(1, scene.steps + 1):
        stepper.advance()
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
    )


def run_case(
    case: Case,
    progress: Callable[[int, int], None] | None = None,
    neighbors: str = "auto",
    diagnostics: bool = False,
) -> Result:
    """Build the scene of a validated case and run it."""
    return run(build_scene(case), progress=progress, neighbors=neighbors, diagnostics=diagnostics)
