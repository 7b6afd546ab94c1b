"""Per-particle wear accounting: what each particle may still lose, and its totals.

A step's erosion and abrasion requests of all contacts are summed per particle,
then capped (``wear.clamp``). The cap of a particle is the smallest of: its
whole volume (1), its attritionLimit (times its initial coating under
coatingAttrition), its coating (coatingAttrition), its species mass over its
initial mass (coatingSpeciesName). Under coatingAttrition a particle at or above
its type's maxMoisture (when that is > 0) loses nothing. See docs/model.md R6-R14.

Arrays exist only for the stages that run: a scene without erosion has no
erosive totals, one without heating no heating arrays (the stepper's :class:`Ledger`
keeps every total as a row of one array, and gives the states only the rows of theirs).

The running totals (attrition, its erosive and abrasive parts, frictional heat) are
compensated (Kahan) sums of the per-step increments: a plain running sum of a
steady increment loses about one rounding per step, 1e-10 of the total over a
million steps; the compensated sum stays within two roundings of the exact sum of
the increments. The add-on's fix attrition/step sums the same way.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from refmodel.case.pipeline import Pipeline
from refmodel.case.scene import Particles, Scene
from refmodel.wear.laws import clamp

Array = NDArray[np.float64]


def kahan_add(total: Array, carry: Array, increment: Array) -> None:
    """``total += increment`` in place, with Kahan's compensation ``carry`` (the low
    part lost so far, negated), also updated in place."""
    y = increment - carry
    t = total + y
    carry[...] = (t - total) - y
    total[...] = t


@dataclass
class WearState:
    """Per-particle totals, as volume fractions of the initial volume; ``None`` where
    the stage does not run."""

    attrition: Array
    flux: Array  # 1/s, this step's loss / dt
    cap: Array  # the most each particle may lose
    allowed: NDArray[np.bool_] | None  # coatingAttrition's moisture gate
    erosive: Array | None
    abrasive: Array | None
    #: Kahan compensation of attrition, erosive and abrasive (rows 0, 1, 2)
    carry: Array = field(default_factory=lambda: np.zeros((3, 0)))

    def __post_init__(self) -> None:
        if self.carry.shape != (3, len(self.attrition)):
            self.carry = np.zeros((3, len(self.attrition)))

    @classmethod
    def for_scene(cls, scene: Scene, pipe: Pipeline) -> WearState | None:
        if not pipe.wear:
            return None
        n = scene.particles.n
        return cls(
            attrition=np.zeros(n),
            flux=np.zeros(n),
            cap=_cap(scene, pipe),
            allowed=_moisture_gate(scene) if pipe.active("coating") else None,
            erosive=np.zeros(n) if pipe.active("erosion") else None,
            abrasive=np.zeros(n) if pipe.active("abrasion") else None,
        )

    def apply(self, requested_e: Array | None, requested_a: Array | None, dt: float) -> None:
        """Grant this step's per-particle requests within the caps; the step is ``dt`` s."""
        self.flux = self.grant(requested_e, requested_a) / dt

    def grant(self, requested_e: Array | None, requested_a: Array | None) -> Array:
        """Grant per-particle erosive and abrasive requests (None: none) within the caps
        and the moisture gate, add them to the totals; the granted total per particle."""
        zeros = np.zeros_like(self.attrition)
        e = zeros if requested_e is None else requested_e
        a = zeros if requested_a is None else requested_a
        if self.allowed is not None:
            e = e * self.allowed
            a = a * self.allowed
        granted = clamp(e, a, self.attrition, self.cap)
        step = granted.erosive + granted.abrasive
        kahan_add(self.attrition, self.carry[0], step)
        # a capped particle lands exactly on its cap (granted.total), nothing left over
        np.copyto(self.attrition, granted.total, where=granted.limited)
        self.carry[0, granted.limited] = 0.0
        if self.erosive is not None:
            kahan_add(self.erosive, self.carry[1], granted.erosive)
        if self.abrasive is not None:
            kahan_add(self.abrasive, self.carry[2], granted.abrasive)
        return step

    def room(self) -> Array:
        """What each particle may still lose (volume fraction): 0 under the moisture gate
        and within a rounding (1e-14) of the cap."""
        room = self.cap - self.attrition
        room = np.where(room > 1e-14 * self.cap, room, 0.0)
        return room if self.allowed is None else room * self.allowed


@dataclass
class HeatingState:
    """Frictional heating per particle (heating_tangential_history)."""

    power: Array  # W, this step
    heat: Array  # J, cumulative
    carry: Array = field(default_factory=lambda: np.zeros(0))  # Kahan compensation of heat

    def __post_init__(self) -> None:
        if self.carry.shape != self.heat.shape:
            self.carry = np.zeros_like(self.heat)

    @classmethod
    def for_scene(cls, scene: Scene, pipe: Pipeline) -> HeatingState | None:
        if not pipe.active("heating"):
            return None
        n = scene.particles.n
        return cls(power=np.zeros(n), heat=np.zeros(n))

    def apply(self, power: Array, dt: float) -> None:
        self.power = power
        kahan_add(self.heat, self.carry, power * dt)


def _cap(scene: Scene, pipe: Pipeline) -> Array:
    p, t = scene.particles, scene.tables
    cap = np.ones(p.n)  # no particle loses more than its whole volume
    coating = pipe.active("coating")
    if pipe.active("attrition_limit"):
        limit = t.attrition_limit[p.type]
        cap = np.minimum(cap, limit * p.coating0 if coating else limit)
    if coating:
        cap = np.minimum(cap, p.coating0)
    if pipe.active("species"):
        cap = np.minimum(cap, p.species0 / p.mass0)
    return cap


def _moisture_gate(scene: Scene) -> NDArray[np.bool_]:
    p, t = scene.particles, scene.tables
    max_moisture = t.max_moisture[p.type]
    return np.asarray((max_moisture <= 0.0) | (p.surface_liquid < max_moisture))


def follow_attrition(
    particles: Particles, attrition: Array, mass_change: bool, size_change: bool
) -> None:
    """changeParticleMass / changeParticleSize (R14): each particle's mass and radius
    from its attrition ``a`` (volume fraction of the initial volume), ``m = m0 (1 - a)``
    and ``r = r0 (1 - a)^(1/3)``, in place."""
    p, left = particles, 1.0 - attrition
    if size_change:
        p.radius = p.radius0 * np.cbrt(left)
    if mass_change:
        p.mass = p.mass0 * left  # mass_after


def coating_left(coating0: Any, attrition: Any) -> Any:
    """The coating left (a fraction of the particle's volume) once ``attrition`` is
    lost: the starting coating less the attrition, never below 0 (coatingAttrition)."""
    return np.maximum(coating0 - attrition, 0.0)


def species_left(species0: Any, attrition: Any, mass0: Any) -> Any:
    """kg of the coatingSpeciesName species left once ``attrition`` (a fraction of the
    starting mass ``mass0``, kg) is lost, never below 0."""
    return np.maximum(species0 - attrition * mass0, 0.0)


def mass_after(mass0: Any, attrition: Any) -> Any:
    """kg: changeParticleMass's mass ``m0 (1 - a)`` of initial mass ``mass0`` (kg) after
    attrition ``a``, on arrays or floats."""
    return mass0 * (1.0 - attrition)


def radius_change(r0: float, a_from: float, a_to: float, cbrt_from: float) -> tuple[float, float]:
    """The law of :func:`follow_attrition` on Python floats, for the converged mode: the
    change (m) of the radius ``r0 (1 - a)^(1/3)`` from attrition ``a_from`` (whose cube
    root of 1 - a_from is ``cbrt_from``) to ``a_to``, free of cancellation, and the
    rate dr/da (m) at ``a_to``. Held to follow_attrition by
    tests/refmodel/contact/test_law_forms.py."""
    x = (1.0 - a_to) ** (1.0 / 3.0)
    z = cbrt_from
    return r0 * (a_from - a_to) / (x * x + x * z + z * z), -r0 * x / (3.0 * (1.0 - a_to))


def _same_bits(a: Array, b: Array) -> bool:
    """Whether two float arrays hold the same bits (-0.0 is not 0.0)."""
    return bool(np.array_equal(a.view(np.int64), b.view(np.int64)))


class Ledger:
    """The stepper's accounting of one step, in few array operations: the requests of
    every contact summed per particle by one ``np.bincount``, granted within the caps
    and added to the totals by one compensated sum over all totals at once.

    The totals live in one (4, N) array, rows attrition, erosive, abrasive, heat (J);
    ``wear`` and ``heating`` (the states the results read) hold views of its rows, so a
    row of a stage that does not run is kept (zeros) but never read. The arithmetic is
    :meth:`WearState.grant`'s and :meth:`HeatingState.apply`'s, operation for operation.
    """

    #: rows of the requests summed per particle (:meth:`settle`'s ``requests``)
    EROSIVE, ABRASIVE, POWER = 1, 2, 4
    ROWS = 5

    def __init__(self, scene: Scene, pipe: Pipeline) -> None:
        n = scene.particles.n
        self.n, self.dt = n, scene.dt
        self.totals, self.carry = np.zeros((4, n)), np.zeros((4, n))
        self._y, self._t = np.empty((4, n)), np.empty((4, n))
        wear = WearState.for_scene(scene, pipe)
        if wear is not None:
            wear.attrition = self.totals[0]
            wear.erosive = None if wear.erosive is None else self.totals[1]
            wear.abrasive = None if wear.abrasive is None else self.totals[2]
            wear.carry = self.carry[:3]
        self.wear = wear
        heating = HeatingState.for_scene(scene, pipe)
        if heating is not None:
            heating.heat, heating.carry = self.totals[3], self.carry[3]
        self.heating = heating
        self.attrition_changed = False
        #: whether a step without requests leaves every total and carry as it is
        self.settled = False

    def settle(self, index: NDArray[np.intp], values: Array) -> None:
        """Sum this step's requests ``values`` per flat ``index`` (row * N + particle,
        rows EROSIVE, ABRASIVE, POWER; in the order the contacts made them), grant them
        within the caps and add them, and the heat, to the totals."""
        n, w = self.n, self.wear
        if self.settled and not len(index):
            # nothing requested, and the sums at a fixed point: no total moves, the flux
            # and the power stay the zeros of the last step
            self.attrition_changed = False
            return
        before = None if len(index) else (self.totals.copy(), self.carry.copy())
        summed = np.bincount(index, weights=values, minlength=self.ROWS * n)
        d = summed.astype(np.float64, copy=False).reshape(self.ROWS, n)  # none: int zeros
        if w is not None:
            if w.allowed is not None:
                d[1:3] *= w.allowed
            step = np.add(d[1], d[2], out=d[0])  # the request, granted whole if it fits
            room = np.maximum(w.cap - w.attrition, 0.0)
            over = step > room
            limited = bool(np.count_nonzero(over))
            if limited:  # wear.clamp's arithmetic: scaled so that the total lands on the cap
                scale = np.divide(room, step, out=np.ones(n), where=over)
                d[1:3] *= scale
                np.add(d[1], d[2], out=step)
                on_cap = np.maximum(w.cap, w.attrition)
        np.multiply(d[4], self.dt, out=d[3])  # heat = power dt
        # kahan_add on the four totals at once
        y = np.subtract(d[:4], self.carry, out=self._y)
        t = np.add(self.totals, y, out=self._t)
        np.subtract(t, self.totals, out=self.carry)
        self.carry -= y
        #: whether a particle's attrition moved this step (mass and size follow it)
        self.attrition_changed = w is not None and (
            limited or bool(np.count_nonzero(t[0] != w.attrition))
        )
        if before is not None:  # nothing requested: the same again next time?
            self.settled = _same_bits(t, before[0]) and _same_bits(self.carry, before[1])
        else:
            self.settled = False
        self.totals[...] = t
        if w is not None:
            if limited:
                # a capped particle lands exactly on its cap, nothing left over
                np.copyto(w.attrition, on_cap, where=over)
                self.carry[0, over] = 0.0
            w.flux = d[0] / self.dt
        if self.heating is not None:
            self.heating.power = d[4]
