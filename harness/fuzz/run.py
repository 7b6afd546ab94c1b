"""Random scenes in a production engine against the reference (``attrition fuzz``).

Hand-chosen cases miss what nobody thought of; this module searches instead. It draws
valid two-body scenes across the keyword space (:func:`random_scene`): Hertz or Hooke,
sphere-sphere or sphere-wall, sizes, densities, speeds, impact angles and spins, every
setting of ``tangential history/attrition`` on or off, and the limits placed at the
edge of what the impact reaches (a velocityLimit within 1 % of the normal speed, a
forceLimit near the peak force, an attritionLimit the run may or may not reach). A
scene the engine cannot run (its limits: ``not_runnable``) is drawn again; the counts
of those are reported.

The scenes run as ensembles (harness.check.ensemble: one engine process for many members,
and one reference ensemble), compared member by member at the last step with the
single-case tolerances. Each disagreeing scene is then shrunk (:func:`shrink`): the
simplifications of :data:`SIMPLIFICATIONS` are tried one after the other, and each is
kept if the scene, checked alone as ``attrition check`` checks it (every sample, not
only the last), still disagrees. What is left is written as a case file that
reproduces the disagreement with ``attrition check FILE --engine ENGINE``.

Everything is drawn from one NumPy generator seeded with the run's seed, in a fixed
order: the same seed gives the same scenes on every machine."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.check.compare import check_case
from harness.check.ensemble import EnsembleCheck, check_ensemble
from harness.engines.protocol import ProductionEngine
from harness.fuzz.draw import draw
from harness.fuzz.shrink import shrink
from refmodel.case.model import Case
from refmodel.case.writer import case_toml

#: the seed ``attrition fuzz`` uses when given none
DEFAULT_SEED = 20261217


#: disagreements shrunk by default (each some SHRINK_BUDGET engine runs; the others
#: are written as drawn)
SHRINK_AT_MOST = 3


#: disagreements confirmed by a check alone at most (the rest are reported unconfirmed)
RECHECK_AT_MOST = 20


@dataclass
class Disagreement:
    """A scene engine and reference disagree on."""

    member: int
    case: str
    quantity: str
    #: its error as a multiple of the tolerance, at the last step
    ratio: float
    error: str | None = None
    #: whether it disagrees checked alone too (beyond RECHECK_AT_MOST: not rechecked)
    confirmed: bool = False
    #: the case file written (shrunk, or as drawn beyond SHRINK_AT_MOST)
    path: Path | None = None
    shrunk: bool = False
    shrink_checks: int = 0
    #: the settings and values the shrunk scene still has
    uses: list[str] = field(default_factory=list)


@dataclass
class FuzzResult:
    engine: str
    binary: str
    seed: int
    scenes: int
    refused: dict[str, int]
    disagreements: list[Disagreement]
    engine_s: float
    reference_s: float
    wall_s: float
    kinds: dict[str, int] = field(default_factory=dict)
    #: scenes that differed in the ensemble but agree checked alone
    agree_alone: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return not self.disagreements

    def summary(self) -> dict[str, Any]:
        return {
            "engine": self.engine,
            "binary": self.binary,
            "seed": self.seed,
            "scenes": self.scenes,
            "kinds": self.kinds,
            "refused_draws": self.refused,
            "differ_in_ensemble_only": self.agree_alone,
            "disagreements": [
                {
                    "case": d.case,
                    "quantity": d.quantity,
                    "ratio_to_tolerance": d.ratio,
                    "error": d.error,
                    "file": None if d.path is None else d.path.name,
                    "confirmed_alone": d.confirmed,
                    "shrunk": d.shrunk,
                    "shrink_checks": d.shrink_checks,
                    "uses": d.uses,
                }
                for d in self.disagreements
            ],
            "engine_s": self.engine_s,
            "reference_s": self.reference_s,
            "wall_s": self.wall_s,
            "passed": self.passed,
        }


def uses(data: dict[str, Any]) -> list[str]:
    """What a scene switches on: its on settings and its non-zero severities and limits."""
    out = [f"{k}={v}" for k, v in data["contact"].get("settings", {}).items()]
    out.append(f"normal={data['contact'].get('normal', 'hertz')}")
    for inter in data["interactions"].values():
        for key, value in inter.items():
            if key not in ("coefficientRestitution", "coefficientFriction") and value:
                out.append(key)
    return sorted(set(out))


Bad = tuple[int, str, float, str | None]


@dataclass
class Checked:
    """The members that disagree, each (member, worst quantity, its error as a multiple
    of its tolerance, the engine's error if it failed), and the wall times (s)."""

    bad: list[Bad]
    engine_s: float = 0.0
    reference_s: float = 0.0
    processes: int = 0


def check_scenes(
    cases: list[Case],
    engine: ProductionEngine,
    binary: str,
    workroot: Path,
    tick: Callable[[int], None] | None = None,
) -> Checked:
    """Run ``cases`` as ensembles in ``engine`` and in the reference, in groups of one
    mechanics-only reason; a group whose engine run fails is run again member by
    member, to name the members that fail. ``tick(members)`` after each group."""
    by_reason: dict[str | None, list[int]] = {}
    for k, c in enumerate(cases):
        by_reason.setdefault(engine.mechanics_only_reason(c), []).append(k)
    out = Checked([])

    def run(indices: list[int], where: str) -> EnsembleCheck:
        result = check_ensemble([cases[k] for k in indices], engine, binary, workroot / where)
        out.engine_s += result.engine_s
        out.reference_s += result.reference_s
        out.processes += result.processes
        return result

    for g, indices in enumerate(by_reason.values()):
        result = run(indices, f"g{g}")
        if tick is not None:
            tick(len(indices))
        if result.error is None:
            out.bad += _bad_members(result, indices)
            continue
        for k in indices:
            out.bad += _bad_members(run([k], f"m{k}"), [k])
    out.bad.sort()
    return out


def _bad_members(result: EnsembleCheck, indices: list[int]) -> list[Bad]:
    if result.error is not None:
        return [(indices[0], "", math.inf, result.error)]
    out: list[Bad] = []
    for check in result.members:
        if not check.passed:
            ratio, quantity = check.worst_quantity
            out.append((indices[check.member], quantity, ratio, None))
    return out


def check_alone(
    cases: list[Case],
    engine: ProductionEngine,
    binary: str,
    workroot: Path,
    tick: Callable[[int], None] | None = None,
) -> Checked:
    """Each case checked alone as ``attrition check`` checks it (every sample)."""
    out = Checked([])
    for k, case in enumerate(cases):
        report = check_case(case, engine, binary, workroot / f"a{k}")
        out.engine_s += report.engine_s
        out.reference_s += report.reference_s
        out.processes += 1
        if report.not_runnable is None and not report.passed:
            ratios = {
                q.name: q.max_rel / q.tolerance if q.tolerance > 0 else math.inf
                for q in report.quantities
                if not q.passed
            }
            name = max(ratios, key=lambda q: ratios[q], default="")
            out.bad.append((k, name, ratios.get(name, math.inf), report.error))
        if tick is not None:
            tick(1)
    return out


def disagrees_alone(
    engine: ProductionEngine, binary: str, workroot: Path
) -> Callable[[Case], bool]:
    """Whether a case, checked alone as ``attrition check`` checks it (every sample),
    fails in ``engine``; each check in a folder of its own under ``workroot``."""
    counter = iter(range(10**9))

    def disagrees(case: Case) -> bool:
        report = check_case(case, engine, binary, workroot / f"alone_{next(counter)}")
        return report.not_runnable is None and not report.passed

    return disagrees


def run_fuzz(
    engine: ProductionEngine,
    binary: str,
    n: int,
    seed: int,
    workroot: Path,
    out: Path | None = None,
    progress: Callable[[str], None] | None = None,
    tick: Callable[[int], None] | None = None,
    shrink_at_most: int = SHRINK_AT_MOST,
    assemblies: bool = False,
) -> FuzzResult:
    """Draw ``n`` scenes with ``seed``, run them in ``engine`` (``binary``) and in the
    reference, shrink the first ``shrink_at_most`` disagreements and write them all
    into ``out`` (a case file each, and fuzz.json). ``progress(message)`` says what it
    does; ``tick(members)`` counts the members checked. The members the ensemble flags
    are checked alone until ``shrink_at_most`` (at least 1) disagree alone too, or
    RECHECK_AT_MOST were checked; those after are reported as the ensemble found them.
    With ``assemblies``, small assemblies (:func:`random_assembly`), each checked alone
    (``attrition check``'s comparison of every sample, the assemblies' tolerances)."""
    say = progress or (lambda _: None)
    started = time.perf_counter()
    drawn = draw(engine, n, seed, assemblies=assemblies)
    kinds: dict[str, int] = {}
    for c in drawn.cases:
        kind = "assembly" if len(c.bodies) > 2 else "sphere-wall" if c.walls else "sphere-sphere"
        kinds[kind] = kinds.get(kind, 0) + 1
    say(f"{n} scenes drawn with seed {seed} ({kinds}; {sum(drawn.refused.values())} refused)")
    if assemblies:
        checked = check_alone(drawn.cases, engine, binary, workroot / "assemblies", tick)
    else:
        checked = check_scenes(drawn.cases, engine, binary, workroot, tick)
    say(
        f"checked: {len(checked.bad)} disagree ({checked.processes} {engine.name} processes, "
        f"{checked.engine_s:.1f} s; reference {checked.reference_s:.1f} s)"
    )
    # The ensemble is a fast screen: a member shifted in space rounds differently, and
    # an ill-conditioned scene (a contact at the edge of sticking) can then differ at
    # 1e-9. A member is a disagreement when it also disagrees checked alone, as
    # ``attrition check`` checks it.
    disagrees = disagrees_alone(engine, binary, workroot / "alone")
    disagreements: list[Disagreement] = []
    agree_alone: list[str] = []
    for k, quantity, ratio, error in checked.bad:
        d = Disagreement(k, drawn.cases[k].name, quantity, ratio, error)
        confirmed = sum(x.confirmed for x in disagreements)
        if len(disagreements) < RECHECK_AT_MOST and confirmed < max(shrink_at_most, 1):
            if not disagrees(drawn.cases[k]):
                agree_alone.append(d.case)
                continue
            d.confirmed = True
        disagreements.append(d)
    if agree_alone:
        say(f"{len(agree_alone)} differ in the ensemble only and agree checked alone")
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        for stale in [*out.glob("fuzz_*.toml"), out / "fuzz.json"]:
            stale.unlink(missing_ok=True)
    for rank, d in enumerate(disagreements):
        data = drawn.data[d.member]
        if rank < shrink_at_most and d.confirmed:
            say(f"shrinking {d.case} ({d.quantity or d.error})")
            data, d.shrink_checks = shrink(data, disagrees)
            d.shrunk = True
        d.uses = uses(data)
        if out is not None:
            d.path = out / f"{d.case}.toml"
            note = (
                f"attrition fuzz --engine {engine.name} --seed {seed}: scene {d.member}"
                f"{', shrunk' if d.shrunk else ''}; {d.quantity or d.error} disagrees.\n"
                f"Reproduce: attrition check {d.path.name} --engine {engine.name}"
            )
            d.path.write_text(case_toml(data, note))
    result = FuzzResult(
        engine.name,
        binary,
        seed,
        n,
        drawn.refused,
        disagreements,
        checked.engine_s,
        checked.reference_s,
        time.perf_counter() - started,
        kinds,
        agree_alone,
    )
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "fuzz.json").write_text(json.dumps(result.summary(), indent=2) + "\n")
    return result
