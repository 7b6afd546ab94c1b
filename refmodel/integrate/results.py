"""What a run of the stepper produces (:class:`Result`): its samples, every step's state
when traced, the erosion events and the per-contact diagnostics. Units: SI."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from refmodel.case.pipeline import Pipeline
from refmodel.case.scene import Scene
from refmodel.integrate.run_warnings import RunWarning
from refmodel.wear.accounting import HeatingState, WearState, coating_left, species_left

Array = NDArray[np.float64]
Index = NDArray[np.intp]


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
    """Every step's state, for measuring a few-body run
    (:func:`refmodel.integrate.outcome.measure`): ``step`` (S,), ``x`` m, ``v`` m/s,
    ``omega`` rad/s, ``radius`` m, each (S, N[, 3]), from the set-up (step 0) to the last
    step; velocities at full steps."""

    step: NDArray[np.int64]
    x: Array
    v: Array
    omega: Array
    radius: Array


@dataclass
class Diagnostics:
    """Per candidate contact (pairs, then walls): steps in contact and largest overlap (m).

    With a neighbour list they follow a candidate across rebuilds while it stays a
    candidate."""

    contact_steps: NDArray[np.int64]
    max_overlap: Array


#: The Result property (and MemberResult field, refmodel.integrate.ensemble) of a
#: per-particle output, where it is named otherwise.
RESULT_ARRAYS = {
    "attrition_erosive": "erosive",
    "attrition_abrasive": "abrasive",
    "frictionalHeat": "heat",
}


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
    #: what the run found about its own numbers (refmodel.integrate.run_warnings), in
    #: order; the time-step advisor's come first where a case was run with its advice
    warnings: list[RunWarning] = field(default_factory=list)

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
        return coating_left(p.coating0, self.attrition)

    @property
    def species_mass(self) -> Array:
        """kg of the coating species left (coatingSpeciesName)."""
        p = self.scene.particles
        return species_left(p.species0, self.attrition, p.mass0)

    @property
    def contact_steps(self) -> NDArray[np.int64]:
        assert self.diagnostics is not None, "run with diagnostics=True"
        return self.diagnostics.contact_steps

    @property
    def max_overlap(self) -> Array:
        assert self.diagnostics is not None, "run with diagnostics=True"
        return self.diagnostics.max_overlap
