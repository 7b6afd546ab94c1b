"""Effect gating: the 2,000-particle bed with the stages switched on one by one.
Each line's cost is measured in the same run as the line before it; a stage that
is off must cost nothing measurable (line 2 against line 1)."""

from __future__ import annotations

from typing import Any

from bench.scenes import dense_bed
from bench.step import stepping_ns
from refmodel.case.pipeline import compile_pipeline

N, STEPS, ROUNDS = 2000, 60, 3


def _lines() -> list[tuple[str, dict[str, Any]]]:
    settings: dict[str, Any] = {}
    inter: dict[str, Any] = {}
    material: dict[str, Any] = {}
    globals_: dict[str, Any] = {}
    out: list[tuple[str, dict[str, Any]]] = [
        ("history: mechanics only", {"tangential": "history"}),
    ]

    def add(label: str) -> None:
        out.append(
            (
                label,
                {
                    "tangential": "history/attrition",
                    "settings": dict(settings),
                    "interaction": dict(inter),
                    "material": dict(material),
                    "globals_": dict(globals_),
                },
            )
        )

    add("history/attrition, every wear stage off")
    inter["erosiveWearSeverity"] = 1e-7
    add("+ erosion")
    inter["abrasiveWearSeverity"] = 1e-3
    add("+ abrasion")
    settings["useAttritionLimit"] = "on"
    material["attritionLimit"] = 0.5
    add("+ attrition limit")
    settings["coatingAttrition"] = "on"
    material["maxMoisture"] = 0.1
    globals_["coatingInit"] = 0.01
    add("+ coating with moisture")
    settings["heating_tangential_history"] = "on"
    add("+ heating")
    settings["changeParticleMass"] = settings["changeParticleSize"] = "on"
    add("+ mass and size change")
    return out


def _time(kwargs: dict[str, Any]) -> tuple[float, list[str]]:
    case = dense_bed(N, STEPS, **kwargs)
    return stepping_ns(case, STEPS), compile_pipeline(case).effects


def run() -> list[dict[str, Any]]:
    lines = _lines()
    best = [float("inf")] * len(lines)
    effects: list[list[str]] = [[] for _ in lines]
    for _ in range(ROUNDS):  # interleaved rounds, best of each line
        for k, (_, kwargs) in enumerate(lines):
            ns, effects[k] = _time(kwargs)
            best[k] = min(best[k], ns)
    return [
        {"line": label, "ns": best[k], "effects": effects[k]} for k, (label, _) in enumerate(lines)
    ]


def report(rows: list[dict[str, Any]]) -> str:
    lines = [
        f"### Effect gating ({N:,}-particle bed, best of {ROUNDS} interleaved rounds)",
        "",
        "| stages | ns/particle-step | cost of this line |",
        "| --- | --- | --- |",
    ]
    previous = None
    for r in rows:
        cost = (
            ""
            if previous is None
            else f"{r['ns'] - previous:+.0f} ns ({r['ns'] / previous - 1:+.0%})"
        )
        lines.append(f"| {r['line']} | {r['ns']:.0f} | {cost} |")
        previous = r["ns"]
    return "\n".join(lines)
