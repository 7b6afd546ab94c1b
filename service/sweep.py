"""Sweeps for the service: the spec from a request, the limits, then the members run by
``refmodel`` on a worker, answered as JSON columns or as sweep.csv's bytes.

Everything a request can get wrong is found before any work starts, on the event loop
and in microseconds: the axes' structure and values (service.schemas.SweepAxis, with
refmodel.study.sweep's own reasons), the members count and members x steps (from the
axes' counts alone, before any value is generated), the paths, then
refmodel.study.sweep.spec.make_sweep.
Building and validating every member (some 0.15 ms each) and the run happen on the
worker, within the wall-clock limit; an invalid member is a 422 from there.

Units: those of refmodel.study.sweep.table's columns (SI, attrition as a volume fraction,
impact.angle in degrees).
"""

from __future__ import annotations

import csv
import io
import math
import re
import time
from typing import Any

import numpy as np
import orjson
from fastapi.exceptions import RequestValidationError
from fastapi.responses import Response

from refmodel.case.model import Case
from refmodel.integrate.ensemble import MemberResult
from refmodel.integrate.modes import fixed_step_mode
from refmodel.integrate.run_warnings import UnresolvedRun
from refmodel.study.sweep.chunks import run_chunks
from refmodel.study.sweep.errors import SweepError
from refmodel.study.sweep.paths import resolve_path
from refmodel.study.sweep.spec import AxisSpec, Sweep, make_sweep
from refmodel.study.sweep.table import columns, rows
from refmodel.study.sweep.values import Values
from service.errors import Problems, invalid
from service.jobs import Deadline, WorkQueue
from service.schemas import SweepRequest
from service.settings import Settings
from service.simulation import refused

CSV_MEDIA_TYPE = "text/csv; charset=utf-8"
#: an axis's label in refmodel.study.sweep's messages: ``axes[k]: reason``
_LABELED = re.compile(r"axes\[(\d+)\]: (.*)", re.DOTALL)

#: the columns of sweep.csv that hold text, not numbers
TEXT_COLUMNS = ("no_contact", "warnings")
#: the case fields a member's number of steps follows
STEP_FIELDS = (("simulation", "duration"), ("simulation", "timestep"))


def axis_specs(req: SweepRequest) -> list[AxisSpec]:
    """The request's axes as refmodel.study.sweep's; each labelled ``axes[k]``, the field's
    path in the request, which the sweep module's messages then begin with."""
    specs = []
    for k, axis in enumerate(req.axes):
        ((kind, numbers),) = axis.given()  # exactly one: checked by the schema
        specs.append(AxisSpec(axis.path, Values(kind, tuple(numbers)), f"axes[{k}]"))
    return specs


def planned_members(specs: list[AxisSpec], combine: str) -> int:
    """The members the axes make, from their counts alone (no value generated): their
    product, or for a zip the longest axis (unequal lengths are refused later)."""
    counts = [s.values.count for s in specs]
    return max(counts) if combine == "zip" else math.prod(counts)


def check_members(specs: list[AxisSpec], combine: str, settings: Settings) -> int:
    """422 when the axes make more members than ``sweep_max_members`` or an axis has
    more values (its values would be generated, and held, before the product is known
    to be too large); else the count."""
    problems: Problems = []
    for k, s in enumerate(specs):
        if s.values.count > settings.sweep_max_members:
            problems.append(
                (
                    ("axes", k, s.values.kind),
                    f"{s.values.count} values exceed the limit of "
                    f"{settings.sweep_max_members} members (sweep_max_members)",
                )
            )
    members = planned_members(specs, combine)
    if not problems and members > settings.sweep_max_members:
        counts = " x ".join(str(s.values.count) for s in specs)
        shown = f"{counts} = {members}" if combine == "product" and len(specs) > 1 else members
        problems.append(
            (
                "axes",
                f"the sweep has {shown} members, over the limit of "
                f"{settings.sweep_max_members} (sweep_max_members)",
            )
        )
    if problems:
        raise invalid(problems)
    return members


def check_paths(case: Case, specs: list[AxisSpec]) -> None:
    """422 naming ``axes[k].path`` for each path that is not a numeric field of the
    case (refmodel.study.sweep.paths.resolve_path's reason, the one make_sweep would give)."""
    problems: Problems = []
    for k, s in enumerate(specs):
        if s.path.startswith("impact."):
            continue  # a helper, or not one: make_sweep says which
        try:
            resolve_path(case, s.path)
        except ValueError as err:
            problems.append((("axes", k, "path"), str(err)))
    if problems:
        raise invalid(problems)


def sweep_error(err: SweepError) -> RequestValidationError:
    """A SweepError as a 422: ``axes[k]: reason`` names axis k, a zip of unequal
    lengths names combine, a case the ensemble cannot run names the case."""
    text = str(err)
    labeled = _LABELED.fullmatch(text)
    if labeled:
        return invalid([(("axes", int(labeled[1])), labeled[2])])
    if text.startswith("zipped axes"):
        return invalid([("combine", text)])
    if text.startswith("case "):
        return invalid([("case", text.partition(": ")[2] or text)])
    return invalid([("axes", text)])


def build_sweep(req: SweepRequest, settings: Settings) -> Sweep:
    """The sweep a validated request asks for, within the members limit; 422 otherwise."""
    specs = axis_specs(req)
    check_members(specs, req.combine, settings)
    check_paths(req.case, specs)
    try:
        return make_sweep(req.case, specs, req.combine, req.seed)
    except SweepError as err:
        raise sweep_error(err) from None


def most_steps(sweep: Sweep) -> int:
    """The most time steps a member takes: the base case's, or with an axis on
    ``simulation.duration`` or ``simulation.timestep`` the longest duration over the
    shortest step (member by member for a zip), so that the bound holds for every
    member without building one."""
    sim = sweep.case.simulation
    duration, timestep = np.array([sim.duration]), np.array([sim.timestep])
    for axis in sweep.axes:
        if axis.target is not None and axis.target.keys == STEP_FIELDS[0]:
            duration = axis.values
        if axis.target is not None and axis.target.keys == STEP_FIELDS[1]:
            timestep = axis.values
    if sweep.combine == "zip":
        return int(np.max(np.round(duration / timestep)))
    return round(float(duration.max()) / float(timestep.min()))


def check_work(sweep: Sweep, settings: Settings) -> None:
    """422 when members x steps exceeds ``sweep_max_work`` or a member's steps exceed
    ``sweep_max_steps``, naming the limit, the members, the steps and the product."""
    members, steps = sweep.total, most_steps(sweep)
    problems: Problems = []
    timed = [
        k for k, a in enumerate(sweep.axes) if a.target is not None and a.target.keys in STEP_FIELDS
    ]
    if steps > settings.sweep_max_steps:
        problems.append(
            (
                # the base case's duration, unless an axis sets it
                ("axes", timed[0]) if timed else ("case", "simulation"),
                f"a member takes {steps} steps, over the limit of "
                f"{settings.sweep_max_steps} steps a member (sweep_max_steps)",
            )
        )
    if members * steps > settings.sweep_max_work:
        problems.append(
            (
                "axes",
                f"{members} members x {steps} steps = {members * steps} member-steps "
                f"exceeds the limit of {settings.sweep_max_work} (sweep_max_work)",
            )
        )
    if problems:
        raise invalid(problems)


def _cell(name: str, text: str) -> float | int | str | None:
    """A csv cell as JSON: the same number (``repr`` reads back exactly), an index, the
    no_contact reason, the warnings' codes; null for an empty cell and a number that is
    not finite."""
    if name in TEXT_COLUMNS:
        return text or None
    if text == "":
        return None
    if text.lstrip("-").isdigit():  # an index or a whole-number field (str of an int)
        return int(text)
    x = float(text)
    return x if math.isfinite(x) else None


def _axis(sweep: Sweep, k: int) -> dict[str, Any]:
    a = sweep.axes[k]
    return {
        "path": a.path,
        "unit": a.unit or "",
        "generator": a.given.kind,
        "arguments": [float(x) for x in a.given.spec()],
        "values": [float(x) for x in a.values],
    }


def run_table(
    sweep: Sweep, mode: str, deadline: Deadline
) -> tuple[list[list[str]], list[list[dict[str, Any]]], float]:
    """Build and validate every member (422 at the first invalid one, naming it), then
    run them in chunks: sweep.csv's rows, each member's warning records, and the run's
    wall-clock seconds. A member that cannot be physics refuses the sweep (422 naming
    the case's field and, in the message, the member)."""
    try:
        sweep.validate(progress=deadline.check)
    except SweepError as err:
        raise invalid([("axes", str(err))]) from None
    began = time.perf_counter()
    table: list[list[str]] = []
    found: list[list[dict[str, Any]]] = []
    stepping = fixed_step_mode(mode)
    try:
        for members, results in run_chunks(sweep, mode=stepping, progress=deadline.check):
            table.extend(rows(sweep, members, results))
            found.extend(_records(r) for r in results)
    except UnresolvedRun as err:
        raise refused(err, "case") from None
    return table, found, time.perf_counter() - began


def _records(result: MemberResult) -> list[dict[str, Any]]:
    return [w.record() for w in result.warnings]


def csv_bytes(sweep: Sweep, table: list[list[str]]) -> bytes:
    """sweep.csv as ``attrition sweep`` writes it (refmodel.study.sweep.table.StreamedCsv:
    the csv module's quoting, "\\n" line ends, UTF-8)."""
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow([c.name for c in columns(sweep)])
    writer.writerows(table)
    return text.getvalue().encode("utf-8")


def json_bytes(
    sweep: Sweep,
    mode: str,
    table: list[list[str]],
    elapsed: float,
    found: list[list[dict[str, Any]]] | None = None,
) -> bytes:
    """The SweepResponse's JSON, written from the rows (orjson: shortest round-trip
    decimals, the same doubles as the csv's ``repr``)."""
    cols = columns(sweep)
    return orjson.dumps(
        {
            "case": sweep.case.name,
            "mode": mode,
            "combine": sweep.combine,
            "members": sweep.total,
            "seed": sweep.seed,
            "axes": [_axis(sweep, k) for k in range(len(sweep.axes))],
            "columns": {
                c.name: [_cell(c.name, row[n]) for row in table] for n, c in enumerate(cols)
            },
            "units": {c.name: c.unit for c in cols},
            "sweep_hash": sweep.sweep_hash(mode),
            "elapsed_s": elapsed,
            "warnings": found if found is not None else [[] for _ in table],
        }
    )


def wants_csv(accept: str | None) -> bool:
    """Whether the client asked for text/csv (and not for JSON) in ``Accept``."""
    if not accept:
        return False
    kinds = [part.partition(";")[0].strip().lower() for part in accept.split(",")]
    return "text/csv" in kinds and "application/json" not in kinds


async def run_sweep(
    req: SweepRequest, settings: Settings, queue: WorkQueue, as_csv: bool
) -> Response:
    """The request's sweep within the service's limits, answered as JSON or CSV."""
    sweep = build_sweep(req, settings)
    check_work(sweep, settings)

    def job(deadline: Deadline) -> Response:
        table, found, elapsed = run_table(sweep, req.mode, deadline)
        if as_csv:
            return Response(csv_bytes(sweep, table), media_type=CSV_MEDIA_TYPE)
        return Response(
            json_bytes(sweep, req.mode, table, elapsed, found), media_type="application/json"
        )

    return await queue.run(Deadline(settings.sim_timeout_s), job)
