"""What a converged solve keeps while it runs and reports at the end: the first
contact's record, the run's wear, and the outcome built from them. Units: SI.

Outcome: the first contact's restitution ``-v_n(end)/v_n(start)`` and tangential
restitution ``(vtr(end) . vtr(start)) / |vtr(start)|^2`` (signed, along the incoming
direction); nan where the contact has no end before the end time or no incoming
value. A first contact still open at the end time has duration ``T - t_start``; a
scene without contact has duration 0 and max overlap 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from refmodel.case.scene import Scene
from refmodel.integrate.converged.flight import Flight
from refmodel.integrate.outcome import ContactOutcome
from refmodel.wear.accounting import WearState, follow_attrition

Array = NDArray[np.float64]


@dataclass
class FirstContact:
    """What the outcome reports of the first contact (SI)."""

    t_start: float
    vn_start: float
    vtr_start: Array
    t_end: float = math.nan
    vn_end: float = math.nan
    vtr_end: Array | None = None
    max_overlap: float = 0.0


@dataclass
class RunWear:
    """The run's wear: refmodel.wear.accounting's per-particle state (caps, moisture
    gate, compensated totals), read and granted one contact's bodies at a time."""

    state: WearState | None
    n: int

    def grant(
        self, bodies: list[int], erosive: Array | float = 0.0, abrasive: Array | float = 0.0
    ) -> None:
        """Grant requests (volume fractions) to ``bodies``: erosive and abrasive, one
        value for all or one a body."""
        if self.state is None:
            return
        e, a = np.zeros(self.n), np.zeros(self.n)
        e[bodies], a[bodies] = erosive, abrasive
        self.state.grant(e, a)

    def attrition(self, k: int) -> float:
        return 0.0 if self.state is None else float(self.state.attrition[k])

    def room(self, k: int) -> float:
        """What particle ``k`` may still lose (WearState.room)."""
        return 0.0 if self.state is None else float(self.state.room()[k])

    def of_contact(self, involved: list[int]) -> tuple[tuple[float, float], tuple[float, float]]:
        """The attrition and the room of a contact's bodies ``involved`` (i, j; a wall's
        contact: i for both)."""
        i, j = involved[0], involved[-1]
        return (self.attrition(i), self.attrition(j)), (self.room(i), self.room(j))

    def totals(self, name: str) -> Array:
        """Per-particle ``attrition``, ``erosive`` or ``abrasive`` (zeros where that
        stage did not run)."""
        value = None if self.state is None else getattr(self.state, name)
        return np.zeros(self.n) if value is None else value.copy()

    def follow(self, scene: Scene, *, mass_change: bool, size_change: bool) -> None:
        """Mass and radius from the attrition, as the stepper at the end of a step."""
        if self.state is not None:
            follow_attrition(
                scene.particles,
                self.state.attrition,
                mass_change=mass_change,
                size_change=size_change,
            )


def outcome(flight: Flight, first: FirstContact | None, wear: RunWear, n: int) -> ContactOutcome:
    """The outcome of a run that ended in state ``flight``."""
    nan = math.nan
    if first is None:
        restitution = tangential = nan
        duration = overlap = 0.0
    else:
        duration = first.t_end - first.t_start
        overlap = first.max_overlap
        if first.vtr_end is None or first.vn_start == 0.0:
            restitution = nan
        else:
            restitution = -first.vn_end / first.vn_start
        v_in = float(first.vtr_start @ first.vtr_start)
        scale = first.vn_start * first.vn_start + v_in
        if first.vtr_end is None or v_in <= 1e-24 * scale:
            tangential = nan
        else:
            tangential = float(first.vtr_end @ first.vtr_start) / v_in
    return ContactOutcome(
        velocity=flight.v.copy(),
        omega=flight.w.copy(),
        restitution=restitution,
        tangential_restitution=tangential,
        contact_duration=duration,
        max_overlap=overlap,
        xi_erosive=wear.totals("erosive"),
        xi_abrasive=wear.totals("abrasive"),
        attrition=wear.totals("attrition"),
    )
