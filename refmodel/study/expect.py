"""Expected values beside a case's inputs: the ``[[expect]]`` entries of a case file.

Each entry names a quantity of the case's run (refmodel.case.expectations.EXPECT_QUANTITIES), its
value, a tolerance (relative, with an absolute floor) and where the value comes from:

- ``closed_form:NAME``: refmodel.closed_forms recomputes it from the case; the stored
  value must agree with that to STORED_AGREEMENT, and the run is held to the recomputed
  value;
- ``converged``: the converged mode (refmodel.converged) solves the case again; the
  stored value must agree with it to STORED_AGREEMENT;
- ``liggghts-3.8``: measured in a LIGGGHTS 3.8 run, as the entry's note says;
- ``regression``: our own output, kept to see it change; ``attrition expect --update``
  rewrites these values, and only these.

The run is the case as ``attrition run`` runs it (the default integration mode), once
per case; the converged mode runs once per case that asks for it.

The vocabulary's and the closed forms' tables of cases/README.md are generated here
from EXPECT_QUANTITIES and CLOSED_FORMS: ``python -m refmodel.study.expect_tables --write``.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache, partial
from pathlib import Path

import numpy as np

from refmodel.case.errors import CaseError
from refmodel.case.expectations import EXPECT_QUANTITIES, Expectation
from refmodel.case.files import load_case_data, parse_case
from refmodel.case.model import Case
from refmodel.integrate.converged import converged_bodies
from refmodel.integrate.outcome import ContactOutcome, measure
from refmodel.integrate.results import RESULT_ARRAYS, Result
from refmodel.integrate.runner import run_case
from refmodel.study.closed_forms import NotApplicable, evaluate
from refmodel.write import atomic_write

#: How closely a stored closed-form or converged value must equal the recomputed one,
#: relative (or within the entry's floor): the stored number is written to 10 digits
#: or more, and the converged mode (rtol 1e-12) repeats itself far closer.
STORED_AGREEMENT = 1e-9

#: Components of the per-particle vector quantities.
AXIS = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class EntryCheck:
    """One entry held against one path: ``run`` (the fixed-step run) or ``converged``."""

    index: int  # position in the case's expect list
    entry: Expectation
    path: str
    reference: float  # what the path is held to (a closed form recomputed, else the value)
    got: float  # nan where nothing could be measured
    allowed: float
    problem: str | None = None  # why the entry fails beyond its number, if it does

    @property
    def error(self) -> float:
        return abs(self.got - self.reference)

    @property
    def passed(self) -> bool:
        return self.problem is None and self.error <= self.allowed


@dataclass
class CaseChecks:
    """Every entry of one case, checked."""

    case: str
    checks: list[EntryCheck] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)


# -- what a run gives --------------------------------------------------------------------


def _index(case: Case, entry: Expectation) -> int | None:
    """The 0-based body index of the entry's particle id."""
    return None if entry.particle is None else case.body_ids.index(entry.particle)


#: The scene quantities a state of the bodies gives (scene_value).
STATE_SCENE_QUANTITIES = (
    "momentum_x",
    "momentum_y",
    "momentum_z",
    "com_x",
    "com_y",
    "com_z",
    "kinetic_energy",
)


def scene_value(
    quantity: str,
    mass: np.ndarray,
    radius: np.ndarray,
    x: np.ndarray | None,
    v: np.ndarray,
    omega: np.ndarray,
) -> float:
    """``quantity`` (one of STATE_SCENE_QUANTITIES) of bodies of masses ``mass`` (kg)
    and radii ``radius`` (m), (n,), at positions ``x`` (m; None where not known),
    velocities ``v`` (m/s) and spins ``omega`` (rad/s), (n, 3)."""
    if quantity.startswith("momentum_"):
        return math.fsum(mass * v[:, AXIS[quantity[-1]]])
    if quantity.startswith("com_"):
        assert x is not None, "the centre of mass needs the positions"
        return math.fsum(mass * x[:, AXIS[quantity[-1]]]) / math.fsum(mass)
    if quantity == "kinetic_energy":
        return math.fsum(
            [
                *(0.5 * mass * np.einsum("ij,ij->i", v, v)),
                *(0.2 * mass * radius**2 * np.einsum("ij,ij->i", omega, omega)),
            ]
        )
    raise ValueError(f"{quantity} is not one of {', '.join(STATE_SCENE_QUANTITIES)}")


def _peak_force(result: Result, k: int) -> float:
    """N: the largest m |dv/dt - g| of body k over the run's steps (velocity Verlet's
    dv over a step is dt times the mean of two force evaluations)."""
    traj = result.trajectory
    assert traj is not None
    s = result.scene
    accel = np.diff(traj.v[:, k, :], axis=0) / s.dt - s.gravity
    return float(s.particles.mass[k] * np.linalg.norm(accel, axis=1).max())


def run_value(
    result: Result, outcome: Callable[[], ContactOutcome], quantity: str, k: int | None
) -> float:
    """``quantity`` of body index ``k`` (or of the contact or scene) in a fixed-step run;
    ``outcome()`` gives its first contact's measures (the run kept its trajectory)."""
    p = result.scene.particles
    of = EXPECT_QUANTITIES[quantity].of
    if of == "contact":
        return float(getattr(outcome(), quantity))
    if of == "scene":
        if quantity in STATE_SCENE_QUANTITIES:
            return scene_value(quantity, p.mass, p.radius, p.x, p.v, p.omega)
        if quantity == "impacts":
            return float(len(result.impacts))
        return float(result.attrition.max())  # attrition_max
    assert k is not None
    if quantity in AXIS:
        return float(p.x[k, AXIS[quantity]])
    if quantity.startswith("omega"):
        return float(p.omega[k, AXIS[quantity[-1]]])
    if quantity in ("vx", "vy", "vz"):
        return float(p.v[k, AXIS[quantity[-1]]])
    if quantity == "peak_force":
        return _peak_force(result, k)
    if quantity in ("radius", "mass"):
        return float(getattr(p, quantity)[k])
    # only the one array asked for is built (each is a Result property)
    return float(getattr(result, RESULT_ARRAYS.get(quantity, quantity))[k])


@dataclass(frozen=True)
class Converged:
    """The converged mode's outcome, with the bodies' radii (m) and masses (kg)."""

    outcome: ContactOutcome
    radius: np.ndarray
    mass: np.ndarray

    def value(self, quantity: str, k: int | None) -> float:
        out, of = self.outcome, EXPECT_QUANTITIES[quantity].of
        if of == "contact":
            return float(getattr(out, quantity))
        if of == "scene":
            if quantity == "attrition_max":
                return float(out.attrition.max())
            # the converged mode gives no positions, nor the centre of mass
            return scene_value(quantity, self.mass, self.radius, None, out.velocity, out.omega)
        assert k is not None
        if quantity.startswith("omega"):
            return float(out.omega[k, AXIS[quantity[-1]]])
        if quantity in ("vx", "vy", "vz"):
            return float(out.velocity[k, AXIS[quantity[-1]]])
        arrays = {
            "radius": self.radius,
            "mass": self.mass,
            "attrition": out.attrition,
            "attrition_erosive": out.xi_erosive,
            "attrition_abrasive": out.xi_abrasive,
        }
        return float(arrays[quantity][k])


def solve_converged(case: Case) -> Converged:
    """The converged mode on ``case`` (refmodel.converged; UnsupportedCase if refused)."""

    out, radius, mass = converged_bodies(case)
    return Converged(out, radius, mass)


# -- checking ---------------------------------------------------------------------------


def needs_trace(case: Case) -> bool:
    """Whether some entry needs every step's state (first-contact measures, peak force)."""
    return any(
        EXPECT_QUANTITIES[e.quantity].of == "contact" or e.quantity == "peak_force"
        for e in case.expect
    )


def run_for(case: Case, progress: Callable[[int, int], None] | None = None) -> Result:
    """The run the entries apply to: the case as ``attrition run`` runs it."""
    return run_case(case, progress=progress, trace=needs_trace(case))


def _measured_once(run: Result) -> Callable[[], ContactOutcome]:
    """The run's first-contact outcome (refmodel.integrate.outcome.measure), measured on
    first use."""
    return cache(partial(measure, run))


def _stored_disagrees(entry: Expectation, recomputed: float, what: str) -> str | None:
    if abs(entry.value - recomputed) <= entry.allowed(recomputed, STORED_AGREEMENT):
        return None
    return f"the stored value {entry.value!r} is not the {what}'s {recomputed!r}"


def check_case(case: Case, result: Result | None = None) -> CaseChecks:
    """Every ``[[expect]]`` entry of ``case``, against one run (``result``, else run
    here) and, where asked, one converged solution."""
    out = CaseChecks(case.name)
    if not case.expect:
        return out
    run = result if result is not None else run_for(case)
    outcome = _measured_once(run)

    conv: Converged | None = None
    conv_error: str | None = None
    if any(e.uses_converged for e in case.expect):
        try:
            conv = solve_converged(case)
        except CaseError as err:  # UnsupportedCase: the converged mode refuses the scene
            conv_error = f"the converged mode refuses the case: {err}"
    nan = float("nan")
    for n, e in enumerate(case.expect):
        k = _index(case, e)
        reference, problem = e.value, None
        name = e.closed_form
        if name is not None:
            try:
                reference = evaluate(name, case, e.quantity, k)
                problem = _stored_disagrees(e, reference, f"closed form {name}")
            except NotApplicable as err:
                problem = str(err)
        elif e.source == "converged":
            if conv is None:
                problem = conv_error
            else:
                reference = conv.value(e.quantity, k)
                problem = _stored_disagrees(e, reference, "converged mode")
        try:
            got = run_value(run, outcome, e.quantity, k)
        except ValueError as err:  # measure: no contact to measure
            got, problem = nan, problem or str(err)
        out.checks.append(EntryCheck(n, e, "run", reference, got, e.allowed(reference), problem))
        if e.converged_tolerance is not None:
            got_c = nan if conv is None else conv.value(e.quantity, k)
            allowed = e.allowed(reference, e.converged_tolerance)
            out.checks.append(
                EntryCheck(n, e, "converged", reference, got_c, allowed, problem or conv_error)
            )
    return out


# -- regenerating the regression values --------------------------------------------------


class UpdateError(CaseError):
    """A case file whose regression values cannot be rewritten; the message says why."""


@dataclass(frozen=True)
class Update:
    """One regression value rewritten."""

    index: int
    entry: Expectation
    old: float
    new: float


_HEADER = re.compile(r"^\s*\[\[\s*expect\s*\]\]\s*(#.*)?$")
_TABLE = re.compile(r"^\s*\[")
_VALUE = re.compile(r"^(\s*value\s*=\s*)([^\s#]+)(.*)$", re.DOTALL)


def _value_lines(lines: list[str], count: int, path: Path) -> list[int]:
    """The line of ``value = ...`` of each ``[[expect]]`` table, in order."""
    found: list[int | None] = []
    inside = False
    for n, line in enumerate(lines):
        if _HEADER.match(line):
            found.append(None)
            inside = True
        elif _TABLE.match(line):
            inside = False
        elif inside and _VALUE.match(line):
            if found[-1] is not None:
                raise UpdateError(f"{path}: expect[{len(found) - 1}]: value is given twice")
            found[-1] = n
    values = [v for v in found if v is not None]
    if len(found) != count or len(values) != count:
        raise UpdateError(
            f"{path}: --update rewrites entries written as [[expect]] tables, each with "
            "'value = NUMBER' on a line of its own"
        )
    return values


def regression_updates(
    case: Case, progress: Callable[[int, int], None] | None = None
) -> list[Update]:
    """The regression entries of ``case`` whose value a fresh run gives differently."""
    if not any(e.source == "regression" for e in case.expect):
        return []
    run = run_for(case, progress)
    outcome = _measured_once(run)

    updates = []
    for n, e in enumerate(case.expect):
        if e.source != "regression":
            continue
        new = run_value(run, outcome, e.quantity, _index(case, e))
        if not math.isfinite(new):
            raise UpdateError(f"{case.name}: expect[{n}]: the run gives {new} for {e.quantity}")
        if new != e.value:
            updates.append(Update(n, e, e.value, new))
    return updates


def update_file(
    path: str | Path, progress: Callable[[int, int], None] | None = None
) -> list[Update]:
    """Rewrite the regression values of the case file ``path`` from a fresh run, in
    place: only the number after ``value =`` of those entries changes, every other byte
    stays. The file is replaced atomically, and only if the rewritten text parses to
    the same case with just those values changed. Raises UpdateError if the case has no
    regression entry (other sources are never regenerated) or its entries are not
    written as ``[[expect]]`` tables with ``value`` on a line of its own."""
    path = Path(path)
    case, _ = load_case_data(path)
    if not any(e.source == "regression" for e in case.expect):
        raise UpdateError(
            f"{path}: no regression entry; --update rewrites only regression values "
            "(closed_form, converged and liggghts-3.8 values are never regenerated)"
        )
    raw = path.read_bytes()
    text = raw.decode("utf-8")
    lines = text.splitlines(keepends=True)
    where = _value_lines(lines, len(case.expect), path)
    updates = regression_updates(case, progress=progress)
    for u in updates:
        n = where[u.index]
        m = _VALUE.match(lines[n])
        assert m is not None
        lines[n] = m.group(1) + repr(u.new) + m.group(3)
    new_text = "".join(lines)
    _verify(case, new_text, updates, path)
    if updates:
        atomic_write(path, new_text.encode("utf-8"), in_place=True)
    return updates


def _verify(case: Case, text: str, updates: list[Update], path: Path) -> None:
    """The rewritten text must give the case with exactly the updated values changed."""
    try:
        rewritten = parse_case(tomllib.loads(text), str(path))
    except (tomllib.TOMLDecodeError, CaseError) as err:  # a bug here, not the user's
        raise UpdateError(f"{path}: the rewritten file does not parse: {err}") from None
    want = case.model_dump(by_alias=True)
    for u in updates:
        want["expect"][u.index]["value"] = u.new
    if rewritten.model_dump(by_alias=True) != want:
        raise UpdateError(f"{path}: rewriting the values would change more than the values")
