"""A case run for a user: the stepper's run with the time-step advisor's warnings in
front of the run's own (``Result.warnings``, ``MemberResult.warnings``), so that every
warning travels with the numbers it concerns. ``attrition run``, the service, a sweep
and ``attrition check``'s reference run all run cases through here.

A run that cannot be physics is refused by the stepper (refmodel.integrate.run_warnings
.UnresolvedRun, a CaseError) unless ``allow_unresolved`` (refmodel.integrate.runner.run).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from refmodel.case.materials import build_tables
from refmodel.case.model import Case
from refmodel.contact.properties import PropertyTables
from refmodel.integrate.ensemble import MemberResult, material_key
from refmodel.integrate.results import Result
from refmodel.integrate.runner import run_case
from refmodel.study.advisor import Advice, advise, with_advice


def run_advised(case: Case, advice: Advice | None = None, **options: Any) -> Result:
    """``run_case(case, **options)`` with the advisor's warnings (``advice``, if the
    caller has it already, else :func:`refmodel.study.advisor.advise` of the case)."""
    advice = advise(case) if advice is None else advice
    return with_advice(run_case(case, **options), advice)


def advised_members(cases: Sequence[Case], results: Sequence[MemberResult]) -> list[MemberResult]:
    """Each member's result with its advisor's warnings in front of its own. The
    property tables are built once a material set (refmodel.integrate.ensemble
    .material_key): the advice then costs some 0.15 ms a member."""
    tables: dict[str, PropertyTables] = {}

    def tables_of(case: Case) -> PropertyTables:
        key = material_key(case)
        if key not in tables:
            tables[key] = build_tables(case)
        return tables[key]

    out = []
    for case, result in zip(cases, results, strict=True):
        found = advise(case, tables_of(case)).warnings
        out.append(replace(result, warnings=(*found, *result.warnings)) if found else result)
    return out
