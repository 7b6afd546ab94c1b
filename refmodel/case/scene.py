"""A validated case turned into arrays: the particles' state, the walls, the tables.

Units: m, s, kg. Particle indices are 0-based in the order of the case file;
``ids`` keeps the LIGGGHTS atom IDs (1-based).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from refmodel.case.fields import sphere_mass
from refmodel.case.materials import build_tables
from refmodel.case.model import Case
from refmodel.contact.properties import PropertyTables

Array = NDArray[np.float64]
Index = NDArray[np.intp]


@dataclass
class Particles:
    """Per-particle state (N rows). ``x``, ``v``, ``omega`` change every step."""

    ids: NDArray[np.int64]
    type: Index  # 0-based atom type
    x: Array  # (N, 3) m
    v: Array  # (N, 3) m/s
    omega: Array  # (N, 3) rad/s
    radius: Array  # m
    mass: Array  # kg
    density: Array  # kg/m^3, the material density, not changed by wear
    radius0: Array  # m, initial
    mass0: Array  # kg, initial
    coating0: Array  # coating volume / particle volume, initial
    surface_liquid: Array  # surfaceLiquidContent
    species0: Array  # kg of the coating species, initial (0 without one)

    @property
    def n(self) -> int:
        return len(self.ids)


@dataclass
class Walls:
    """Plane walls: ``axis`` 0/1/2 for x/y/z plane, ``offset`` in m, 0-based ``type``,
    in-plane ``velocity`` in m/s."""

    axis: Index
    offset: Array
    type: Index
    velocity: Array  # (W, 3) m/s, in-plane

    @property
    def n(self) -> int:
        return len(self.axis)


@dataclass
class Scene:
    """Everything the integrator needs, derived once from a case."""

    case: Case
    particles: Particles
    walls: Walls
    tables: PropertyTables
    dt: float
    steps: int
    gravity: Array
    output_every: int
    skin: float  # m, of the neighbour list


def build_scene(case: Case) -> Scene:
    """Arrays for ``case``."""
    ps = case.bodies
    radius = np.array([p.radius for p in ps])
    density = np.array([p.density for p in ps])
    mass = np.array([sphere_mass(p.diameter, p.density) for p in ps])
    coating0 = np.array([case.initial_coating(k) for k in range(len(ps))])
    species = case.contact.settings.coating_species_name
    species0 = np.array([p.species_mass.get(species, 0.0) if species else 0.0 for p in ps])
    ids = np.array([p.id if p.id is not None else k + 1 for k, p in enumerate(ps)], dtype=np.int64)
    particles = Particles(
        ids=ids,
        type=np.array([p.type - 1 for p in ps], dtype=np.intp),
        x=np.array([p.position for p in ps], dtype=float),
        v=np.array([p.velocity for p in ps], dtype=float),
        omega=np.array([p.omega for p in ps], dtype=float),
        radius=radius,
        mass=mass,
        density=density,
        radius0=radius.copy(),
        mass0=mass.copy(),
        coating0=coating0,
        surface_liquid=np.array([p.surface_liquid_content or 0.0 for p in ps]),
        species0=species0,
    )
    walls = Walls(
        axis=np.array([w.axis for w in case.walls], dtype=np.intp),
        offset=np.array([w.offset for w in case.walls], dtype=float),
        type=np.array([w.type - 1 for w in case.walls], dtype=np.intp),
        velocity=np.array([w.velocity for w in case.walls], dtype=float).reshape(-1, 3),
    )
    sim = case.simulation
    return Scene(
        case=case,
        particles=particles,
        walls=walls,
        tables=build_tables(case),
        dt=sim.timestep,
        steps=sim.steps,
        gravity=np.array(sim.gravity, dtype=float),
        output_every=sim.output_every,
        skin=case.skin,
    )
