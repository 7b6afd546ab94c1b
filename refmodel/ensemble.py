"""Ensembles: many independent small scenes (members) run together.

A member is a valid case of one or two particles (a sphere and its walls, or two
spheres). :func:`run_members` runs a list of them and gives, for each, what the same
case run alone gives: its final state and wear, and the outcome of its first contact
(refmodel.outcome), bit for bit.

Units: SI throughout.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from . import modes
from .case import Case
from .integrate import Result, run_case
from .outcome import ContactOutcome, measure

Array = NDArray[np.float64]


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


def member_result(result: Result, outcome: ContactOutcome | None, why: str | None) -> MemberResult:
    """A MemberResult from a run of the member alone."""
    p = result.scene.particles
    return MemberResult(
        x=p.x.copy(),
        v=p.v.copy(),
        omega=p.omega.copy(),
        radius=p.radius.copy(),
        mass=p.mass.copy(),
        attrition=result.attrition.copy(),
        erosive=result.erosive.copy(),
        abrasive=result.abrasive.copy(),
        coating=result.coating.copy(),
        species_mass=result.species_mass.copy(),
        heat=result.heat.copy(),
        outcome=outcome,
        no_contact=why,
    )


def run_alone(case: Case, mode: str = modes.DEFAULT) -> MemberResult:
    """The member run by itself, the definition an ensemble run must equal."""
    result = run_case(case, mode=mode, trace=True)
    try:
        return member_result(result, measure(result), None)
    except ValueError as err:  # no contact in the run
        return member_result(result, None, str(err))


def run_members(
    cases: Sequence[Case],
    mode: str = modes.DEFAULT,
    progress: Callable[[int, int], None] | None = None,
) -> list[MemberResult]:
    """Run every member; ``progress(done, total)`` counts members."""
    out = []
    for k, case in enumerate(cases):
        out.append(run_alone(case, mode))
        if progress is not None:
            progress(k + 1, len(cases))
    return out
