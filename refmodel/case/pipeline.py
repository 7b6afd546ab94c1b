"""Which stages a scene calls for, and why the others are left out.

The validated case decides: a stage runs only if the contact model and settings ask
for it and its coefficients can make it non-zero; ``simulation.effects``, when
given, restricts further. The integrator runs exactly the stages marked active. A stage
is named by a :data:`StageName`: a force stage or an effect (refmodel.case.fields.Effect),
so that mypy refuses a misspelt ``pipeline.active("erosoin")``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal, get_args

import numpy as np

from refmodel.case.fields import Effect
from refmodel.case.model import Case
from refmodel.case.tables import ContactSettings, OnOffField, SettingField

#: the stages every scene runs: contact detection and the forces
ForceStage = Literal["contact_detection", "normal_force", "tangential_force"]
#: the name of a stage of the time step: a force stage or an effect (the stages that
#: ``simulation.effects`` may restrict)
StageName = Literal[ForceStage, Effect]

#: the wear stages, each fed by a wear severity: (stage, keyword, Interaction field)
SEVERITY_STAGES: tuple[tuple[Effect, str, str], ...] = (
    ("erosion", "erosiveWearSeverity", "erosive_wear_severity"),
    ("abrasion", "abrasiveWearSeverity", "abrasive_wear_severity"),
)
#: the stages a setting switches on that run only with erosion or abrasion: (stage,
#: keyword, ContactSettings attribute)
SETTING_STAGES: tuple[tuple[Effect, str, SettingField], ...] = (
    ("attrition_limit", "useAttritionLimit", "use_attrition_limit"),
    ("coating", "coatingAttrition", "coating_attrition"),
    ("species", "coatingSpeciesName", "coating_species_name"),
    ("mass_change", "changeParticleMass", "change_particle_mass"),
    ("size_change", "changeParticleSize", "change_particle_size"),
)
#: the stage heating_tangential_history switches on, with or without wear
HEATING_STAGE: tuple[Effect, str, OnOffField] = (
    "heating",
    "heating_tangential_history",
    "heating_tangential_history",
)


def _check_stage_tables() -> None:
    """The tables above name every effect once (mypy checks that each name is one): an
    effect added to Effect and not to them fails the import."""
    named = sorted(stage for stage, _, _ in (*SEVERITY_STAGES, *SETTING_STAGES, HEATING_STAGE))
    if named != sorted(get_args(Effect)):
        raise TypeError(
            "SEVERITY_STAGES, SETTING_STAGES and HEATING_STAGE must name each Effect once"
        )


_check_stage_tables()


@dataclass(frozen=True)
class Stage:
    """One stage of the time step: its name, whether it runs, and the reason."""

    name: StageName
    active: bool
    reason: str


@dataclass(frozen=True)
class Pipeline:
    """The compiled stages of a scene, in the order the time step runs them."""

    stages: tuple[Stage, ...]

    @cached_property
    def _active(self) -> frozenset[StageName]:
        return frozenset(s.name for s in self.stages if s.active)

    def active(self, name: StageName) -> bool:
        """Whether stage ``name`` runs."""
        return name in self._active

    @property
    def effects(self) -> list[str]:
        """Names of the active stages."""
        return [s.name for s in self.stages if s.active]

    @property
    def wear(self) -> bool:
        return self.active("erosion") or self.active("abrasion")

    def staged_settings(self, case: Case) -> StagedSettings:
        """What of ``case`` (the case this pipeline is compiled from) runs these stages
        and no others: its settings with the setting of every stage left out off, and
        the wear severities of the wear stages left out (``simulation.effects``, or
        nothing to wear), which count as zero. The LIGGGHTS add-on is told these."""
        off: dict[str, str | None] = {
            attr: None if attr == "coating_species_name" else "off"
            for stage, _, attr in (*SETTING_STAGES, HEATING_STAGE)
            if not self.active(stage)
        }
        zeroed = frozenset(field for stage, _, field in SEVERITY_STAGES if not self.active(stage))
        return StagedSettings(case.contact.settings.model_copy(update=off), zeroed)

    def explain(self) -> str:
        width = max(len(s.name) for s in self.stages)
        return "\n".join(
            f"{'+' if s.active else '-'} {s.name:<{width}}  {s.reason}" for s in self.stages
        )


@dataclass(frozen=True)
class StagedSettings:
    """A case's settings and wear severities as its compiled stages run them
    (:meth:`Pipeline.staged_settings`)."""

    #: the case's settings, the setting of every stage left out off
    settings: ContactSettings
    #: the wear severities (Interaction fields) of the wear stages left out: zero
    zeroed: frozenset[str]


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

    def wear_stage(name: Effect, wanted: bool, why_not: str, why: str) -> None:
        if not attrition:
            stages.append(Stage(name, False, f"tangential {c.tangential} has no wear"))
        elif not wanted:
            stages.append(Stage(name, False, why_not))
        elif restrict is not None and name not in restrict:
            stages.append(Stage(name, False, "not listed in simulation.effects"))
        else:
            stages.append(Stage(name, True, why))

    for name, keyword, field in SEVERITY_STAGES:
        wear_stage(
            name, severities(field), f"{keyword} is zero for every type pair", f"{keyword} > 0"
        )
    any_wear = any(st.active for st in stages if st.name in ("erosion", "abrasion"))
    for name, keyword, attr in SETTING_STAGES:
        value = getattr(s, attr)
        on = value is not None if attr == "coating_species_name" else value == "on"
        if not on:
            wear_stage(name, False, f"{keyword} is off", "")
        elif not any_wear and attrition:
            stages.append(Stage(name, False, "no erosion or abrasion stage runs"))
        else:
            wear_stage(name, True, "", f"{keyword} {value}")
    name, keyword, attr = HEATING_STAGE
    if not s.on(attr):
        stages.append(Stage(name, False, f"{keyword} is off"))
    elif restrict is not None and name not in restrict:
        stages.append(Stage(name, False, "not listed in simulation.effects"))
    else:
        stages.append(Stage(name, True, f"{keyword} on"))
    return Pipeline(tuple(stages))
