"""The tables of a case file but its bodies: simulation, contact (the seed's keywords),
materials, interactions and globals; the particles, particle blocks and walls are in
refmodel.case.bodies.

Field names at the edge are the seed's keywords (``useVelocityLimit``,
``abrasiveWearSeverity`` ...); inside Python they are snake_case attributes with the seed
name as alias. Each field carries its description, unit and what makes it required
(refmodel.case.schema ``meta``); ``GET /v1/model`` and the field tables of cases/README.md
are read from them (``python -m refmodel.case.schema_doc``)."""

from __future__ import annotations

import math
from typing import Annotated, Literal, get_args

from pydantic import (
    BeforeValidator,
    Field,
    field_validator,
    model_validator,
)

from refmodel.case.errors import located
from refmodel.case.fields import (
    MAX_STEPS,
    POISSON_RANGE,
    SPECIES_PATTERN,
    Count,
    Effect,
    FiniteVector,
    Fraction,
    NonNegative,
    OnOff,
    Positive,
    StrictModel,
    finite_number,
)
from refmodel.case.schema import meta
from refmodel.contact import dialect as dialects
from refmodel.contact import registry
from refmodel.contact.base import NormalModel, TangentialModel


class Simulation(StrictModel):
    """Time integration and what the run records."""

    timestep: Positive = Field(
        description="Step of the velocity-Verlet integration, as LIGGGHTS' `timestep`.",
        json_schema_extra=meta(unit="s"),
    )
    duration: Positive = Field(
        description="Simulated time; the run takes round(duration / timestep) steps.",
        json_schema_extra=meta(unit="s"),
    )
    gravity: FiniteVector = Field(
        (0.0, 0.0, 0.0),
        description="Acceleration of gravity, the same on every particle.",
        json_schema_extra=meta(unit="m/s^2"),
    )
    output_every: Count = Field(
        100,
        description="Steps between two samples of the time series; step 0 and the last "
        "step are sampled as well.",
        json_schema_extra=meta(unit="1"),
    )
    effects: tuple[Effect, ...] | None = Field(
        None,
        description="Wear stages allowed to run. It only restricts: a stage runs when it "
        "is listed and the settings call for it.",
        json_schema_extra=meta(unit=None, if_absent="no restriction"),
    )
    skin: Positive | None = Field(
        None,
        description="Neighbour-list skin distance, also written into the LIGGGHTS script: "
        "it decides when a pair that has parted loses its stored shear (docs/model.md).",
        json_schema_extra=meta(unit="m", if_absent="half the smallest diameter"),
    )

    @property
    def steps(self) -> int:
        """Number of time steps, ``round(duration / timestep)``."""
        return round(self.duration / self.timestep)

    @model_validator(mode="after")
    def _steps_in_range(self) -> Simulation:
        if self.duration < self.timestep * (1.0 - 1e-9):
            raise ValueError("duration must be at least one timestep")
        ratio = self.duration / self.timestep  # may overflow to inf: 1e308 / 0.5
        if not ratio <= MAX_STEPS:
            shown = f"{round(ratio)}" if math.isfinite(ratio) else "more than 1e308"
            raise ValueError(f"duration / timestep gives {shown} steps, more than {MAX_STEPS}")
        if self.effects is not None and len(set(self.effects)) != len(self.effects):
            raise ValueError("effects lists an effect twice")
        return self


#: the on/off keywords of ContactSettings, by attribute
OnOffField = Literal[
    "use_velocity_limit",
    "use_force_limit",
    "use_attrition_limit",
    "output_attrition_separate",
    "heating_tangential_history",
    "change_particle_mass",
    "change_particle_size",
    "coating_attrition",
]
#: every attribute of ContactSettings: the on/off keywords and the species
SettingField = Literal[OnOffField, "coating_species_name"]


class ContactSettings(StrictModel):
    """The seed's keywords of ``tangential history/attrition``, with the seed's defaults."""

    use_velocity_limit: OnOff = Field(
        "off",
        alias="useVelocityLimit",
        description="on: an impact erodes only when its normal speed is above the pair's "
        "velocityLimit; off: every impact erodes.",
        json_schema_extra=meta(unit=None),
    )
    use_force_limit: OnOff = Field(
        "off",
        alias="useForceLimit",
        description="on: a step abrades only when the normal force's magnitude is at least "
        "the pair's forceLimit; off: every step in contact abrades.",
        json_schema_extra=meta(unit=None),
    )
    use_attrition_limit: OnOff = Field(
        "off",
        alias="useAttritionLimit",
        description="on: a particle stops wearing once it has lost its type's "
        "attritionLimit (a fraction of its volume, or of its coating with coatingAttrition); "
        "off: it may wear away whole.",
        json_schema_extra=meta(unit=None),
    )
    output_attrition_separate: OnOff = Field(
        "off",
        alias="outputAttritionSeparate",
        description="on: the erosive and the abrasive part of attrition are output as well "
        "(attrition_erosive, attrition_abrasive).",
        json_schema_extra=meta(unit=None),
    )
    heating_tangential_history: OnOff = Field(
        "off",
        alias="heating_tangential_history",
        description="on: the power the tangential force dissipates heats the two surfaces "
        "in contact (outputs frictionalHeatingPower, frictionalHeat). Also a keyword of "
        "plain tangential history.",
        json_schema_extra=meta(unit=None),
    )
    coating_species_name: Annotated[str, Field(pattern=SPECIES_PATTERN)] | None = Field(
        None,
        alias="coatingSpeciesName",
        description="The species whose mass attrition consumes; every particle then gives "
        "its mass of it in species_mass. Cannot be combined with coatingAttrition on.",
        json_schema_extra=meta(unit=None, if_absent="no species"),
    )
    change_particle_mass: OnOff = Field(
        "off",
        alias="changeParticleMass",
        description="on: attrition lowers the particle's mass, m = m0 (1 - attrition).",
        json_schema_extra=meta(unit=None),
    )
    change_particle_size: OnOff = Field(
        "off",
        alias="changeParticleSize",
        description="on: attrition shrinks the particle, r = r0 (1 - attrition)^(1/3).",
        json_schema_extra=meta(unit=None),
    )
    coating_attrition: OnOff = Field(
        "off",
        alias="coatingAttrition",
        description="Legacy. on: attrition removes only the particle's coating and stops "
        "when none is left; needs maxMoisture and an initial coating.",
        json_schema_extra=meta(unit=None),
    )

    @model_validator(mode="after")
    def _one_coating_mechanism(self) -> ContactSettings:
        if self.coating_species_name is not None and self.coating_attrition == "on":
            raise located(
                ("coatingAttrition",),
                "coatingSpeciesName and coatingAttrition are two alternative ways to tie "
                "attrition to a species; use one",
            )
        return self

    def on(self, field: OnOffField) -> bool:
        """Whether the on/off keyword stored in attribute ``field`` is on."""
        return bool(getattr(self, field) == "on")


def _check_setting_fields() -> None:
    """OnOffField names the on/off fields of ContactSettings, SettingField all of them: a
    field added to the model and not to them (or the other way round) fails the import."""
    fields = ContactSettings.model_fields
    on_off = {name for name, info in fields.items() if get_args(info.annotation) == get_args(OnOff)}
    if on_off != set(get_args(OnOffField)) or set(fields) != set(get_args(SettingField)):
        raise TypeError("OnOffField and SettingField must name the fields of ContactSettings")


_check_setting_fields()


class Contact(StrictModel):
    """The contact model: ``pair_style gran model NORMAL tangential TANGENTIAL``. The
    names are those of the sub-models in refmodel.contact.registry."""

    normal: str = Field(
        "hertz",
        description="Normal force law: Hertz (stiffness from youngsModulus and "
        "poissonsRatio) or Hooke (linear, scaled by characteristicVelocity).",
        json_schema_extra={**meta(unit=None), "enum": list(registry.NORMAL)},
    )
    tangential: str = Field(
        "history/attrition",
        description="Tangential force model; only history/attrition wears the particles.",
        json_schema_extra={**meta(unit=None), "enum": list(registry.TANGENTIAL)},
    )
    settings: ContactSettings = Field(
        ContactSettings(),
        description="The keywords of tangential history/attrition.",
        json_schema_extra=meta(unit=None, if_absent="every keyword at its default"),
    )
    dialect: str = Field(
        "liggghts",
        description="Whose arithmetic the contact laws follow: liggghts (LIGGGHTS 3.8) or "
        "lammps (LAMMPS' pair_style granular and fix wall/gran granular, 29 Sep 2021): the "
        "lever arms, the shear's update, the Coulomb cap and the damping coefficient "
        "(docs/model.md, Dialects).",
        json_schema_extra={**meta(unit=None), "enum": list(dialects.DIALECTS)},
    )

    @field_validator("normal")
    @classmethod
    def _normal_known(cls, value: str) -> str:
        registry.normal_model(value)  # UnknownModel, a ValueError: the field's error
        return value

    @field_validator("tangential")
    @classmethod
    def _tangential_known(cls, value: str) -> str:
        registry.tangential_model(value)
        return value

    @field_validator("dialect")
    @classmethod
    def _dialect_known(cls, value: str) -> str:
        dialects.dialect(value)
        return value

    @property
    def normal_model(self) -> NormalModel:
        return registry.normal_model(self.normal)

    @property
    def tangential_model(self) -> TangentialModel:
        return registry.tangential_model(self.tangential)

    @property
    def dialect_switches(self) -> dialects.Dialect:
        """The dialect ``dialect`` names (refmodel.contact.dialect)."""
        return dialects.dialect(self.dialect)

    @property
    def mechanics(self) -> dialects.Mechanics:
        """The models and kinematics of this contact model in its dialect."""
        return dialects.mechanics(self.dialect_switches, self.normal, self.tangential)

    @model_validator(mode="after")
    def _dialect_has_the_model(self) -> Contact:
        """The dialect has a variant of the models; heating is LIGGGHTS' formula."""
        try:
            mech = self.mechanics
        except registry.UnknownModel as err:
            raise located(("dialect",), str(err)) from None
        if self.settings.on("heating_tangential_history") and not mech.tangential.heats:
            raise located(
                ("settings", "heating_tangential_history"),
                f"the frictional heating is LIGGGHTS' formula for its own history update and "
                f"Coulomb cap; dialect '{self.dialect}' changes them (LAMMPS has no heating)",
            )
        return self

    @model_validator(mode="after")
    def _settings_of_the_model(self) -> Contact:
        """A setting off its default needs a tangential model that has it (R17)."""
        accepts = self.tangential_model.settings
        defaults = ContactSettings()
        for name, info in ContactSettings.model_fields.items():
            if name in accepts or getattr(self.settings, name) == getattr(defaults, name):
                continue
            owners = [m for m, model in registry.TANGENTIAL.items() if name in model.settings]
            raise located(
                ("settings", str(info.alias)),
                f"applies only to tangential {' or '.join(repr(m) for m in owners)}, not "
                f"'{self.tangential}'",
            )
        return self


class Material(StrictModel):
    """The properties of one atom type."""

    youngs_modulus: Positive = Field(
        alias="youngsModulus",
        description="Young's modulus of the material (LIGGGHTS runs 5e6 Pa and more; above "
        "1e9 Pa its script gets `hard_particles yes`).",
        json_schema_extra=meta(unit="Pa"),
    )
    poissons_ratio: Annotated[
        float,
        Field(strict=True, gt=POISSON_RANGE[0], le=POISSON_RANGE[1]),
        BeforeValidator(finite_number),
    ] = Field(
        alias="poissonsRatio",
        description="Poisson's ratio of the material, that of an isotropic elastic solid "
        "(LIGGGHTS runs 0 to 0.5).",
        json_schema_extra=meta(unit="1"),
    )
    attrition_limit: Fraction | None = Field(
        None,
        alias="attritionLimit",
        description="V_max: the largest part of a particle's initial volume that wear may "
        "take (of its initial coating, with coatingAttrition on).",
        json_schema_extra=meta(
            unit="1", required_by="useAttritionLimit on (for the types that particles have)"
        ),
    )
    max_moisture: NonNegative | None = Field(
        None,
        alias="maxMoisture",
        description="l_max: with a positive value, coating wears only while the particle's "
        "surfaceLiquidContent is below it; 0 lets it wear at any moisture.",
        json_schema_extra=meta(
            unit="1", required_by="coatingAttrition on (for the types that particles have)"
        ),
    )


class Interaction(StrictModel):
    """The properties of one pair of atom types, for contacts between them."""

    # ln e is taken (the damping's beta): e > 0; e = 1 is elastic
    coefficient_restitution: Annotated[
        float, Field(strict=True, gt=0.0, le=1.0), BeforeValidator(finite_number)
    ] = Field(
        alias="coefficientRestitution",
        description="e: the ratio of normal rebound to approach speed of a collision; it "
        "sets the normal damping (LIGGGHTS runs e above 0.05).",
        json_schema_extra=meta(unit="1"),
    )
    coefficient_friction: NonNegative = Field(
        alias="coefficientFriction",
        description="mu: Coulomb's bound of the tangential force, mu |F_n|.",
        json_schema_extra=meta(unit="1"),
    )
    abrasive_wear_severity: NonNegative | None = Field(
        None,
        alias="abrasiveWearSeverity",
        description="alpha_a of Archard's law: each step in contact removes the volume "
        "fraction alpha_a |F_n| ds from both particles (ds the step's sliding distance); 0 "
        "switches abrasion off for the pair.",
        json_schema_extra=meta(unit="1/(N m)", required_by="tangential history/attrition"),
    )
    erosive_wear_severity: NonNegative | None = Field(
        None,
        alias="erosiveWearSeverity",
        description="alpha_e of Ghadiri and Zhang's law: an impact at normal speed u removes "
        "the volume fraction alpha_e u^2 rho d from each particle, with its own density and "
        "diameter, once a contact; 0 switches erosion off for the pair.",
        json_schema_extra=meta(unit="1/(Pa m)", required_by="tangential history/attrition"),
    )
    velocity_limit: NonNegative | None = Field(
        None,
        alias="velocityLimit",
        description="u_0: with useVelocityLimit on, an impact erodes only when its normal "
        "speed is strictly above it.",
        json_schema_extra=meta(unit="m/s", required_by="useVelocityLimit on"),
    )
    force_limit: NonNegative | None = Field(
        None,
        alias="forceLimit",
        description="F_n,min: with useForceLimit on, no abrasion while the normal force's "
        "magnitude is below it.",
        json_schema_extra=meta(unit="N", required_by="useForceLimit on"),
    )


class Globals(StrictModel):
    """Global scalars of the model."""

    coating_init: Fraction | None = Field(
        None,
        alias="coatingInit",
        description="c_0: the initial coating of each particle that gives none, as a "
        "fraction of its volume.",
        json_schema_extra=meta(
            unit="1", required_by="coatingAttrition on (unless every particle sets coating)"
        ),
    )
    characteristic_velocity: Positive | None = Field(
        None,
        alias="characteristicVelocity",
        description="Sets the Hooke spring (as LIGGGHTS does): an elastic impact at this "
        "speed reaches the largest overlap that it would reach under Hertz (LIGGGHTS runs "
        "0.01 m/s and more).",
        json_schema_extra=meta(unit="m/s", required_by="normal model hooke"),
    )
