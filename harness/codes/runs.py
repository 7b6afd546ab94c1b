"""How two production codes differ on the same scene (``attrition codes``).

A two-body case (two spheres, or a sphere and a wall) runs in LIGGGHTS (the add-on
``liggghts-attrition``, with its wear) and in LAMMPS (``pair_style granular``), each in
its own dialect of the contact model, dumped every step; both runs are measured as the
reference is (harness.accuracy.run_point, refmodel.outcome.measure_states), and the
differences LAMMPS - LIGGGHTS of the physical outcomes (:data:`OUTCOMES`) are reported.

Each difference is attributed to the dialect switches (refmodel.contact.dialect) by
turning one switch at a time in the reference: the liggghts dialect with that switch
set to LAMMPS' value (``LIGGGHTS.but(switch=...)``, registered for the run and
unregistered after it). The single-switch differences rarely add up exactly to the
whole: what is left is the switches' interaction (:meth:`Comparison.remainder`). The
attribution holds only if the reference's two dialects are the two codes: the
comparison measures that too (:meth:`Comparison.dialect_errors`, expected within
:data:`DIALECT_TOLERANCE`).

LAMMPS has no wear model. Its attrition is post-processed from its contacts of every
step (harness.postprocess: the reference's wear laws on LAMMPS' own contact forces and
slip), as ``attrition check --engine lammps`` has it, and so is checked against the
lammps dialect's like everything else. Where a code's wear is neither its own nor
post-processed (a case whose wear cannot be post-processed), it is the reference's in
that code's dialect, not checked; every result says where each code's attrition came
from (:attr:`Comparison.attrition_from`).

Units: SI; the attrition outcomes are volume fractions of the initial volume.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from harness.check.accuracy import addon_case, run_point
from harness.engines.lammps.engine import LAMMPS as LAMMPS_ENGINE
from harness.engines.liggghts.engine import LIGGGHTS_ATTRITION
from harness.engines.process import EngineError, run_folder
from harness.engines.protocol import in_dialect
from harness.engines.registry import PRODUCTION_ENGINES
from refmodel.case.files import parse_case
from refmodel.case.model import Case
from refmodel.contact.dialect import (
    LAMMPS,
    LAMMPS_NAME,
    LIGGGHTS,
    LIGGGHTS_NAME,
    register_dialect,
    unregister_dialect,
)
from refmodel.integrate.ensemble import run_members
from refmodel.integrate.outcome import ContactOutcome
from refmodel.study import closed_forms
from refmodel.study.sweep.frame import ImpactFrame, impact_frame
from refmodel.study.sweep.spec import Member, Sweep

#: the two codes, by their engine names (harness.engines)
CODES = (LIGGGHTS_ATTRITION, LAMMPS_ENGINE)
#: the dialect of the reference each code speaks
CODE_DIALECT = {LIGGGHTS_ATTRITION: LIGGGHTS_NAME, LAMMPS_ENGINE: LAMMPS_NAME}
#: the switches where LAMMPS' dialect differs from LIGGGHTS' (all of them), in order
SWITCHES: tuple[str, ...] = tuple(LAMMPS.differences(LIGGGHTS))
#: the reference's dialect must equal its code within this fraction of the outcome's
#: scale (both engines agree with it bit for bit on positions, velocities and spins)
DIALECT_TOLERANCE = 1e-9
#: differences up to this fraction of an outcome's scale are round-off
ROUND_OFF = 1e-12
#: a code's attrition as it computes it (LIGGGHTS with the add-on)
OWN_WEAR = "the engine"
#: LAMMPS' attrition: its contacts of every step through the reference's wear laws
POST_PROCESSED = "post-processed from LAMMPS' contacts of every step (harness.postprocess)"


@dataclass(frozen=True)
class Outcome:
    """A measured outcome: its label, unit and what its scale is (:func:`scale`)."""

    label: str
    #: a short name, for narrow tables
    symbol: str
    unit: str
    #: ``speed`` (the impact speed), ``spin`` (speed / R of body 1), ``one`` (a ratio),
    #: ``value`` (LIGGGHTS' value), ``wear`` (the larger of the codes' values)
    kind: str


#: what is compared, in the impact frame of the case
#: (refmodel.study.sweep.frame.impact_frame: n from the wall or body 2 to body 1, t along
#: the tangential approach, spin axis n x t)
OUTCOMES: dict[str, Outcome] = {
    "rebound_normal_velocity": Outcome("rebound velocity, normal", "vn", "m/s", "speed"),
    "rebound_tangential_velocity": Outcome("rebound velocity, tangential", "vt", "m/s", "speed"),
    "rebound_spin": Outcome("rebound spin", "spin", "rad/s", "spin"),
    "restitution": Outcome("normal restitution", "e", "1", "one"),
    "tangential_restitution": Outcome("tangential restitution", "et", "1", "one"),
    "contact_time": Outcome("contact time", "tc", "s", "value"),
    "max_overlap": Outcome("largest overlap", "dmax", "m", "value"),
    "attrition_erosive": Outcome("attrition, erosive", "ero", "1", "wear"),
    "attrition_abrasive": Outcome("attrition, abrasive", "abr", "1", "wear"),
}
#: the outcomes that are wear (LAMMPS has none of its own)
WEAR_OUTCOMES = ("attrition_erosive", "attrition_abrasive")

#: the sources of a comparison's values: the two codes, and the reference in each
#: dialect (``reference:liggghts``, ``reference:lammps``, ``reference:<switch>``)
REFERENCE_PREFIX = "reference:"


def reference_source(dialect_or_switch: str) -> str:
    """The source name of a reference run: ``reference:liggghts``, ``reference:slip_arm``."""
    return REFERENCE_PREFIX + dialect_or_switch


def one_switch(switch: str) -> tuple[str, str]:
    """(switch, LAMMPS' value of it): the one change from LIGGGHTS a run makes."""
    return switch, str(getattr(LAMMPS, switch))


@contextmanager
def one_switch_dialects() -> Iterator[dict[str, str]]:
    """Switch -> the name of the dialect LIGGGHTS but that switch at LAMMPS' value,
    registered (refmodel.contact.dialect.register_dialect) while the block runs and
    unregistered after it: they are process state."""
    names: dict[str, str] = {}
    try:
        for switch in SWITCHES:
            key, value = one_switch(switch)
            names[switch] = register_dialect(LIGGGHTS.but(**{key: value}))
        yield names
    finally:
        for name in names.values():
            unregister_dialect(name)


def outcome_values(outcome: ContactOutcome, frame: ImpactFrame) -> dict[str, float]:
    """The :data:`OUTCOMES` of one run. The rebound velocity is body 1's velocity
    relative to body 2's (to the wall's, in a sphere-wall frame) at the end of the run,
    along the frame's normal n and tangent t (m/s); the rebound spin is body 1's about
    n x t (rad/s); the attrition is body 1's. The first contact gives the rest
    (refmodel.outcome)."""
    v1, omega1 = outcome.velocity[0], outcome.omega[0]
    partner = outcome.velocity[1] if frame.kind == "two-body" else frame.reference_velocity
    relative = v1 - partner
    return {
        "rebound_normal_velocity": float(relative @ frame.normal),
        "rebound_tangential_velocity": float(relative @ frame.tangent),
        "rebound_spin": float(omega1 @ frame.spin_axis),
        "restitution": outcome.restitution,
        "tangential_restitution": outcome.tangential_restitution,
        "contact_time": outcome.contact_duration,
        "max_overlap": outcome.max_overlap,
        "attrition_erosive": float(outcome.xi_erosive[0]),
        "attrition_abrasive": float(outcome.xi_abrasive[0]),
    }


def _gap(a: float, b: float) -> float:
    """a - b; nan where both are nan (neither run has the outcome: a contact that never
    ends has no contact time), inf where only one is."""
    if math.isnan(a) and math.isnan(b):
        return math.nan
    if math.isnan(a) or math.isnan(b):
        return math.inf
    return a - b


def _size(d: float) -> float:
    """abs(d), 0 for nan (an outcome neither run has: no difference)."""
    return 0.0 if math.isnan(d) else abs(d)


def relative_to(difference: float, value: float) -> float:
    """``difference`` over abs(``value``); 0 for no difference, nan where ``value`` is 0
    or not finite and the difference is not 0."""
    if difference == 0.0:
        return 0.0
    if value == 0.0 or not math.isfinite(value):
        return math.nan
    return difference / abs(value)


@dataclass
class Comparison:
    """One case (or sweep member) run in both codes and in the reference's dialects."""

    #: the case's name, or the member's description
    name: str
    frame: ImpactFrame
    #: body 1's radius (m): the spin's scale is the impact speed over it
    radius: float
    #: a sweep member's axis values (empty for a case)
    axis_values: tuple[float | int, ...] = ()
    #: source -> outcome -> value: the codes (harness.engines names) and the reference
    #: runs (:func:`reference_source`)
    values: dict[str, dict[str, float]] = field(default_factory=dict)
    #: code -> where its attrition comes from: OWN_WEAR, POST_PROCESSED or the reference
    attrition_from: dict[str, str] = field(default_factory=dict)
    #: code -> wall time (s) of its process
    wall_s: dict[str, float] = field(default_factory=dict)
    #: why a code cannot run it (nothing is compared then)
    not_runnable: str | None = None
    #: a failed run or measurement (nothing is compared then)
    error: str | None = None

    @property
    def complete(self) -> bool:
        """Whether both codes and every reference run gave their outcomes."""
        wanted = [*CODES, *(reference_source(d) for d in (*CODE_DIALECT.values(), *SWITCHES))]
        return (
            self.error is None
            and self.not_runnable is None
            and all(s in self.values for s in wanted)
        )

    def _diff(self, a: str, b: str) -> dict[str, float]:
        return {q: _gap(self.values[a][q], self.values[b][q]) for q in OUTCOMES}

    def difference(self) -> dict[str, float]:
        """LAMMPS - LIGGGHTS of every outcome, as the codes computed them."""
        return self._diff(LAMMPS_ENGINE, LIGGGHTS_ATTRITION)

    def reference_difference(self) -> dict[str, float]:
        """The same difference in the reference: its lammps dialect - its liggghts one."""
        return self._diff(reference_source("lammps"), reference_source("liggghts"))

    def switch_differences(self) -> dict[str, dict[str, float]]:
        """Switch -> outcome -> what that switch alone changes: the reference in the
        liggghts dialect with that switch at LAMMPS' value, minus the liggghts dialect."""
        base = reference_source("liggghts")
        return {s: self._diff(reference_source(s), base) for s in SWITCHES}

    def switch_sum(self) -> dict[str, float]:
        """The sum of the single-switch differences, outcome by outcome."""
        singles = self.switch_differences()
        return {q: math.fsum(singles[s][q] for s in SWITCHES) for q in OUTCOMES}

    def remainder(self) -> dict[str, float]:
        """The whole difference (the reference's) less the sum of the single-switch
        differences: what the switches do together and not one at a time."""
        whole, total = self.reference_difference(), self.switch_sum()
        return {q: whole[q] - total[q] for q in OUTCOMES}

    def relative(self, differences: dict[str, float]) -> dict[str, float]:
        """``differences`` over abs(LIGGGHTS' value), outcome by outcome (relative_to)."""
        lig = self.values[LIGGGHTS_ATTRITION]
        return {q: relative_to(d, lig[q]) for q, d in differences.items()}

    def significant(self, differences: dict[str, float]) -> dict[str, float]:
        """:meth:`relative`, with the differences that are round-off (:meth:`negligible`)
        as 0."""
        rel = self.relative(differences)
        return {q: 0.0 if self.negligible(q, d) else rel[q] for q, d in differences.items()}

    def scale(self, quantity: str) -> float:
        """The size of ``quantity`` the dialect check measures errors against: the impact
        speed (velocities; LIGGGHTS' rebound speed if larger), that over body 1's radius
        (spin; LIGGGHTS' if larger), 1 (ratios), LIGGGHTS' value (contact time,
        overlap), the larger of the codes' values (wear)."""
        kind = OUTCOMES[quantity].kind
        lig = self.values.get(LIGGGHTS_ATTRITION, {})

        def sizes(*names: str) -> list[float]:
            """LIGGGHTS' values of ``names`` (bodies at rest at the start: no speed)."""
            return [abs(v) for n in names if math.isfinite(v := lig.get(n, math.nan))]

        if kind == "speed":
            speeds = sizes("rebound_normal_velocity", "rebound_tangential_velocity")
            return max([self.frame.speed, *speeds, 1e-300])
        if kind == "spin":
            return max([self.frame.speed / self.radius, *sizes("rebound_spin"), 1e-300])
        if kind == "one":
            return 1.0
        values = [self.values[c][quantity] for c in CODES]
        if kind == "value":
            values = values[:1]
        finite = [abs(v) for v in values if math.isfinite(v)]
        return max([*finite, 1e-300])

    def largest_difference(self, quantity: str) -> float:
        """The largest abs difference in ``quantity``, between the codes, in the
        reference or made by a switch alone, over the outcome's :meth:`scale`."""
        diffs = [
            self.difference()[quantity],
            self.reference_difference()[quantity],
            *(d[quantity] for d in self.switch_differences().values()),
        ]
        return max(_size(d) for d in diffs) / self.scale(quantity)

    def negligible(self, quantity: str, difference: float) -> bool:
        """Whether ``difference`` in ``quantity`` is round-off: at most ROUND_OFF of its
        :meth:`scale`, and not 0."""
        return 0.0 < abs(difference) <= ROUND_OFF * self.scale(quantity)

    @property
    def round_off_only(self) -> bool:
        """Whether no outcome differs by more than ROUND_OFF of its scale, between the
        codes or for any switch (a head-on impact)."""
        return all(self.largest_difference(q) <= ROUND_OFF for q in OUTCOMES)

    def dialect_errors(self) -> dict[str, dict[str, float | None]]:
        """Code -> outcome -> abs(reference in the code's dialect - the code) over the
        outcome's :meth:`scale`; None where the code's value is the reference's own
        (a code's attrition that is neither its own nor post-processed)."""
        out: dict[str, dict[str, float | None]] = {}
        for code in CODES:
            ref = self.values[reference_source(CODE_DIALECT[code])]
            borrowed = self.attrition_from.get(code) not in (OWN_WEAR, POST_PROCESSED)
            out[code] = {
                q: None
                if borrowed and q in WEAR_OUTCOMES
                else _size(_gap(ref[q], self.values[code][q])) / self.scale(q)
                for q in OUTCOMES
            }
        return out

    def worst_dialect_error(self) -> float:
        """The largest of :meth:`dialect_errors`."""
        errors = self.dialect_errors()
        return max(
            (e for by_q in errors.values() for e in by_q.values() if e is not None), default=0.0
        )

    @property
    def dialects_match(self) -> bool:
        """Whether each code equals the reference in its dialect (DIALECT_TOLERANCE)."""
        return self.worst_dialect_error() <= DIALECT_TOLERANCE


@dataclass(frozen=True)
class Target:
    """One thing to compare: a two-body case, its label and impact frame."""

    name: str
    case: Case
    frame: ImpactFrame
    axis_values: tuple[float | int, ...] = ()


def two_body(case: Case) -> bool:
    """Whether ``case`` is two spheres or one sphere with a wall (what is measured)."""
    n = len(case.bodies)
    return n == 2 or (n == 1 and bool(case.walls))


def target(
    case: Case,
    name: str | None = None,
    frame: ImpactFrame | None = None,
    axis_values: tuple[float | int, ...] = (),
) -> Target:
    """A :class:`Target` of ``case`` (ValueError if it is not a two-body case), in its
    own impact frame unless ``frame`` is given (a sweep's: the base case's)."""
    if not two_body(case):
        raise ValueError(
            f"{case.name}: the codes are compared on two bodies (two spheres, or a sphere "
            f"and a wall), not {len(case.bodies)} particle(s) and {len(case.walls)} wall(s)"
        )
    return Target(name or case.name, case, frame or case_frame(case), axis_values)


def case_frame(case: Case) -> ImpactFrame:
    """The impact frame of a two-body ``case`` (refmodel.study.sweep.frame.impact_frame);
    where two spheres have walls too and body 1's first contact in free flight is a wall
    (two spheres rolling side by side on a plane), the frame of body 1 and that wall."""
    if len(case.bodies) == 2 and case.walls and not case.particle_blocks:
        try:
            first = closed_forms.first_touch(case, 0)
        except closed_forms.NotApplicable:
            return impact_frame(case)
        if first.wall is not None:
            data = case.model_dump(by_alias=True, exclude_unset=True, mode="json")
            data.pop("expect", None)
            data["particles"] = data["particles"][:1]
            data["walls"] = [data["walls"][first.wall]]
            return impact_frame(parse_case(data, case.name))
    return impact_frame(case)


def not_runnable(case: Case) -> str | None:
    """Why LIGGGHTS or LAMMPS cannot run ``case`` (their limits), else None."""
    for code in CODES:
        reason = PRODUCTION_ENGINES[code].not_runnable(case)
        if reason is not None:
            return f"not runnable in {code}: {reason}"
    return None


def compare(
    targets: Sequence[Target],
    binaries: dict[str, str],
    workroot: Path | None = None,
    jobs: int = 2,
    engines_done: Callable[[str, str], None] | None = None,
    reference_progress: Callable[[int, int], None] | None = None,
) -> list[Comparison]:
    """Run every target in both codes (``binaries``: code -> program, run ``jobs`` at a
    time, each dumped every step, in folders under ``workroot``, kept, or thrown away)
    and in the reference in both dialects and one switch at a time (vectorised,
    refmodel.ensemble.run_members); the comparisons in the targets' order.
    ``engines_done(target, code)`` after each code's run, ``reference_progress(done,
    total)`` during the reference's."""
    results = [
        Comparison(t.name, t.frame, t.case.bodies[0].radius, t.axis_values, not_runnable=None)
        for t in targets
    ]
    for r, t in zip(results, targets, strict=True):
        r.not_runnable = not_runnable(t.case)
    runnable = [k for k, r in enumerate(results) if r.not_runnable is None]

    def run_engine(k: int, code: str) -> None:
        t, r = targets[k], results[k]
        engine = PRODUCTION_ENGINES[code]
        try:
            with run_folder(workroot, f"{k:03d}-{t.case.name}-{code}", "codes") as workdir:
                outcome, wall = run_point(t.case, binaries[code], workdir, engine)
            r.values[code] = outcome_values(outcome, t.frame)
            r.wall_s[code] = wall
        except (EngineError, OSError, ValueError, IndexError) as err:
            # a failed run, an unreadable dump, or a run without a contact to measure
            r.error = f"{code}: {err}"
        if engines_done is not None:
            engines_done(t.name, code)

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        for future in [pool.submit(run_engine, k, c) for k in runnable for c in CODES]:
            future.result()

    with one_switch_dialects() as switch_names:
        dialect_names = {**{d: d for d in CODE_DIALECT.values()}, **switch_names}
        runs = [
            (k, source, in_dialect(targets[k].case, name))
            for k in runnable
            for source, name in dialect_names.items()
        ]
        members = run_members([case for _, _, case in runs], progress=reference_progress)
    for (k, source, _), member in zip(runs, members, strict=True):
        r = results[k]
        if member.outcome is None:
            r.error = r.error or f"reference, {source}: {member.no_contact}"
            continue
        r.values[reference_source(source)] = outcome_values(member.outcome, targets[k].frame)
    for k in runnable:
        r, case = results[k], targets[k].case
        if r.error is not None:
            continue
        for code in CODES:
            # the code's run gives the wear (its own, or post-processed from its contacts)
            reason = PRODUCTION_ENGINES[code].mechanics_only_reason(addon_case(case))
            if reason is None:
                r.attrition_from[code] = POST_PROCESSED if code == LAMMPS_ENGINE else OWN_WEAR
                continue
            # the wear laws on the code's own mechanics: the reference in its dialect
            dialect = CODE_DIALECT[code]
            for q in WEAR_OUTCOMES:
                r.values[code][q] = r.values[reference_source(dialect)][q]
            r.attrition_from[code] = (
                f"the reference's {dialect} dialect ({code} runs the mechanics only: {reason})"
            )
    return results


def finite_or_none(value: float) -> float | None:
    """``value``, or None where it is nan or infinite (JSON has neither)."""
    return value if math.isfinite(value) else None


def as_record(c: Comparison) -> dict[str, object]:
    """A comparison as plain data (JSON): the values, the differences (absolute and
    relative to LIGGGHTS), the single-switch ones, their sum, the remainder and the
    dialect check; nan and inf as null."""

    def clean(d: dict[str, float]) -> dict[str, float | None]:
        return {q: finite_or_none(v) for q, v in d.items()}

    record: dict[str, object] = {
        "name": c.name,
        "axis_values": list(c.axis_values),
        "frame": c.frame.describe(),
        "not_runnable": c.not_runnable,
        "error": c.error,
    }
    if not c.complete:
        return record
    diff, ref_diff, singles = c.difference(), c.reference_difference(), c.switch_differences()
    record.update(
        {
            "values": {s: clean(v) for s, v in c.values.items()},
            "scale": {q: c.scale(q) for q in OUTCOMES},
            "attrition_from": c.attrition_from,
            "wall_s": c.wall_s,
            "difference": clean(diff),
            "relative_difference": clean(c.relative(diff)),
            "reference_difference": clean(ref_diff),
            "switches": {
                s: {
                    "change": dict([one_switch(s)]),
                    "difference": clean(singles[s]),
                    "relative_difference": clean(c.relative(singles[s])),
                }
                for s in SWITCHES
            },
            "switch_sum": clean(c.switch_sum()),
            "remainder": clean(c.remainder()),
            "relative_remainder": clean(c.relative(c.remainder())),
            "dialect_errors": {
                code: {q: None if e is None else finite_or_none(e) for q, e in by_q.items()}
                for code, by_q in c.dialect_errors().items()
            },
            "dialects_match": c.dialects_match,
        }
    )
    return record


def dominant_switch(c: Comparison, quantity: str) -> str | None:
    """The switch whose difference alone in ``quantity`` is the largest, or None where
    no switch changes it."""
    singles = c.switch_differences()
    best = max(SWITCHES, key=lambda s: abs(singles[s][quantity]))
    return best if singles[best][quantity] != 0.0 else None


def member_name(sweep: Sweep, member: Member) -> str:
    """A member's label: ``path=value`` of the sweep's axes of more than one value."""
    parts = [
        f"{a.path}={v:g}" for a, v in zip(sweep.axes, member.values, strict=True) if len(a) > 1
    ]
    return ", ".join(parts) or f"member {member.index}"
