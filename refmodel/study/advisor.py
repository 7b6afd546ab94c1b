"""Time-step advice for a case: is its ``timestep`` short enough for its contacts?

Two classic criteria of explicit DEM, both estimated from the validated case before
it runs (units SI):

- **Rayleigh time** of each particle type, t_R = pi r sqrt(rho / G) / (0.1631 nu +
  0.8766) with G = E / (2 (1 + nu)): the time a Rayleigh surface wave takes to cross
  the sphere. A time step above ``MAX_RAYLEIGH_FRACTION`` of the smallest t_R is
  commonly held too long. Each type is represented by its particle with the smallest
  r sqrt(rho).
- **Steps per contact**: the elastic Hertz contact time (refmodel.analytic) at the
  largest approach speed the case can reach, over the time step. Fewer than
  ``MIN_STEPS_PER_CONTACT`` resolve a contact poorly. Damping only lengthens a
  contact, so the elastic time is the conservative one. The normal model gives it
  (``contact_time``): with Hooke it does not depend on the speed, pi sqrt(m* / k_n).

The largest approach speed is an estimate, an upper bound for simple scenes:

- between particles, the largest relative speed of two particles at the start (all
  pairs up to ``EXACT_PAIRS_UP_TO`` particles, else the diagonal of the velocities'
  bounding box, which bounds every difference);
- towards a wall, the largest speed of a particle along the wall's normal;
- a shearing wall can give a particle its own speed: the largest wall speed is added
  to both;
- gravity can add at most sqrt(2 g H), H the scene's extent along g (particle centres
  and the walls across g), and at most g T in a run of duration T: the smaller is
  added to both.

Each contact kind (a pair of particle types, or a particle type and a wall type) is
evaluated with the hardest particles of its types: for Hertz, t_c scales as
rho^(2/5) r, so the particle of each type with the smallest rho^(2/5) r.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.distance import pdist

from refmodel import analytic
from refmodel.case.fields import sphere_mass
from refmodel.case.materials import build_tables
from refmodel.case.model import Case
from refmodel.contact.properties import PropertyTables
from refmodel.integrate.results import Result
from refmodel.integrate.run_warnings import RunWarning

Array = NDArray[np.float64]

#: A contact resolved by fewer time steps than this gets a warning.
MIN_STEPS_PER_CONTACT = 50
#: A time step above this fraction of the smallest Rayleigh time gets a warning.
MAX_RAYLEIGH_FRACTION = 0.2
#: The suggested time step resolves the shortest contact with this many steps ...
SUGGESTED_STEPS_PER_CONTACT = 100
#: ... and is at most this fraction of the smallest Rayleigh time (twice the margin).
SUGGESTED_RAYLEIGH_FRACTION = 0.1
#: Speeds (m/s) up to which the estimate squares them as they are (far below overflow).
UNSCALED_SPEED = 1e100
#: Up to this many particles the largest relative speed is taken over all pairs.
EXACT_PAIRS_UP_TO = 2000


def rayleigh_time(radius: Array, density: Array, youngs: Array, poisson: Array) -> Array:
    """Rayleigh time (s), elementwise: radius in m, density in kg/m^3, Young's modulus
    in Pa, Poisson's ratio (-)."""
    shear = youngs / (2.0 * (1.0 + poisson))
    return np.asarray(np.pi * radius * np.sqrt(density / shear) / (0.1631 * poisson + 0.8766))


@dataclass(frozen=True)
class TypeAdvice:
    """One particle type: its representative (hardest) particle and Rayleigh time (s)."""

    type: int
    radius: float  # m
    density: float  # kg/m^3
    rayleigh_time: float  # s


@dataclass(frozen=True)
class ContactAdvice:
    """One contact kind: ``label`` like ``particles 1-2`` or ``particle 1 - wall 2``."""

    label: str
    speed: float  # m/s, the estimated largest approach speed
    contact_time: float | None  # s; None when nothing approaches (Hertz at zero speed)
    steps: float | None  # contact_time / timestep


@dataclass(frozen=True)
class SpeedEstimate:
    """The parts of the approach-speed estimate, m/s."""

    pairs: float  # largest relative speed of two particles at the start
    walls: float  # largest speed of a particle along a wall's normal at the start
    wall_shear: float  # largest shearing speed of a wall
    gravity: float  # the speed gravity can add

    @property
    def pair_speed(self) -> float:
        return self.pairs + self.wall_shear + self.gravity

    @property
    def wall_speed(self) -> float:
        return self.walls + self.wall_shear + self.gravity


@dataclass(frozen=True)
class Advice:
    """What the advisor found for one case; ``warnings`` is empty for a good time step
    (records of code ``steps_per_contact`` and ``rayleigh_time``, refmodel.integrate.run_warnings;
    found before the run, so of no step, and of no particle)."""

    case: str
    timestep: float  # s
    speeds: SpeedEstimate
    types: list[TypeAdvice]
    contacts: list[ContactAdvice]
    warnings: list[RunWarning] = field(default_factory=list)
    suggested_timestep: float | None = None  # s, set when there are warnings


def _nice_floor(x: float) -> float:
    """The largest 1, 2 or 5 times a power of ten not above x (> 0)."""
    power = 10.0 ** math.floor(math.log10(x))
    return max(m * power for m in (1.0, 2.0, 5.0) if m * power <= x * (1.0 + 1e-12))


def estimate_speeds(case: Case) -> SpeedEstimate:
    """The approach-speed estimate of the module docstring."""
    bodies = case.bodies
    v = np.array([p.velocity for p in bodies], dtype=float)
    x = np.array([p.position for p in bodies], dtype=float)
    # a speed past 1e154 m/s squares to inf (scipy's pdist then refuses): such speeds
    # in units of the largest component (only they: scaling rounds the last bits)
    top = float(np.abs(v).max()) if len(bodies) else 0.0
    scale = top if top > UNSCALED_SPEED else 1.0
    if len(bodies) < 2:
        pairs = 0.0
    elif len(bodies) <= EXACT_PAIRS_UP_TO:
        pairs = scale * float(pdist(v / scale).max())
    else:
        pairs = scale * float(np.linalg.norm((v.max(axis=0) - v.min(axis=0)) / scale))
    walls = max((float(np.abs(v[:, w.axis]).max()) for w in case.walls), default=0.0)
    shear = max((float(np.linalg.norm(w.velocity)) for w in case.walls), default=0.0)
    g = np.array(case.simulation.gravity, dtype=float)
    g_mag = float(np.linalg.norm(g))
    gain = 0.0
    if g_mag > 0.0:
        down = g / g_mag
        heights = list(x @ down)
        heights += [w.offset * down[w.axis] for w in case.walls if down[w.axis] != 0.0]
        height = max(heights) - min(heights)
        gain = min(g_mag * case.simulation.duration, math.sqrt(2.0 * g_mag * height))
    return SpeedEstimate(pairs=pairs, walls=walls, wall_shear=shear, gravity=gain)


def contact_time(
    case: Case, tables: PropertyTables, m_eff: float, r_eff: float, ti: int, tj: int, speed: float
) -> float | None:
    """The normal model's elastic contact time (s) of 0-based types ti, tj (a particle's
    and a particle's or a wall's), effective mass m_eff (kg) and radius r_eff (m), at
    approach ``speed`` (m/s); None if nothing approaches."""
    model = case.contact.normal_model
    coefficients = {k: float(v) for k, v in model.coefficients(tables, ti, tj).items()}
    return model.contact_time(m_eff, r_eff, speed, **coefficients)


def advise(case: Case, tables: PropertyTables | None = None) -> Advice:
    """Rayleigh times, contact times and steps per contact of ``case``, with warnings
    and a suggested time step when the case's time step is too long. ``tables``: the
    case's (refmodel.case.materials.build_tables), if already built."""
    dt = case.simulation.timestep
    tables = build_tables(case) if tables is None else tables
    bodies = case.bodies
    kind = np.array([p.type for p in bodies])
    radius = np.array([p.radius for p in bodies])
    density = np.array([p.density for p in bodies])
    mat_y = np.array([case.material(t).youngs_modulus for t in kind])
    mat_nu = np.array([case.material(t).poissons_ratio for t in kind])
    t_rayleigh = rayleigh_time(radius, density, mat_y, mat_nu)
    hardness = density**0.4 * radius  # Hertz t_c ~ rho^(2/5) r
    types: list[TypeAdvice] = []
    hardest: dict[int, int] = {}
    for t in sorted(set(kind.tolist())):
        members = np.flatnonzero(kind == t)
        k = int(members[np.argmin(t_rayleigh[members])])
        types.append(TypeAdvice(t, float(radius[k]), float(density[k]), float(t_rayleigh[k])))
        hardest[t] = int(members[np.argmin(hardness[members])])

    speeds = estimate_speeds(case)
    contacts: list[ContactAdvice] = []

    def add(label: str, m_eff: float, r_eff: float, ti: int, tj: int, speed: float) -> None:
        tc = contact_time(case, tables, m_eff, r_eff, ti - 1, tj - 1, speed)
        contacts.append(ContactAdvice(label, speed, tc, None if tc is None else tc / dt))

    def mass(k: int) -> float:
        return sphere_mass(2.0 * float(radius[k]), float(density[k]))

    particle_types = sorted(hardest)
    if len(bodies) > 1:
        for a, ti in enumerate(particle_types):
            for tj in particle_types[a:]:
                i, j = hardest[ti], hardest[tj]
                if i == j and np.count_nonzero(kind == ti) < 2:
                    continue  # a type with one particle has no pair of its own
                add(
                    f"particles {ti}-{tj}",
                    analytic.effective(mass(i), mass(j)),
                    analytic.effective(float(radius[i]), float(radius[j])),
                    ti,
                    tj,
                    speeds.pair_speed,
                )
    for tw in sorted({w.type for w in case.walls}):
        for ti in particle_types:
            i = hardest[ti]
            add(f"particle {ti} - wall {tw}", mass(i), float(radius[i]), ti, tw, speeds.wall_speed)

    warnings: list[RunWarning] = []
    timed = [c for c in contacts if c.contact_time is not None and c.steps is not None]
    shortest = min(timed, key=lambda c: c.steps or 0.0, default=None)
    if (
        shortest is not None
        and shortest.steps is not None
        and (shortest.steps < MIN_STEPS_PER_CONTACT)
    ):
        message = (
            f"contact {shortest.label}: about {shortest.steps:.0f} time steps per contact "
            f"(elastic contact time {shortest.contact_time:.3g} s at {shortest.speed:.3g} m/s), "
            f"fewer than {MIN_STEPS_PER_CONTACT}"
        )
        warnings.append(RunWarning("steps_per_contact", None, None, message))
    rayleigh = min(types, key=lambda t: t.rayleigh_time)
    if dt > MAX_RAYLEIGH_FRACTION * rayleigh.rayleigh_time:
        message = (
            f"simulation.timestep {dt:.3g} s is {dt / rayleigh.rayleigh_time:.0%} of the "
            f"Rayleigh time {rayleigh.rayleigh_time:.3g} s of particle type {rayleigh.type}, "
            f"more than {MAX_RAYLEIGH_FRACTION:.0%}"
        )
        warnings.append(RunWarning("rayleigh_time", None, None, message))
    suggested = None
    if warnings:
        bound = SUGGESTED_RAYLEIGH_FRACTION * rayleigh.rayleigh_time
        if shortest is not None and shortest.contact_time is not None:
            bound = min(bound, shortest.contact_time / SUGGESTED_STEPS_PER_CONTACT)
        suggested = _nice_floor(bound)
    return Advice(case.name, dt, speeds, types, contacts, warnings, suggested)


def with_advice(result: Result, advice: Advice) -> Result:
    """``result`` with ``advice``'s warnings in front of its own (``Result.warnings``):
    what a run of a case is told before it starts travels with its numbers. Whoever
    runs a case for a user calls this once (refmodel.study.runs)."""
    result.warnings[:0] = advice.warnings
    return result
