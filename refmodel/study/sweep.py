"""Sweeps: a case and axes; the members are the case with the axes' values applied.

An axis is a path and its values. A path names a numeric field of the case by the
case file's keywords (``materials.1.youngsModulus``, ``interactions.1-2.velocityLimit``,
``particles.1.velocity.0``: lists of tables counted from 1 in file order, vector
components from 0), or one of the impact helpers ``impact.speed`` (m/s),
``impact.angle`` (degrees) and ``impact.spin`` (rad/s), defined in the base case's
impact frame (:class:`ImpactFrame`, docs/sweeps.md has the formulas). Values are a
list or a generator: ``linspace``, ``logspace`` (geometric), and the seeded random
samples ``uniform`` and ``loguniform``. Axes are combined as a product (the first
axis slowest) or zipped.

Members are generated lazily (:meth:`Sweep.members`, then :meth:`Sweep.build` one at
a time), so a sweep of any size holds only its axes' values, never its cases; they
are run in chunks of :data:`CHUNK_MEMBERS` through refmodel.ensemble.run_members
(:func:`run_chunks`). Units: SI, but impact.angle in degrees.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import secrets
import tomllib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel

from refmodel.case.errors import CaseError
from refmodel.case.files import CASES_DIR, load_case, parse_case
from refmodel.case.model import Case
from refmodel.case.schema import bare_type
from refmodel.identity import REFERENCE
from refmodel.integrate.contract import FixedStepMode
from refmodel.integrate.ensemble import MemberResult, run_members
from refmodel.integrate.modes import STANDARD
from refmodel.study.sweep_expect import SweepExpectation, SweepExpectError, parse_expect

Array = NDArray[np.float64]

#: members built and run together: one call of run_members, one block of sweep.csv
CHUNK_MEMBERS = 256
#: a guard against a product that no machine would finish (and int overflow in plots)
MAX_MEMBERS = 100_000_000
#: the ways values are given; the random ones draw from the sweep's seed
GENERATORS = ("values", "linspace", "logspace", "uniform", "loguniform")
RANDOM_GENERATORS = ("uniform", "loguniform")
#: generators whose values are spread geometrically (plotted on a log scale)
LOG_GENERATORS = ("logspace", "loguniform")
Combine = Literal["product", "zip"]

#: the impact helpers, their units and the range their values must lie in
IMPACT_HELPERS: dict[str, tuple[str, tuple[float, float]]] = {
    "impact.speed": ("m/s", (0.0, math.inf)),
    "impact.angle": ("deg", (0.0, 90.0)),
    "impact.spin": ("rad/s", (-math.inf, math.inf)),
}
#: a tangential part of the relative velocity below this fraction of its magnitude is
#: round-off of a head-on approach, not a direction
TANGENTIAL_ROUND_OFF = 1e-12


class SweepError(ValueError):
    """A sweep that cannot be run; the message names the axis (or member), the path or
    field, and the reason."""


# -- values --------------------------------------------------------------------------


@dataclass(frozen=True)
class Values:
    """How an axis's values are given: ``kind`` one of :data:`GENERATORS`; for
    ``values`` the numbers themselves, for a generator (start, stop, count)."""

    kind: str
    numbers: tuple[float, ...]

    @property
    def random(self) -> bool:
        return self.kind in RANDOM_GENERATORS

    @property
    def log(self) -> bool:
        return self.kind in LOG_GENERATORS

    def check(self) -> None:
        """ValueError naming what is wrong with the numbers (no axis named: the caller
        puts it in front)."""
        if self.kind not in GENERATORS:
            raise ValueError(f"unknown generator '{self.kind}'; known: {', '.join(GENERATORS)}")
        if not all(math.isfinite(x) for x in self.numbers):
            raise ValueError("every number must be finite")
        if self.kind == "values":
            if not self.numbers:
                raise ValueError("give at least one value")
            return
        if len(self.numbers) != 3:
            raise ValueError(f"{self.kind} takes start, stop and count, e.g. {self.kind}:1:10:5")
        a, b, n = self.numbers
        if n != int(n) or n < 1:
            raise ValueError(f"the count must be a whole number >= 1, not {n:g}")
        if self.log and not (a > 0 and b > 0):
            raise ValueError(f"{self.kind} needs start and stop > 0, not {a:g} and {b:g}")
        if self.random and not a <= b:
            raise ValueError(f"{self.kind} needs start <= stop, not {a:g} > {b:g}")

    @property
    def count(self) -> int:
        return len(self.numbers) if self.kind == "values" else int(self.numbers[2])

    def generate(self, rng: np.random.Generator | None) -> Array:
        """The values; a random kind draws ``count`` numbers from ``rng``."""
        if self.kind == "values":
            return np.array(self.numbers, dtype=np.float64)
        a, b, n = self.numbers[0], self.numbers[1], int(self.numbers[2])
        if self.kind == "linspace":
            return np.linspace(a, b, n)
        if self.kind == "logspace":
            return np.geomspace(a, b, n)
        assert rng is not None, "a random axis needs the sweep's generator"
        if self.kind == "uniform":
            return rng.uniform(a, b, n)
        return np.exp(rng.uniform(math.log(a), math.log(b), n))

    def spec(self) -> list[float] | list[float | int]:
        """As written in a sweep file's ``[[vary]]`` table (and in sweep.json)."""
        if self.kind == "values":
            return list(self.numbers)
        return [self.numbers[0], self.numbers[1], int(self.numbers[2])]


def parse_values(text: str) -> Values:
    """The command line's value syntax: ``1,2,5`` (a list, one number too),
    ``linspace:A:B:N``, ``logspace:A:B:N``, ``uniform:A:B:N``, ``loguniform:A:B:N``."""
    kind, sep, rest = text.partition(":")
    if sep:
        parts = rest.split(":")
    else:
        kind, parts = "values", text.split(",")
    try:
        numbers = tuple(float(p) for p in parts)
    except ValueError:
        raise ValueError(
            f"'{text}' is not a list of numbers (1,2,5) nor GENERATOR:START:STOP:COUNT "
            f"with a generator of {', '.join(GENERATORS[1:])}"
        ) from None
    values = Values(kind, numbers)
    values.check()
    return values


# -- paths into a case ---------------------------------------------------------------


@dataclass(frozen=True)
class FieldTarget:
    """Where a path points in the case's data (keys of the dumped mapping: list
    positions 0-based), the field's unit and whether it takes integers."""

    keys: tuple[str | int, ...]
    unit: str | None
    integer: bool


def _alias_of(model: type[BaseModel], part: str) -> tuple[str, str] | None:
    """(attribute, alias) of the field ``part`` names (its keyword, else its name)."""
    for attr, info in model.model_fields.items():
        if part in (info.alias, attr):
            return attr, info.alias or attr
    return None


def resolve_path(case: Case, path: str) -> FieldTarget:
    """The numeric field ``path`` names in ``case``; ValueError naming the part of the
    path that is not there, or the field that is not a number."""
    node: Any = case
    annotation: Any = Case
    unit: str | None = None
    keys: list[str | int] = []
    done: list[str] = []
    for part in path.split("."):
        where = ".".join(done) or "the case"
        tp = bare_type(annotation)
        if isinstance(node, BaseModel):
            found = _alias_of(type(node), part)
            if found is None:
                known = ", ".join(str(i.alias or a) for a, i in type(node).model_fields.items())
                raise ValueError(f"'{part}' is not a field of {where} (fields: {known})")
            attr, alias = found
            info = type(node).model_fields[attr]
            extra = info.json_schema_extra
            given = extra.get("unit") if isinstance(extra, dict) else None
            unit = None if given is None else str(given)
            keys.append(alias)
            node, annotation = getattr(node, attr), info.annotation
        elif isinstance(node, dict):
            key = part.strip('"')
            if key not in node and where == "interactions":
                key = _same_pair(node, key)
            if key not in node:
                raise ValueError(f"{where} has no key '{key}' (keys: {', '.join(node)})")
            keys.append(key)
            node, annotation = node[key], get_args(tp)[1]
        elif isinstance(node, list):
            if not (part.isdigit() and 1 <= int(part) <= len(node)):
                raise ValueError(
                    f"{where} is counted from 1 in file order: '{part}' is not one of "
                    f"1..{len(node)}"
                )
            keys.append(int(part) - 1)
            node, annotation = node[int(part) - 1], get_args(tp)[0]
        elif isinstance(node, tuple):
            if not (part.isdigit() and int(part) < len(node)):
                raise ValueError(
                    f"{where} has components 0..{len(node) - 1}: '{part}' is not one of them"
                )
            keys.append(int(part))
            node, annotation = node[int(part)], get_args(tp)[int(part)]
        else:
            raise ValueError(f"{where} is a single value: nothing is inside it at '{part}'")
        done.append(part)
    leaf = bare_type(annotation)
    if get_origin(leaf) is not None or leaf not in (float, int) or isinstance(node, bool):
        hint = "; give a component, from 0" if isinstance(node, tuple) else ""
        raise ValueError(f"{path} is not a number of the case (it is {_kind_of(node)}){hint}")
    return FieldTarget(tuple(keys), unit, leaf is int)


def _same_pair(table: dict[str, Any], key: str) -> str:
    """The key of ``table`` naming the same type pair as ``key`` ('2-1' for '1-2')."""
    parts = key.split("-")
    if len(parts) == 2:
        flipped = f"{parts[1]}-{parts[0]}"
        if flipped in table:
            return flipped
    return key


def _kind_of(node: Any) -> str:
    if isinstance(node, BaseModel):
        return "a table"
    if isinstance(node, dict):
        return "a table of tables"
    if isinstance(node, list | tuple):
        return "a list"
    return f"{node!r}"


def _put(data: dict[str, Any], full: dict[str, Any], keys: Sequence[str | int], value: Any) -> None:
    """Set ``data`` at ``keys``; a table or vector the file left out (at its default)
    is copied from ``full``, the case dumped with its defaults."""
    node: Any = data
    ref: Any = full
    for key in keys[:-1]:
        ref = ref[key]
        if isinstance(node, dict) and node.get(key) is None:
            node[key] = copy.deepcopy(ref)
        node = node[key]
    node[keys[-1]] = value


# -- the impact frame ----------------------------------------------------------------


@dataclass(frozen=True)
class ImpactFrame:
    """The frame of a scene's impact, from the base case. A sphere-wall scene (one
    particle): the wall with the smallest gap, ``normal`` n the unit normal from it to
    the sphere's centre, the reference velocity the wall's (in-plane) velocity. A
    two-body scene: particle 1 impacts particle 2, n the unit vector from particle 2's
    centre to particle 1's at the start, the reference velocity particle 2's.

    w = v1 - reference is the relative velocity; ``tangent`` t is the unit direction
    of w's part perpendicular to n, or, where w has none, the coordinate axis least
    aligned with n (the first of x, y, z) made perpendicular to n. ``speed`` |w| (m/s)
    and ``angle`` (degrees between -w and n) are the base case's."""

    kind: Literal["sphere-wall", "two-body"]
    normal: Array
    tangent: Array
    reference_velocity: Array
    speed: float
    angle: float
    wall: int | None

    @property
    def spin_axis(self) -> Array:
        """n x t: a positive spin about it rolls particle 1 along t on the surface."""
        return np.cross(self.normal, self.tangent)

    def velocity(self, speed: float, angle: float) -> Array:
        """Particle 1's velocity (m/s) for relative speed ``speed`` (m/s) at ``angle``
        (degrees): v1 = reference + speed (-cos(angle) n + sin(angle) t)."""
        theta = math.radians(angle)
        w = speed * (-math.cos(theta) * self.normal + math.sin(theta) * self.tangent)
        return self.reference_velocity + w

    def describe(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "wall": None if self.wall is None else self.wall + 1,
            "normal": self.normal.tolist(),
            "tangent": self.tangent.tolist(),
            "spin_axis": self.spin_axis.tolist(),
            "speed": self.speed,
            "angle": self.angle,
        }


def impact_frame(case: Case) -> ImpactFrame:
    """The impact frame of a sphere-wall or two-body ``case``; ValueError otherwise."""
    bodies = case.bodies
    if case.particle_blocks:
        raise ValueError("the impact helpers need the particles listed in [[particles]]")
    p = bodies[0]
    x1, v1 = np.array(p.position), np.array(p.velocity)
    if len(bodies) == 2:
        q = bodies[1]
        d = x1 - np.array(q.position)
        normal = d / np.linalg.norm(d)
        reference, wall = np.array(q.velocity), None
        kind: Literal["sphere-wall", "two-body"] = "two-body"
    elif len(bodies) == 1 and case.walls:
        gaps = [abs(p.position[w.axis] - w.offset) - p.radius for w in case.walls]
        wall = int(np.argmin(gaps))
        w = case.walls[wall]
        normal = np.zeros(3)
        # a centre on the plane has no side: take the positive one
        normal[w.axis] = 1.0 if p.position[w.axis] >= w.offset else -1.0
        reference, kind = np.array(w.velocity), "sphere-wall"
    else:
        raise ValueError(
            "the impact helpers need one particle and a wall, or two particles; the case "
            f"has {len(bodies)} particle(s) and {len(case.walls)} wall(s)"
        )
    rel = v1 - reference
    speed = float(np.linalg.norm(rel))
    along = rel - (rel @ normal) * normal
    if speed > 0.0 and float(np.linalg.norm(along)) > TANGENTIAL_ROUND_OFF * speed:
        tangent = along / np.linalg.norm(along)
    else:
        axis = np.eye(3)[int(np.argmin(np.abs(normal)))]
        tangent = axis - (axis @ normal) * normal
        tangent /= np.linalg.norm(tangent)
    # no approach at all: the base direction is head-on
    angle = (
        math.degrees(math.acos(max(-1.0, min(1.0, float(-(rel @ normal)) / speed))))
        if speed > 0.0
        else 0.0
    )
    return ImpactFrame(kind, normal, tangent, reference, speed, angle, wall)


# -- axes and the sweep --------------------------------------------------------------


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
    #: what every member must give: the sweep file's [[expect]] (refmodel.sweep_expect)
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
                _put(data, self._full, axis.target.keys, value)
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


# -- shards ------------------------------------------------------------------------


def parse_shard(text: str) -> tuple[int, int]:
    """``K/N`` (1 <= K <= N) as (K, N)."""
    try:
        k, n = (int(p) for p in text.split("/"))
    except ValueError:
        raise SweepError(f"--shard {text!r}: expected K/N, e.g. 2/3") from None
    if not 1 <= k <= n:
        raise SweepError(f"--shard {text!r}: need 1 <= K <= N")
    return k, n


def shard_range(total: int, k: int, n: int) -> tuple[int, int]:
    """The contiguous block of member indices [start, stop) of shard K of N: the
    blocks of K = 1..N cover 0..total once, their sizes differing by at most one."""
    return (k - 1) * total // n, k * total // n


# -- running -----------------------------------------------------------------------


def run_chunks(
    sweep: Sweep,
    start: int = 0,
    stop: int | None = None,
    mode: FixedStepMode = STANDARD,
    progress: Callable[[int], None] | None = None,
    chunk: int = CHUNK_MEMBERS,
) -> Iterator[tuple[list[Member], list[MemberResult]]]:
    """Members ``start`` to ``stop`` run in chunks of ``chunk`` through
    refmodel.ensemble.run_members, in member order: each chunk's members and results.
    ``progress(done)`` counts the members done."""
    for block, _cases, results in run_built_chunks(sweep, start, stop, mode, progress, chunk):
        yield block, results


def run_built_chunks(
    sweep: Sweep,
    start: int = 0,
    stop: int | None = None,
    mode: FixedStepMode = STANDARD,
    progress: Callable[[int], None] | None = None,
    chunk: int = CHUNK_MEMBERS,
) -> Iterator[tuple[list[Member], list[Case], list[MemberResult]]]:
    """:func:`run_chunks` with each chunk's cases as well (as built to run them)."""
    stop = sweep.total if stop is None else stop
    done = 0
    members = sweep.members(start, stop)
    while True:
        block = list(itertools.islice(members, chunk))
        if not block:
            return
        cases = [sweep.build(m) for m in block]
        offset = done

        def tick(k: int, _total: int, offset: int = offset) -> None:
            if progress is not None:
                progress(offset + k)

        results = run_members(cases, mode, tick)
        done += len(block)
        yield block, cases, results


# -- sweep files and the command line's axes ----------------------------------------

#: bundled sweep files: ``cases/sweeps/*.toml``
SWEEPS_DIR = CASES_DIR / "sweeps"
_FILE_KEYS = ("case", "combine", "seed", "vary", "expect")


def parse_vary(text: str) -> AxisSpec:
    """One ``--vary PATH=VALUES`` (:func:`parse_values` has the value syntax)."""
    path, sep, values = text.partition("=")
    path = path.strip()
    if not sep or not path:
        raise SweepError(
            f"--vary {text!r}: expected PATH=VALUES, e.g. impact.angle=linspace:0:85:18"
        )
    try:
        return AxisSpec(path, parse_values(values.strip()), f"--vary {path}")
    except ValueError as err:
        raise SweepError(f"--vary {path}: {err}") from None


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _vary_table(source: str, k: int, table: Any) -> AxisSpec:
    where = f"{source}: vary[{k}]"
    label = f"{where} ({table.get('path')})" if isinstance(table, dict) else where
    if not isinstance(table, dict):
        raise SweepError(f"{where}: must be a table with path and one of {', '.join(GENERATORS)}")
    unknown = sorted(set(table) - {"path", *GENERATORS})
    if unknown:
        raise SweepError(
            f"{where}.{unknown[0]}: unknown key (known: path, {', '.join(GENERATORS)})"
        )
    path = table.get("path")
    if not isinstance(path, str) or not path:
        raise SweepError(f"{where}.path: required, the path of the field or impact helper varied")
    given = [g for g in GENERATORS if g in table]
    if len(given) != 1:
        raise SweepError(f"{where}: give exactly one of {', '.join(GENERATORS)}, not {len(given)}")
    kind = given[0]
    numbers = table[kind]
    if not isinstance(numbers, list) or not all(_number(x) for x in numbers):
        shape = "a list of numbers" if kind == "values" else "[start, stop, count]"
        raise SweepError(f"{where}.{kind}: must be {shape}")
    values = Values(kind, tuple(float(x) for x in numbers))
    try:
        values.check()
    except ValueError as err:
        raise SweepError(f"{where}.{kind}: {err}") from None
    return AxisSpec(path, values, label)


def find_case(text: str, relative_to: Path | None = None) -> Path:
    """A case file: ``text`` as a path (relative to ``relative_to`` if given), else the
    bundled case of that name; SweepError if neither exists."""
    path = Path(text)
    if relative_to is not None and not path.is_absolute():
        path = relative_to / path
    if path.is_file():
        return path
    bundled = CASES_DIR / f"{text}.toml"
    if "/" not in text and bundled.is_file():
        return bundled
    raise SweepError(f"'{text}' is neither a case file nor a bundled case's name")


def is_sweep_file(path: Path) -> bool:
    """Whether the TOML file ``path`` is a sweep file (it has ``[[vary]]``), not a case."""
    try:
        return "vary" in tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False  # the case loader says what is wrong with it


def find_input(text: str) -> tuple[Literal["case", "sweep"], Path]:
    """What ``attrition sweep TARGET`` names: a sweep file or a case file (a path),
    else a bundled case (:func:`find_case`), else a bundled sweep file (cases/sweeps/)
    of that name."""
    try:
        path = find_case(text)
    except SweepError:
        bundled = SWEEPS_DIR / f"{text}.toml"
        if "/" in text or not bundled.is_file():
            raise SweepError(f"'{text}' is not a file, a bundled case or a bundled sweep") from None
        return "sweep", bundled
    return ("sweep" if is_sweep_file(path) else "case"), path


def load_sweep_file(path: Path, seed: int | None = None) -> Sweep:
    """The sweep a sweep file defines (docs/sweeps.md); ``seed`` overrides its seed.
    SweepError (CaseError for its case) naming the file, the key and the reason."""
    source = str(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise SweepError(f"{source}: cannot read: {err.strerror}") from None
    except UnicodeDecodeError:
        raise SweepError(f"{source}: not UTF-8 text") from None
    except tomllib.TOMLDecodeError as err:
        raise SweepError(f"{source}: not valid TOML: {err}") from None
    unknown = sorted(set(data) - set(_FILE_KEYS))
    if unknown:
        raise SweepError(f"{source}: {unknown[0]}: unknown key (known: {', '.join(_FILE_KEYS)})")
    case_text = data.get("case")
    if not isinstance(case_text, str):
        raise SweepError(f"{source}: case: required, a bundled case's name or a case file's path")
    combine = data.get("combine", "product")
    if combine not in get_args(Combine):
        raise SweepError(f"{source}: combine: must be 'product' or 'zip', not {combine!r}")
    given_seed = data.get("seed")
    if given_seed is not None and not (
        isinstance(given_seed, int) and not isinstance(given_seed, bool) and given_seed >= 0
    ):
        raise SweepError(f"{source}: seed: must be a whole number >= 0")
    vary = data.get("vary")
    if not isinstance(vary, list) or not vary:
        raise SweepError(f"{source}: vary: required, one [[vary]] table an axis")
    axes = [_vary_table(source, k, t) for k, t in enumerate(vary)]
    try:
        case_path = find_case(case_text, relative_to=path.parent)
    except SweepError as err:
        raise SweepError(f"{source}: case: {err}") from None
    expect = data.get("expect", [])
    if not isinstance(expect, list):
        raise SweepError(f"{source}: expect: must be [[expect]] tables")
    try:
        expectations = tuple(parse_expect(source, k, t) for k, t in enumerate(expect))
    except SweepExpectError as err:
        raise SweepError(str(err)) from None
    case = load_case(case_path)
    sweep = make_sweep(
        case,
        axes,
        combine,
        seed if seed is not None else given_seed,
        name=path.stem,
        case_source=case_text,
    )
    sweep.expect = expectations
    return sweep


def sweep_from_arguments(
    target: str, vary: Sequence[str], zip_axes: bool, seed: int | None
) -> Sweep:
    """The sweep a command line names: a sweep file (no ``vary``/``zip_axes`` then), or
    a case (file or bundled name) with ``--vary`` axes. SweepError or CaseError."""
    kind, path = find_input(target)
    if kind == "sweep":
        if vary or zip_axes:
            raise SweepError(f"{path} is a sweep file: give its axes there, not --vary/--zip")
        return load_sweep_file(path, seed)
    axes = [parse_vary(v) for v in vary]
    return make_sweep(load_case(path), axes, "zip" if zip_axes else "product", seed, None, target)
