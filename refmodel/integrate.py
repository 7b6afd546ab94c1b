"""Velocity Verlet in the order of LIGGGHTS 3.8 (``fix nve/sphere``), with the
contact forces and the wear of the active stages.

One run:

- set-up: forces at t = 0 without updating contact history or wear
  (LIGGGHTS' ``update->setupflag`` makes ``shearupdate`` 0);
- each step: ``v += dt/2 f/m``, ``x += dt v``, ``w += dt/2 T/(0.4 m r^2)``;
  forces (pairs, then walls, then gravity), updating history and wear;
  ``v += dt/2 f/m``, ``w += dt/2 T/(0.4 m r^2)``; then, at the end of the step, the
  particles' size and mass follow their attrition when those stages are on.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .contact import kinematics, normal, tangential
from .contact.kinematics import Kinematics
from .pipeline import Pipeline, compile_pipeline
from .scene import Scene, build_scene
from .wear import abrasion, clamp, erosion

Array = NDArray[np.float64]
INERTIA = 0.4  # moment of inertia of a solid sphere, in units of m r^2


@dataclass
class WearState:
    """Per-particle wear totals (volume fractions of the initial volume)."""

    attrition: Array
    erosive: Array
    abrasive: Array
    flux: Array  # 1/s, this step's loss / dt
    heating_power: Array  # W, this step
    heat: Array  # J, cumulative
    cap: Array  # the most a particle may lose
    allowed: NDArray[np.bool_]  # False where moisture stops coating attrition


@dataclass
class Impact:
    """One erosion event: a contact's first step in contact."""

    step: int
    i: int
    j: int  # -1 for a wall
    wall: int  # wall index, -1 for a particle pair
    u: float  # m/s, normal relative speed the model saw
    xi_i: float  # erosive fraction requested for particle i
    xi_j: float  # and for j (0 for a wall)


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
class Result:
    """What one run produced."""

    scene: Scene
    pipeline: Pipeline
    wear: WearState
    samples: Samples
    impacts: list[Impact]
    contact_steps: NDArray[np.int64]  # per candidate contact (pairs, then walls)
    max_overlap: Array  # m, per candidate contact
    elapsed_s: float

    @property
    def coating(self) -> Array:
        """Coating left, as a fraction of the particle volume (coatingAttrition)."""
        p = self.scene.particles
        return np.maximum(p.coating0 - self.wear.attrition, 0.0)

    @property
    def species_mass(self) -> Array:
        """kg of the coating species left (coatingSpeciesName)."""
        p = self.scene.particles
        return np.maximum(p.species0 - self.wear.attrition * p.mass0, 0.0)


class Stepper:
    """Advances one scene in time. ``forces`` is the force evaluation of one step."""

    def __init__(self, scene: Scene, pipeline: Pipeline) -> None:
        self.scene = scene
        self.pipe = pipeline
        p = scene.particles
        n_pairs, n_walls = len(scene.pair_i), len(scene.wall_i)
        self.n_candidates = n_pairs + n_walls
        self.shear = np.zeros((self.n_candidates, 3))
        self.eroded = np.zeros(self.n_candidates, dtype=bool)
        self.contact_steps = np.zeros(self.n_candidates, dtype=np.int64)
        self.max_overlap = np.zeros(self.n_candidates)
        self.impacts: list[Impact] = []
        self.step = 0
        self.wear = WearState(
            attrition=np.zeros(p.n),
            erosive=np.zeros(p.n),
            abrasive=np.zeros(p.n),
            flux=np.zeros(p.n),
            heating_power=np.zeros(p.n),
            heat=np.zeros(p.n),
            cap=self._cap(),
            allowed=self._allowed(),
        )
        self.f = np.zeros((p.n, 3))
        self.torque = np.zeros((p.n, 3))

    # -- set-up --------------------------------------------------------------------

    def _cap(self) -> Array:
        """The largest attrition each particle may reach (see docs/model.md)."""
        p, t = self.scene.particles, self.scene.tables
        cap = np.ones(p.n)  # no particle loses more than its whole volume
        coating = self.pipe.active("coating")
        if self.pipe.active("attrition_limit"):
            limit = t.attrition_limit[p.type]
            cap = np.minimum(cap, limit * p.coating0 if coating else limit)
        if coating:
            cap = np.minimum(cap, p.coating0)
        if self.pipe.active("species"):
            cap = np.minimum(cap, p.species0 / p.mass0)
        return cap

    def _allowed(self) -> NDArray[np.bool_]:
        p, t = self.scene.particles, self.scene.tables
        if not self.pipe.active("coating"):
            return np.ones(p.n, dtype=bool)
        max_moisture = t.max_moisture[p.type]
        return np.asarray((max_moisture <= 0.0) | (p.surface_liquid < max_moisture))

    # -- one force evaluation ---------------------------------------------------------

    def _touching(self) -> tuple[Kinematics, NDArray[np.intp], NDArray[np.intp]]:
        """Kinematics of the touching contacts, their candidate indices, and the wall
        index of each (-1 for a particle pair)."""
        s, p = self.scene, self.scene.particles
        d = p.x[s.pair_i] - p.x[s.pair_j]
        rsq = np.einsum("ij,ij->i", d, d)
        radsum = p.radius[s.pair_i] + p.radius[s.pair_j]
        pair_touch = np.flatnonzero(rsq < radsum * radsum)  # strict, as pair_gran
        axis = s.walls.axis[s.wall_k]
        gap = np.abs(p.x[s.wall_i, axis] - s.walls.offset[s.wall_k]) - p.radius[s.wall_i]
        wall_touch = np.flatnonzero(gap <= 0.0)  # inclusive, as fix wall/gran
        kin = kinematics.concatenate(
            kinematics.pair_contacts(
                s.pair_i[pair_touch], s.pair_j[pair_touch], p.x, p.v, p.omega, p.radius, p.mass
            ),
            kinematics.wall_contacts(
                s.wall_i[wall_touch],
                axis[wall_touch],
                s.walls.offset[s.wall_k[wall_touch]],
                p.x,
                p.v,
                p.omega,
                p.radius,
                p.mass,
            ),
        )
        touching = np.concatenate([pair_touch, len(s.pair_i) + wall_touch])
        wall_index = np.concatenate(
            [np.full(len(pair_touch), -1, dtype=np.intp), s.wall_k[wall_touch]]
        )
        return kin, touching, wall_index

    def forces(self, update_history: bool) -> None:
        """Forces and torques at the current positions and (half-step) velocities."""
        s, p = self.scene, self.scene.particles
        kin, idx, wall_of = self._touching()
        # contacts that ended lose their history (surfacesClose / wall zeroing)
        ended = np.ones(self.n_candidates, dtype=bool)
        ended[idx] = False
        self.shear[ended] = 0.0
        self.eroded[ended] = False
        f = np.zeros((p.n, 3))
        torque = np.zeros((p.n, 3))
        if len(idx):
            is_wall = kin.is_wall
            ti = p.type[kin.i]
            tj = p.type[np.maximum(kin.j, 0)]
            tj[is_wall] = s.walls.type[wall_of[is_wall]]
            cn = self._normal(kin, ti, tj)
            shear = self.shear[idx]
            tan = self._tangential(kin, cn, shear, ti, tj, update_history)
            if update_history:
                self.shear[idx] = shear
                self.contact_steps[idx] += 1
                np.maximum.at(self.max_overlap, idx, kin.deltan)
                if self.pipe.wear:
                    self._wear(kin, cn, idx, ti, tj, wall_of)
                if self.pipe.active("heating"):
                    self._heating(kin, tan.p_diss)
            df = cn.fn[:, None] * kin.en + tan.ft
            tor = kinematics.cross(kin.en, tan.ft)
            pair = ~is_wall
            np.add.at(f, kin.i[pair], df[pair])
            np.add.at(f, kin.j[pair], -df[pair])
            np.add.at(torque, kin.i[pair], -kin.cri[pair, None] * tor[pair])
            np.add.at(torque, kin.j[pair], -kin.crj[pair, None] * tor[pair])
            np.add.at(f, kin.i[is_wall], df[is_wall])
            np.add.at(torque, kin.i[is_wall], -kin.cri[is_wall, None] * tor[is_wall])
        elif update_history:
            self.wear.flux[:] = 0.0
            self.wear.heating_power[:] = 0.0
        f += p.mass[:, None] * s.gravity
        self.f, self.torque = f, torque

    def _normal(
        self, kin: Kinematics, ti: NDArray[np.intp], tj: NDArray[np.intp]
    ) -> normal.NormalForce:
        t = self.scene.tables
        if self.scene.case.contact.normal == "hertz":
            return normal.hertz(
                kin.deltan,
                kin.vn,
                kin.reff,
                kin.meff,
                t.youngs_eff[ti, tj],
                t.shear_eff[ti, tj],
                t.beta_eff[ti, tj],
            )
        return normal.hooke(
            kin.deltan,
            kin.vn,
            kin.reff,
            kin.meff,
            t.youngs_eff[ti, tj],
            t.restitution_log[ti, tj],
            t.characteristic_velocity,
        )

    def _tangential(
        self,
        kin: Kinematics,
        cn: normal.NormalForce,
        shear: Array,
        ti: NDArray[np.intp],
        tj: NDArray[np.intp],
        update_history: bool,
    ) -> tangential.TangentialForce:
        mu = self.scene.tables.friction[ti, tj]
        if self.scene.case.contact.tangential == "no_history":
            return tangential.no_history(kin.vtr, cn.fn, cn.gammat, mu)
        return tangential.history(
            shear, kin.vtr, kin.en, cn.fn, cn.kt, cn.gammat, mu, self.scene.dt, update_history
        )

    def _wear(
        self,
        kin: Kinematics,
        cn: normal.NormalForce,
        idx: NDArray[np.intp],
        ti: NDArray[np.intp],
        tj: NDArray[np.intp],
        wall_of: NDArray[np.intp],
    ) -> None:
        """Erosion and abrasion requests of this step, summed per particle, then capped."""
        p, t, dt, w = self.scene.particles, self.scene.tables, self.scene.dt, self.wear
        s = self.scene.case.contact.settings
        n = p.n
        pair = ~kin.is_wall
        jj = np.maximum(kin.j, 0)
        req_e = np.zeros(n)
        req_a = np.zeros(n)
        if self.pipe.active("erosion"):
            first = ~self.eroded[idx]
            self.eroded[idx] = True
            if np.any(first):
                k = np.flatnonzero(first)
                u = np.abs(kin.vn[k])
                a_e = t.erosive_severity[ti[k], tj[k]]
                u0 = t.velocity_limit[ti[k], tj[k]] if s.on("use_velocity_limit") else None
                i, j = kin.i[k], jj[k]
                xi_i = erosion(u, p.density[i], 2.0 * p.radius[i], a_e, u0)
                xi_j = np.where(pair[k], erosion(u, p.density[j], 2.0 * p.radius[j], a_e, u0), 0.0)
                np.add.at(req_e, i, xi_i)
                np.add.at(req_e, j[pair[k]], xi_j[pair[k]])
                self.impacts.extend(
                    Impact(
                        self.step,
                        int(i[m]),
                        int(kin.j[kk]),
                        int(wall_of[kk]),
                        float(u[m]),
                        float(xi_i[m]),
                        float(xi_j[m]),
                    )
                    for m, kk in enumerate(k)
                )
        if self.pipe.active("abrasion"):
            ds = np.sqrt(np.einsum("ij,ij->i", kin.vtr, kin.vtr)) * dt
            fmin = t.force_limit[ti, tj] if s.on("use_force_limit") else None
            xi = abrasion(cn.fn, ds, t.abrasive_severity[ti, tj], fmin)
            np.add.at(req_a, kin.i, xi)
            np.add.at(req_a, jj[pair], xi[pair])
        req_e *= w.allowed
        req_a *= w.allowed
        c = clamp(req_e, req_a, w.attrition, w.cap)
        w.attrition = c.total
        w.erosive += c.erosive
        w.abrasive += c.abrasive
        w.flux = (c.erosive + c.abrasive) / dt

    def _heating(self, kin: Kinematics, p_diss: Array) -> None:
        """Each surface of a contact takes half its dissipated power (docs/model.md)."""
        p, w = self.scene.particles, self.wear
        power = np.zeros(p.n)
        pair = ~kin.is_wall
        np.add.at(power, kin.i, 0.5 * p_diss)
        np.add.at(power, kin.j[pair], 0.5 * p_diss[pair])
        w.heating_power = power
        w.heat += power * self.scene.dt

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
        self.forces(update_history=True)
        self._half_kick()
        self._end_of_step()

    def _end_of_step(self) -> None:
        p, a = self.scene.particles, self.wear.attrition
        if self.pipe.active("size_change"):
            p.radius = p.radius0 * np.cbrt(1.0 - a)
        if self.pipe.active("mass_change"):
            p.mass = p.mass0 * (1.0 - a)


def record(samples: Samples, stepper: Stepper) -> None:
    p, w = stepper.scene.particles, stepper.wear
    samples.step.append(stepper.step)
    samples.x.append(p.x.copy())
    samples.v.append(p.v.copy())
    samples.omega.append(p.omega.copy())
    samples.radius.append(p.radius.copy())
    samples.mass.append(p.mass.copy())
    samples.attrition.append(w.attrition.copy())
    samples.flux.append(w.flux.copy())
    samples.erosive.append(w.erosive.copy())
    samples.abrasive.append(w.abrasive.copy())
    samples.heating_power.append(w.heating_power.copy())


def run(
    scene: Scene,
    pipeline: Pipeline | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Result:
    """Run ``scene`` for its number of steps. ``progress(step, steps)`` is called now
    and then. The scene's particle arrays are advanced in place."""
    pipe = pipeline or compile_pipeline(scene.case)
    stepper = Stepper(scene, pipe)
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
        wear=stepper.wear,
        samples=samples,
        impacts=stepper.impacts,
        contact_steps=stepper.contact_steps,
        max_overlap=stepper.max_overlap,
        elapsed_s=elapsed,
    )


def run_case(case: object, progress: Callable[[int, int], None] | None = None) -> Result:
    """Build the scene of a validated case and run it."""
    from .case import Case

    assert isinstance(case, Case)
    return run(build_scene(case), progress=progress)
