"""Small simulations for the service: the work limits, then ``refmodel`` on a worker.

Limits are checked on the validated case before any work starts (422 naming the
limit); the run itself is bounded by the work queue's wall-clock deadline (504).
"""

from __future__ import annotations

import math
from typing import Any

from refmodel.case.model import Case
from refmodel.integrate.output import summary, timeseries_rows
from refmodel.integrate.run_warnings import UnresolvedRun
from refmodel.study.runs import run_advised
from service.errors import Problems, invalid
from service.jobs import Deadline, WorkQueue
from service.schemas import SimulateResponse
from service.settings import Settings


def check_limits(case: Case, timeseries: bool, settings: Settings, field: str) -> None:
    """422 when ``case`` asks for more than the service allows; ``field`` is where the
    case sits in the request (for the error's path)."""
    n, steps = len(case.bodies), case.simulation.steps
    problems: Problems = []
    if n * steps > settings.sim_max_work:
        problems.append(
            (
                (field, "simulation"),
                f"{n} particles x {steps} steps = {n * steps} exceeds "
                f"the limit of {settings.sim_max_work} particle-steps (sim_max_work)",
            )
        )
    if timeseries:
        rows = n * (steps // case.simulation.output_every + 2)
        if rows > settings.sim_max_rows:
            problems.append(
                (
                    (field, "simulation", "output_every"),
                    f"the time series would have {rows} "
                    f"rows, over the limit of {settings.sim_max_rows} (sim_max_rows); "
                    "raise output_every or leave timeseries off",
                )
            )
    if problems:
        raise invalid(problems)


def refused(err: UnresolvedRun, field: str) -> Exception:
    """The 422 of a run refused as not physics, at the case field it names (within the
    request's ``field``: ``case.particles[0].velocity``)."""
    return invalid([((field, *err.loc), str(err))])


def _all_finite(value: Any) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, dict):
        return all(_all_finite(v) for v in value.values())
    if isinstance(value, list):
        return all(_all_finite(v) for v in value)
    return True


def _run(
    case: Case, timeseries: bool, field: str, deadline: Deadline, contacts: bool = False
) -> SimulateResponse:
    """The run and its answer, all on the worker: a long time series is checked and
    validated there, not on the event loop. ``contacts``: the time series has the
    contact columns (refmodel.case.outputs.CONTACT_SERIES). A run that cannot be physics
    (refmodel.integrate.run_warnings.UnresolvedRun) is a 422 naming the case's field."""
    try:
        result = run_advised(case, progress=deadline.check, contact_series=contacts)
    except UnresolvedRun as err:
        raise refused(err, field) from None
    out = summary(result)
    if timeseries:
        columns, rows = timeseries_rows(result)
        out["timeseries"] = {"columns": columns, "rows": rows}
    if not _all_finite(out):  # never answer NaN or inf
        raise invalid(
            [
                (
                    (field, "simulation", "timestep"),
                    "the run produced non-finite values; the timestep is probably "
                    "too large for the contacts",
                )
            ]
        )
    return SimulateResponse.model_validate(out)


async def simulate(
    case: Case,
    timeseries: bool,
    settings: Settings,
    queue: WorkQueue,
    field: str = "case",
    contacts: bool = False,
) -> SimulateResponse:
    """Run ``case`` within the service's limits; its summary (and time series, with
    the contact columns if ``contacts``)."""
    check_limits(case, timeseries, settings, field)
    return await queue.run(
        Deadline(settings.sim_timeout_s),
        lambda deadline: _run(case, timeseries, field, deadline, contacts),
    )
