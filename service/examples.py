"""Examples of the request bodies in the OpenAPI schema (``/docs`` offers them, and
tests/service/test_service_fuzz.py sends them and fuzzes from them).

Contacts are written here; a body that holds a case takes a bundled case as
``cases/`` has it, loaded when the service is imported, so that the examples stay
valid as the cases change. The cases chosen are the cheapest to run (fewest particle
x steps), so that an example answers in a fraction of a second. Each example is an
OpenAPI Example Object, ``{"summary": ..., "value": body}``, by name.
"""

from __future__ import annotations

from typing import Any

from refmodel.case.files import bundled_cases, load_case_data
from refmodel.case.model import Case
from refmodel.study.sweep.frame import impact_frame

Examples = dict[str, dict[str, Any]]

#: one contact of a 1 mm glass bead (SI units): every limit off, then on and acting
CONTACT: dict[str, Any] = {
    "normalForce": 2.0,
    "slidingDistance": 1e-3,
    "impactSpeed": 3.0,
    "density": 2500.0,
    "diameter": 1e-3,
    "abrasiveWearSeverity": 1e-3,
    "erosiveWearSeverity": 1e-6,
}
LIMITED: dict[str, Any] = {
    **CONTACT,
    "attritionSoFar": 1e-4,
    "useVelocityLimit": "on",
    "velocityLimit": 0.5,
    "useForceLimit": "on",
    "forceLimit": 0.1,
    "useAttritionLimit": "on",
    "attritionLimit": 0.5,
}
#: already near its attrition limit: the cap scales the increments down
CAPPED: dict[str, Any] = {
    **CONTACT,
    "impactSpeed": 30.0,
    "normalForce": 50.0,
    "attritionSoFar": 0.2,
    "useAttritionLimit": "on",
    "attritionLimit": 0.2000001,
}


def _example(summary: str, value: Any) -> dict[str, Any]:
    return {"summary": summary, "value": value}


WEAR: Examples = {
    "contact": _example("One contact, no limits", CONTACT),
    "limited": _example("Every limit on, the velocity and force limits below", LIMITED),
    "capped": _example("A contact the attrition limit caps", CAPPED),
}

#: the three contacts above as columns; the material's fields one number for all
WEAR_BATCH: Examples = {
    "columns": _example(
        "Three contacts as columns, the material's fields one number for all",
        {
            **{k: CONTACT[k] for k in ("density", "diameter")},
            **{k: CONTACT[k] for k in ("abrasiveWearSeverity", "erosiveWearSeverity")},
            **{
                k: [c.get(k, 0.0) for c in (CONTACT, LIMITED, CAPPED)]
                for k in ("normalForce", "slidingDistance", "impactSpeed", "attritionSoFar")
            },
            "useAttritionLimit": "on",
            "attritionLimit": CAPPED["attritionLimit"],
        },
    ),
    "limited": _example(
        "Two contacts, the velocity and force limits on, one column each",
        {
            **{k: [LIMITED[k], LIMITED[k] / 10] for k in ("normalForce", "impactSpeed")},
            "slidingDistance": [LIMITED["slidingDistance"]] * 2,
            **{k: LIMITED[k] for k in ("density", "diameter")},
            **{k: LIMITED[k] for k in ("abrasiveWearSeverity", "erosiveWearSeverity")},
            **{k: LIMITED[k] for k in ("useVelocityLimit", "velocityLimit")},
            **{k: LIMITED[k] for k in ("useForceLimit", "forceLimit")},
        },
    ),
}


def _cheapest() -> list[tuple[Case, dict[str, Any]]]:
    """The bundled cases, cheapest first (particles x steps, then name): each with its
    file's tables but ``[[expect]]``, the file's checks, which a run does not use."""
    loaded = [load_case_data(path) for path in bundled_cases()]
    loaded.sort(key=lambda c: (len(c[0].bodies) * c[0].simulation.steps, c[0].name))
    return [(case, {k: v for k, v in data.items() if k != "expect"}) for case, data in loaded]


def _has_frame(case: Case) -> bool:
    try:
        impact_frame(case)
    except ValueError:
        return False
    return True


_CASES = _cheapest()
#: the cheapest case of a sphere and walls, and the cheapest of two spheres
_WALL = next(((c, d) for c, d in _CASES if len(c.bodies) == 1 and c.walls), None)
_PAIR = next(((c, d) for c, d in _CASES if len(c.bodies) == 2), None)
_RUNS = [found for found in (_WALL, _PAIR) if found is not None]

#: the names of the bundled cases, cheapest first (a path parameter's examples)
CASE_NAMES: list[str] = [case.name for case, _ in _CASES]
#: the bundled cases of the simulate examples (the cheapest runs)
RUN_NAMES: list[str] = [case.name for case, _ in _RUNS]


def _simulate() -> Examples:
    out: Examples = {}
    for case, data in _RUNS:
        out[case.name] = _example(f"The bundled case {case.name}", {"case": data})
    if _WALL is not None:
        case, data = _WALL
        out[f"{case.name}_contacts"] = _example(
            f"The bundled case {case.name}, with its time series and contact columns",
            {"case": data, "timeseries": True, "contacts": True},
        )
    return out


def _sweep() -> Examples:
    """Sweeps of the cheapest case with an impact frame over the impact helpers, about
    the base case's own speed (m/s)."""
    base = next(((c, d) for c, d in _CASES if _has_frame(c)), None)
    if base is None:
        return {}
    case, data = base
    speed = impact_frame(case).speed
    return {
        "speed": _example(
            f"{case.name} at three impact speeds",
            {
                "case": data,
                "axes": [{"path": "impact.speed", "linspace": [speed / 2, 2 * speed, 3]}],
            },
        ),
        "speed_angle": _example(
            f"{case.name} at two speeds and two angles, every combination",
            {
                "case": data,
                "axes": [
                    {"path": "impact.speed", "values": [speed, 2 * speed]},
                    {"path": "impact.angle", "values": [0.0, 45.0]},
                ],
                "combine": "product",
            },
        ),
    }


SIMULATE: Examples = _simulate()
SWEEP: Examples = _sweep()
#: ``POST /v1/cases/{name}/run``'s optional body
RUN_OPTIONS: Examples = {
    "summary": _example("The summary only", {"timeseries": False}),
    "timeseries": _example("The summary and the time series", {"timeseries": True}),
}


def path_examples(names: list[str]) -> Examples:
    """Examples of a case name in the path."""
    return {name: _example(f"The bundled case {name}", name) for name in names}
