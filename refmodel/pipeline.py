"""Which stages a scene calls for, and why the others are left out.

The validated case decides: a stage runs only if the contact model and settings ask
for it and its coefficients can make it non-zero; ``simulation.effects``, when
given, restricts further. The integrator runs exactly the stages marked active.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .case import Case


@dataclass(frozen=True)
class Stage:
    """One stage of the time step: its name, whether it runs, and the reason."""

    name: str
    active: bool
    reason: str


@dataclass(frozen=True)
class Pipeline:
    """The compiled stages of a scene, in the order the time step runs them."""

    stages: tuple[Stage, ...]

    @cached_property
    def _active(self) -> frozenset[str]:
        return frozenset(s.name for s in self.stages if s.active)

    def active(self, name: str) -> bool:
        """Whether stage ``name`` runs."""
        return name in self._active

    @property
    def effects(self) -> list[str]:
        """Names of the active stages."""
        return [s.name for s in self.stages if s.active]

    @property
    def wear(self) -> bool:
        return self.active("erosion") or self.active("abrasion")

    def explain(self) -> str:
        width = max(len(s.name) for s in self.stages)
        return "\n".join(
            f"{'+' if s.active else '-'} {s.name:<{width}}  {s.reason}" for s in self.stages
        )


def compile_pipeline(case: Case) -> Pipeline:
    """The stages ``case`` calls for."""
    c = case.contact
    s = c.settings
    attrition = c.tangential_model.wears
    restrict = case.simulation.effects

    def severities(field: str) -> bool:
        values = [getattr(i, field) or 0.0 for i in case.interactions.values()]
        return bool(np.any(np.asarray(values) > 0.0))

    stages: list[Stage] = [
        Stage("contact_detection", True, "always: spheres and plane walls"),
        Stage("normal_force", True, f"normal model {c.normal}"),
        Stage("tangential_force", True, f"tangential model {c.tangential}"),
    ]

    def wear_stage(name: str, wanted: bool, why_not: str, why: str) -> None:
        if not attrition:
            stages.append(Stage(name, False, f"tangential {c.tangential} has no wear"))
        elif not wanted:
            stages.append(Stage(name, False, why_not))
        elif restrict is not None and name not in restrict:
            stages.append(Stage(name, False, "not listed in simulation.effects"))
        else:
            stages.append(Stage(name, True, why))

    wear_stage(
        "erosion",
        severities("erosive_wear_severity"),
        "erosiveWearSeverity is zero for every type pair",
        "erosiveWearSeverity > 0",
    )
    wear_stage(
        "abrasion",
        severities("abrasive_wear_severity"),
        "abrasiveWearSeverity is zero for every type pair",
        "abrasiveWearSeverity > 0",
    )
    any_wear = any(st.active for st in stages if st.name in ("erosion", "abrasion"))
    for name, keyword, attr in (
        ("attrition_limit", "useAttritionLimit", "use_attrition_limit"),
        ("coating", "coatingAttrition", "coating_attrition"),
        ("species", "coatingSpeciesName", "coating_species_name"),
        ("mass_change", "changeParticleMass", "change_particle_mass"),
        ("size_change", "changeParticleSize", "change_particle_size"),
    ):
        value = getattr(s, attr)
        on = value is not None if attr == "coating_species_name" else value == "on"
        if not on:
            wear_stage(name, False, f"{keyword} is off", "")
        elif not any_wear and attrition:
            stages.append(Stage(name, False, "no erosion or abrasion stage runs"))
        else:
            wear_stage(name, True, "", f"{keyword} {value}")
    heating = s.on("heating_tangential_history")
    if not heating:
        stages.append(Stage("heating", False, "heating_tangential_history is off"))
    elif restrict is not None and "heating" not in restrict:
        stages.append(Stage("heating", False, "not listed in simulation.effects"))
    else:
        stages.append(Stage("heating", True, "heating_tangential_history on"))
    return Pipeline(tuple(stages))
