"""What a sweep must give: a sweep file's ``[[expect]]`` entries, each a closed form
(refmodel.closed_forms) or the converged mode (refmodel.converged) that every member it
applies to is held to.

An entry names a quantity of the ``[[expect]]`` vocabulary that a member gives (a
particle's state or wear at the end of the run, or its first contact's outcome), what
it is held to (``closed_form = NAME``, or ``converged = true``: the member solved again
by the converged mode, the independent solution where no closed form exists), a
relative tolerance and an absolute floor, and how many members it must at least apply
to (a closed form that does not apply to a member, say the gross-sliding form to a
sticking impact, skips it; so does a member the converged mode refuses, or one where it
gives no number, as the tangential restitution of a head-on impact). The expected values
of a block of members are computed once (:func:`expected_values`) and held against every
engine's. The same entries are checked on
the reference's ensemble (``attrition sweep``) and on an engine's (``attrition check
--sweep``), from what each gives: an engine that dumps the last step only gives the
state and the wear, not the first contact's outcome. docs/sweeps.md.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from refmodel.case.expectations import EXPECT_QUANTITIES
from refmodel.case.model import Case
from refmodel.integrate.converged import UnsupportedCase
from refmodel.integrate.ensemble import MEMBER_ARRAYS, MemberResult
from refmodel.integrate.results import RESULT_ARRAYS
from refmodel.study.closed_forms import CLOSED_FORMS, NotApplicable, evaluate
from refmodel.study.expect import AXIS, Converged, solve_converged

#: keys of an ``[[expect]]`` table of a sweep file
KEYS = (
    "quantity",
    "particle",
    "closed_form",
    "converged",
    "tolerance",
    "floor",
    "at_least",
    "note",
)
#: the label of an entry held to the converged mode
CONVERGED = "converged mode"


class SweepExpectError(ValueError):
    """A bad ``[[expect]]`` table of a sweep file; names the entry, the key and why."""


@dataclass(frozen=True)
class SweepExpectation:
    """One entry: ``quantity`` of ``particle`` (1-based, in the case's order; None for
    a first-contact quantity) equals ``closed_form`` (None: the converged mode's value of
    the member) within max(tolerance |value|, floor), on at least ``at_least`` members."""

    quantity: str
    particle: int | None
    closed_form: str | None
    tolerance: float
    floor: float = 0.0
    at_least: int = 1
    note: str = ""

    @property
    def label(self) -> str:
        of = f" of particle {self.particle}" if self.particle is not None else ""
        return f"{self.quantity}{of} = {self.closed_form or CONVERGED}"

    def allowed(self, value: float) -> float:
        """The largest |got - value| that passes, in the quantity's unit."""
        return max(self.tolerance * abs(value), self.floor)

    def table(self) -> dict[str, Any]:
        """The entry as a sweep file's table."""
        out: dict[str, Any] = {"quantity": self.quantity}
        if self.closed_form is None:
            out["converged"] = True
        else:
            out["closed_form"] = self.closed_form
        if self.particle is not None:
            out["particle"] = self.particle
        out.update(tolerance=self.tolerance, floor=self.floor, at_least=self.at_least)
        return out


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _held_to(where: str, table: dict[str, Any], quantity: str) -> str | None:
    """The closed form's name an entry is held to, or None for the converged mode."""
    converged = table.get("converged", False)
    if not isinstance(converged, bool):
        raise SweepExpectError(f"{where}.converged: must be true or false")
    name = table.get("closed_form")
    if converged:
        if name is not None:
            raise SweepExpectError(f"{where}: give closed_form or converged = true, not both")
        if not EXPECT_QUANTITIES[quantity].converged:
            raise SweepExpectError(f"{where}.converged: the converged mode gives no {quantity}")
        return None
    if name not in CLOSED_FORMS:
        raise SweepExpectError(
            f"{where}.closed_form: {name!r} is not one of {', '.join(sorted(CLOSED_FORMS))} "
            "(or give converged = true)"
        )
    if quantity not in CLOSED_FORMS[name].quantities:
        gives = ", ".join(sorted(CLOSED_FORMS[name].quantities))
        raise SweepExpectError(f"{where}.closed_form: {name} gives {gives}, not {quantity}")
    return str(name)


def parse_expect(source: str, k: int, table: Any) -> SweepExpectation:
    """Entry ``k`` of the ``[[expect]]`` tables of sweep file ``source``."""
    where = f"{source}: expect[{k}]"
    if not isinstance(table, dict):
        raise SweepExpectError(f"{where}: must be a table ({', '.join(KEYS)})")
    unknown = sorted(set(table) - set(KEYS))
    if unknown:
        raise SweepExpectError(f"{where}.{unknown[0]}: unknown key (known: {', '.join(KEYS)})")
    quantity = table.get("quantity")
    q = EXPECT_QUANTITIES.get(quantity) if isinstance(quantity, str) else None
    if q is None or q.of == "scene" or not isinstance(quantity, str):
        raise SweepExpectError(
            f"{where}.quantity: {quantity!r} is not a particle or first-contact quantity of "
            "the [[expect]] vocabulary (cases/README.md)"
        )
    particle = table.get("particle")
    if q.of == "particle":
        if not (isinstance(particle, int) and not isinstance(particle, bool) and particle >= 1):
            raise SweepExpectError(f"{where}.particle: required for {quantity}, 1 or 2")
    elif particle is not None:
        raise SweepExpectError(f"{where}.particle: {quantity} is of the first contact, no particle")
    name = _held_to(where, table, quantity)
    numbers = {}
    for key, default in (("tolerance", None), ("floor", 0.0), ("at_least", 1)):
        value = table.get(key, default)
        if value is None or not _number(value) or value < 0:
            raise SweepExpectError(f"{where}.{key}: must be a number >= 0")
        numbers[key] = value
    if not float(numbers["at_least"]).is_integer() or numbers["at_least"] < 1:
        raise SweepExpectError(f"{where}.at_least: must be a whole number >= 1")
    note = table.get("note", "")
    if not isinstance(note, str):
        raise SweepExpectError(f"{where}.note: must be text")
    return SweepExpectation(
        quantity=quantity,
        particle=particle,
        closed_form=name,
        tolerance=float(numbers["tolerance"]),
        floor=float(numbers["floor"]),
        at_least=int(numbers["at_least"]),
        note=note,
    )


def reference_value(result: MemberResult, quantity: str, k: int | None) -> float | None:
    """``quantity`` of body index ``k`` (None: of the first contact) in a member's
    result; None where it has none (no contact, or a contact that had not ended)."""
    if k is None:
        if result.outcome is None:
            return None
        return float(getattr(result.outcome, quantity))
    if quantity in MEMBER_ARRAYS:
        return float(getattr(result, RESULT_ARRAYS.get(quantity, quantity))[k])
    for prefix, array in (("omega", result.omega), ("v", result.v), ("", result.x)):
        if quantity.startswith(prefix) and quantity[len(prefix) :] in AXIS:
            return float(array[k, AXIS[quantity[len(prefix) :]]])
    raise ValueError(f"a member gives no {quantity}")


def reference_values(
    results: Sequence[MemberResult],
) -> Callable[[int, str, int | None], float | None]:
    """What the reference gives of a chunk's members (:func:`reference_value` of
    ``results[position]``), as :func:`check_expectations` asks for it."""

    def value(n: int, quantity: str, k: int | None) -> float | None:
        return reference_value(results[n], quantity, k)

    return value


@dataclass
class ExpectCheck:
    """One entry over the members: the worst member and how many it applied to."""

    expectation: SweepExpectation
    applied: int = 0
    failed: list[int] = field(default_factory=list)  # member indices
    unavailable: int = 0  # members whose engine does not give the quantity
    worst: float = 0.0  # the largest |got - value| / allowed
    worst_member: int | None = None
    first_failure: str | None = None

    @property
    def passed(self) -> bool:
        """No member fails, and the closed form applies to enough members (those whose
        engine does not give the quantity count: the form applies, the engine is mute)."""
        return not self.failed and self.applied + self.unavailable >= self.expectation.at_least

    def record(self) -> dict[str, Any]:
        """The check as sweep.json holds it."""
        return {
            **self.expectation.table(),
            "passed": self.passed,
            "applied": self.applied,
            "unavailable": self.unavailable,
            "failed": len(self.failed),
            "worst": self.worst,
            "worst_member": self.worst_member,
            "first_failure": self.first_failure,
        }


#: per entry, per member of a block: the value it is held to, None where it does not apply
Wanted = list[list[float | None]]


def expected_values(
    expectations: Sequence[SweepExpectation], members: Sequence[tuple[int, Case]]
) -> Wanted:
    """What each entry holds each member (member index, its case) to: its closed form,
    or the converged mode's value (each member solved once, and only if an entry asks);
    None where the entry does not apply (the closed form does not, the converged mode
    refuses the member or gives no finite number, the case has no such particle)."""
    solved: dict[int, Converged | None] = {}

    def solution(position: int) -> Converged | None:
        if position not in solved:
            try:
                solved[position] = solve_converged(members[position][1])
            except UnsupportedCase:
                solved[position] = None
        return solved[position]

    out: Wanted = []
    for e in expectations:
        k = None if e.particle is None else e.particle - 1
        row: list[float | None] = []
        for position, (_index, case) in enumerate(members):
            want: float | None = None
            if k is None or k < len(case.bodies):
                if e.closed_form is None:
                    s = solution(position)
                    value = None if s is None else s.value(e.quantity, k)
                    want = value if value is not None and math.isfinite(value) else None
                else:
                    try:
                        want = evaluate(e.closed_form, case, e.quantity, k)
                    except NotApplicable:
                        pass
            row.append(want)
        out.append(row)
    return out


def check_expectations(
    checks: Sequence[ExpectCheck],
    members: Sequence[tuple[int, Case]],
    value_of: Callable[[int, str, int | None], float | None],
    wanted: Wanted | None = None,
) -> None:
    """Add to each check its entry on every member (member index, its case) it applies
    to; ``value_of(position, quantity, k)`` gives the member's value (``position`` in
    ``members``), None where the engine does not give it. ``wanted``: the
    :func:`expected_values` of the checks' entries on these members, computed here if
    not given (give it to hold several engines to one converged solve). Called chunk by
    chunk."""
    if wanted is None:
        wanted = expected_values([c.expectation for c in checks], members)
    for check, wants in zip(checks, wanted, strict=True):
        e = check.expectation
        k = None if e.particle is None else e.particle - 1
        for position, ((index, _case), want) in enumerate(zip(members, wants, strict=True)):
            if want is None:
                continue
            got = value_of(position, e.quantity, k)
            if got is None:
                check.unavailable += 1
                continue
            check.applied += 1
            allowed = e.allowed(want)
            err = abs(got - want)
            ratio = err / allowed if allowed > 0 else (0.0 if err == 0 else math.inf)
            if not ratio <= 1.0:  # nan fails
                check.failed.append(index)
                if check.first_failure is None:
                    check.first_failure = f"member {index}: got {got:.10g}, want {want:.10g}"
            if not ratio <= check.worst:
                check.worst, check.worst_member = ratio, index


def merged_records(shards: Sequence[Sequence[dict[str, Any]]]) -> list[dict[str, Any]]:
    """The records (ExpectCheck.record) of the shards of one sweep, in member order,
    joined: counts added, the worst kept, the first failure the earliest."""
    if not shards:
        return []
    out = []
    for entries in zip(*shards, strict=True):
        first = entries[0]
        worst = max(entries, key=lambda r: r["worst"])
        failures = [r["first_failure"] for r in entries if r["first_failure"] is not None]
        joined = {
            **first,
            **{key: sum(r[key] for r in entries) for key in ("applied", "unavailable", "failed")},
            "worst": worst["worst"],
            "worst_member": worst["worst_member"],
            "first_failure": failures[0] if failures else None,
        }
        given = joined["applied"] + joined["unavailable"]
        joined["passed"] = joined["failed"] == 0 and given >= first["at_least"]
        out.append(joined)
    return out
