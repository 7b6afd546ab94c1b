"""The sweep: a base case and axes, each a path (paths.py, or an impact helper of
frame.py) and its values (values.py), combined as a product (the first axis slowest)
or zipped; its members are the case with the axes' values applied.

Members are generated lazily (:meth:`Sweep.members`, then :meth:`Sweep.build` one at
a time), so a sweep of any size holds only its axes' values, never its cases. Units:
SI, but impact.angle in degrees.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import secrets
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

import numpy as np
from numpy.typing import NDArray

from refmodel.case.errors import CaseError
from refmodel.case.files import parse_case
from refmodel.case.model import Case
from refmodel.identity import REFERENCE
from refmodel.study.sweep.errors import SweepError
from refmodel.study.sweep.expect import SweepExpectation
from refmodel.study.sweep.frame import IMPACT_HELPERS, ImpactFrame, impact_frame
from refmodel.study.sweep.paths import FieldTarget, put, resolve_path
from refmodel.study.sweep.values import Values

Array = NDArray[np.float64]

#: a guard against a product that no machine would finish (and int overflow in plots)
MAX_MEMBERS = 100_000_000
Combine = Literal["product", "zip"]


@dataclass(frozen=True)
class Axis:
    """One axis: ``path``, how its values are ``given``, the ``values`` themselves,
    their ``unit`` and ``label``, where the axis was given (for errors)."""

    path: str
    given: Values
    values: Array
    unit: str | None
    label: str
    target: FieldTarget | None  # None for an impact helper

    def __len__(self) -> int:
        return len(self.values)

    def value(self, k: int) -> float | int:
        """The k-th value, an int for a field that takes integers."""
        x = float(self.values[k])
        return int(x) if self.target is not None and self.target.integer else x

    def spec(self) -> dict[str, Any]:
        """The axis as a sweep file's ``[[vary]]`` table."""
        return {"path": self.path, self.given.kind: self.given.spec()}


@dataclass(frozen=True)
class AxisSpec:
    """An axis as written: path, values, and ``label``, where it was given and its path
    (``--vary PATH`` or ``FILE: vary[k] (PATH)``), which errors about it begin with."""

    path: str
    values: Values
    label: str


@dataclass(frozen=True)
class Member:
    """One member: its index in the whole sweep and its axis values, in axis order."""

    index: int
    values: tuple[float | int, ...]


#: paths that move the bodies or walls, which the impact frame is taken from
_FRAME_FIELDS = ("position", "velocity", "omega", "plane", "offset")


@dataclass
class Sweep:
    """A base ``case`` and its ``axes``, combined as ``combine``. ``name`` names the
    output folder; ``seed`` is the random axes' seed (None without random axes);
    ``case_source`` is what the case was given as (a bundled name or a path); ``frame``
    the base case's impact frame, if its scene has one."""

    name: str
    case: Case
    axes: tuple[Axis, ...]
    combine: Combine
    seed: int | None
    case_source: str
    frame: ImpactFrame | None = None
    #: True if no seed was given and one was drawn for the random axes
    seed_drawn: bool = False
    #: what every member must give: the sweep file's [[expect]] (expect.py)
    expect: tuple[SweepExpectation, ...] = ()
    _base: dict[str, Any] = field(default_factory=dict, repr=False)
    _full: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def total(self) -> int:
        """The number of members."""
        if self.combine == "zip":
            return len(self.axes[0])
        return math.prod(len(a) for a in self.axes)

    def member(self, index: int) -> Member:
        """Member ``index`` (0-based): its axis values; the first axis is the slowest."""
        if not 0 <= index < self.total:
            raise IndexError(index)
        if self.combine == "zip":
            return Member(index, tuple(a.value(index) for a in self.axes))
        picks = []
        rest = index
        for axis in reversed(self.axes):
            rest, k = divmod(rest, len(axis))
            picks.append(axis.value(k))
        return Member(index, tuple(reversed(picks)))

    def members(self, start: int = 0, stop: int | None = None) -> Iterator[Member]:
        """Members ``start`` to ``stop`` (exclusive; default the last), one at a time."""
        stop = self.total if stop is None else stop
        for index in range(start, stop):
            yield self.member(index)

    def describe(self, member: Member) -> str:
        """``path=value, ...`` of a member, for messages."""
        return ", ".join(f"{a.path}={v!r}" for a, v in zip(self.axes, member.values, strict=True))

    def build(self, member: Member) -> Case:
        """The member's case, validated; SweepError naming the member, its axis values,
        the case field and the schema's reason if it is invalid."""
        data = copy.deepcopy(self._base)
        impact: dict[str, float] = {}
        for axis, value in zip(self.axes, member.values, strict=True):
            if axis.target is None:
                impact[axis.path] = float(value)
            else:
                put(data, self._full, axis.target.keys, value)
        if impact:
            self._apply_impact(data, impact)
        try:
            return parse_case(data, f"member {member.index} ({self.describe(member)})")
        except CaseError as err:
            raise SweepError(str(err)) from None

    def _apply_impact(self, data: dict[str, Any], impact: dict[str, float]) -> None:
        """Particle 1's velocity and spin from the helpers' values (the others at the
        base case's): both speed and angle are taken from the spec, so they commute."""
        frame = self.frame
        assert frame is not None, "checked when the sweep was made"
        p = data["particles"][0]
        if "impact.speed" in impact or "impact.angle" in impact:
            speed = impact.get("impact.speed", frame.speed)
            angle = impact.get("impact.angle", frame.angle)
            p["velocity"] = frame.velocity(speed, angle).tolist()
        if "impact.spin" in impact:
            p["omega"] = (impact["impact.spin"] * frame.spin_axis).tolist()

    def cases(self, start: int = 0, stop: int | None = None) -> Iterator[tuple[Member, Case]]:
        """Members and their cases, built one at a time."""
        for member in self.members(start, stop):
            yield member, self.build(member)

    def validate(
        self, start: int = 0, stop: int | None = None, progress: Callable[[int], None] | None = None
    ) -> None:
        """Build every member from ``start`` to ``stop`` and drop it: SweepError at the
        first invalid one, before anything runs. ``progress(done)`` counts members."""
        for done, _ in enumerate(self.cases(start, stop), 1):
            if progress is not None:
                progress(done)

    def spec(self) -> dict[str, Any]:
        """What defines the sweep: the base case (its name and the hash of its
        canonical dump), the axes as ``[[vary]]`` tables, how they combine, the seed."""
        return {
            "case": {
                "name": self.case.name,
                "source": self.case_source,
                "hash": case_hash(self.case),
            },
            "combine": self.combine,
            "seed": self.seed,
            "vary": [a.spec() for a in self.axes],
        }

    def sweep_hash(self, mode: str) -> str:
        """sha256 of the spec (but where the case was read from) and the mode: two
        folders with the same hash hold parts of the same sweep."""
        spec = self.spec()
        spec["case"] = {k: v for k, v in spec["case"].items() if k != "source"}
        return _sha256({"spec": spec, "mode": mode, "engine": REFERENCE})


def _sha256(data: Any) -> str:
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def case_hash(case: Case) -> str:
    """sha256 of the case's canonical dump: every field with its defaults, keys sorted,
    without ``[[expect]]`` (which members do not carry)."""
    return _sha256(case.model_dump(by_alias=True, mode="json", exclude={"expect"}))


def make_sweep(
    case: Case,
    axes: Sequence[AxisSpec],
    combine: Combine = "product",
    seed: int | None = None,
    name: str | None = None,
    case_source: str | None = None,
) -> Sweep:
    """The sweep of ``case`` over ``axes``; SweepError naming the axis, its path and
    the reason for a bad one. A sweep with random axes and no ``seed`` gets a fresh
    one (``Sweep.seed``: print it, it is stored in sweep.json)."""
    if not axes:
        raise SweepError("a sweep needs at least one axis (--vary PATH=VALUES or [[vary]])")
    if combine not in get_args(Combine):
        raise SweepError(f"combine must be 'product' or 'zip', not {combine!r}")
    if len(case.bodies) > 2:
        raise SweepError(
            f"case {case.name}: the reference ensemble runs members of one or two particles; "
            f"it has {len(case.bodies)}"
        )
    has_random = any(a.values.random for a in axes)
    drawn = has_random and seed is None
    if drawn:
        seed = secrets.randbelow(2**32)
    if not has_random:
        seed = None  # no value depends on it: the same sweep whatever seed was given
    rng = np.random.default_rng(seed) if has_random else None
    seen: dict[str, str] = {}
    built: list[Axis] = []
    for spec in axes:
        if spec.path in seen:
            raise SweepError(
                f"{spec.label}: {spec.path} is varied twice (also by {seen[spec.path]})"
            )
        seen[spec.path] = spec.label
        built.append(_axis(case, spec, rng))
    frame = _frame_for(case, built)
    if combine == "zip" and len({len(a) for a in built}) > 1:
        counts = ", ".join(f"{a.path} {len(a)}" for a in built)
        raise SweepError(f"zipped axes need as many values each; they have {counts}")
    base = case.model_dump(by_alias=True, exclude_unset=True, mode="json")
    base.pop("expect", None)
    sweep = Sweep(
        name=name or case.name,
        case=case,
        axes=tuple(built),
        combine=combine,
        seed=seed,
        case_source=case_source or case.name,
        frame=frame,
        seed_drawn=drawn,
        _base=base,
        _full=case.model_dump(by_alias=True, mode="json", exclude={"expect"}),
    )
    if sweep.total > MAX_MEMBERS:
        raise SweepError(f"the sweep has {sweep.total} members, more than {MAX_MEMBERS}")
    return sweep


def _axis(case: Case, spec: AxisSpec, rng: np.random.Generator | None) -> Axis:
    where = spec.label
    try:
        spec.values.check()
    except ValueError as err:
        raise SweepError(f"{where}: {err}") from None
    values = spec.values.generate(rng)
    if spec.path in IMPACT_HELPERS:
        unit, (lo, hi) = IMPACT_HELPERS[spec.path]
        bad = values[(values < lo) | (values > hi)]
        if len(bad):
            span = f"{lo:g}..{hi:g}" if math.isfinite(hi) else f">= {lo:g}"
            raise SweepError(f"{where}: {float(bad[0])!r} {unit} is outside {span}")
        return Axis(spec.path, spec.values, values, unit, spec.label, None)
    if spec.path.startswith("impact."):
        known = ", ".join(IMPACT_HELPERS)
        raise SweepError(f"{where}: not an impact helper (they are {known})")
    try:
        target = resolve_path(case, spec.path)
    except ValueError as err:
        raise SweepError(f"{where}: {err}") from None
    if target.integer and not np.all(values == np.round(values)):
        odd = float(values[values != np.round(values)][0])
        raise SweepError(f"{where}: the field takes whole numbers, not {odd!r}")
    return Axis(spec.path, spec.values, values, target.unit, spec.label, target)


def _frame_for(case: Case, axes: Sequence[Axis]) -> ImpactFrame | None:
    """The base case's impact frame if the scene has one; SweepError if an impact
    helper is asked for where it has none, or together with an axis that moves the
    bodies or walls the frame is taken from."""
    helpers = [a for a in axes if a.target is None]
    try:
        frame = impact_frame(case)
    except ValueError as err:
        if helpers:
            raise SweepError(f"{helpers[0].label}: {err}") from None
        return None
    for a in axes:
        t = a.target
        moves = t is not None and t.keys[0] in ("particles", "walls") and t.keys[2] in _FRAME_FIELDS
        if helpers and moves:
            raise SweepError(
                f"{a.label}: cannot be varied together with {helpers[0].path}: the "
                "impact helpers are defined in the base case's frame (positions, velocities, "
                "spins and walls as the case gives them)"
            )
    return frame
