"""What a run says about its own numbers: the warning records that travel with them
(:class:`RunWarning`, their codes in one table, :data:`WARNINGS`) and the refusal of a
run that cannot be physics (:class:`UnresolvedRun`).

A warning is a record: a short stable ``code`` (a key of :data:`WARNINGS`), the
particle it concerns (its id, as summary.json gives it; None for the whole case), the
step it was found at (None for a warning found before the run: the time-step advisor's)
and a message for people. The run-time checks (refmodel.integrate.resolution) and the
advisor (refmodel.study.advisor) make them; a run's :class:`Result` holds them
(``Result.warnings``), and summary.json, the service's answers, a sweep's csv and a
check's report carry them. docs/model.md, "Warnings", is the table below for users.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from refmodel.case.errors import CaseError


@dataclass(frozen=True)
class WarningKind:
    """One code of :data:`WARNINGS`: when it is raised and what it means for the result."""

    code: str
    raised: str
    means: str


#: Every warning code, in the order of docs/model.md's table.
WARNINGS: dict[str, WarningKind] = {
    k.code: k
    for k in (
        WarningKind(
            "steps_per_contact",
            "before the run: the elastic contact time at the largest approach speed the "
            "case can reach is fewer than 50 time steps (refmodel.study.advisor)",
            "a contact is resolved by few steps: restitution, duration and wear carry a "
            "time-step error of more than a few per cent",
        ),
        WarningKind(
            "rayleigh_time",
            "before the run: the time step is above 0.2 of the smallest Rayleigh time",
            "the step is longer than explicit DEM commonly allows; results may depend on it",
        ),
        WarningKind(
            "contact_too_stiff",
            "during the run: a contact's omega dt exceeds 1 (omega^2 = k / m*)",
            "that contact's forces and energy are not resolved (from omega dt = 2 the step "
            "is unstable): the numbers are not the model's",
        ),
        WarningKind(
            "small_strain",
            "during the run: an overlap exceeds 0.25 of the smaller radius",
            "beyond the small-strain Hertz law: the model is applied outside its range, and "
            "from one radius a sphere passes through a wall",
        ),
        WarningKind(
            "tunnelling",
            "during a run that allows it (attrition check --allow-unresolved, "
            "allow_unresolved=True): a particle moves more than its radius "
            "in one step; every other run is refused instead",
            "contacts can be skipped: the particle may pass through a wall or a partner. "
            "Only parity with a production engine is meaningful, not the physics",
        ),
    )
}


@dataclass(frozen=True)
class RunWarning:
    """One warning of a run: ``code`` (a key of :data:`WARNINGS`), ``particle`` (its id,
    or None), ``step`` (or None: found before the run) and ``message``."""

    code: str
    particle: int | None
    step: int | None
    message: str

    def __post_init__(self) -> None:
        if self.code not in WARNINGS:
            raise ValueError(f"unknown warning code {self.code!r}; known: {', '.join(WARNINGS)}")

    def record(self) -> dict[str, Any]:
        """The JSON-ready record (code, particle, step, message)."""
        return asdict(self)


def codes(warnings: list[RunWarning] | tuple[RunWarning, ...]) -> str:
    """The codes of ``warnings`` joined by ``;``, each once, in order ("" for none): the
    ``warnings`` cell of a sweep's csv."""
    return ";".join(dict.fromkeys(w.code for w in warnings))


class UnresolvedRun(CaseError):
    """A run refused because its numbers cannot be physics: a particle that moves more
    than its radius in one step, or a value that became non-finite.

    ``loc``: the case field to blame, as a pydantic location (``("particles", 0,
    "velocity")`` for a start already too fast, ``("simulation", "timestep")``
    otherwise); ``particle`` the particle's id (None for a value of the whole run),
    ``step`` the step, ``quantity`` what was wrong (``motion`` or the non-finite
    quantity's name), ``member`` the ensemble member (None alone)."""

    def __init__(
        self,
        message: str,
        loc: tuple[str | int, ...],
        quantity: str,
        particle: int | None = None,
        step: int | None = None,
        member: int | None = None,
    ) -> None:
        super().__init__(message)
        self.loc, self.quantity = loc, quantity
        self.particle, self.step, self.member = particle, step, member
