"""The case format: one TOML file a scene, validated here.

This module is the contract shared by the reference model, the HTTP service and
the LIGGGHTS harness. Field names at the edge are the seed's keywords
(``useVelocityLimit``, ``abrasiveWearSeverity`` ...); inside Python they are
snake_case attributes with the seed name as alias. Fields may be added later,
never renamed.

Units are SI throughout: m, s, kg, Pa, N. Each field carries its description, unit and
what makes it required (refmodel/schema.py ``meta``); ``GET /v1/model`` and the field
tables of cases/README.md are read from them (``python -m refmodel.schema_doc``).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Sequence
from functools import cached_property
from pathlib import Path
from typing import Annotated, Any, Literal, NamedTuple, get_args

import numpy as np
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import InitErrorDetails
from scipy.spatial import cKDTree

from refmodel.contact import dialect as dialects
from refmodel.contact import kinematics, registry
from refmodel.contact.base import NormalModel, TangentialModel
from refmodel.generate import generate_block
from refmodel.schema import like, meta

OnOff = Literal["on", "off"]
Vector3 = tuple[float, float, float]

#: Effects a scene may ask for in ``simulation.effects``.
Effect = Literal[
    "erosion",
    "abrasion",
    "attrition_limit",
    "coating",
    "species",
    "heating",
    "mass_change",
    "size_change",
]
EFFECTS: tuple[str, ...] = get_args(Effect)

#: A bound on the initial overlap of two bodies, as a fraction of the smaller radius.
MAX_INITIAL_OVERLAP = 0.05

#: Poisson's ratio of an isotropic elastic solid: -1 < nu <= 0.5 (a positive shear and
#: bulk modulus); Y* and G* need only |nu| < 1. The bounds here are the model's; an
#: engine's own (LIGGGHTS': harness/limits.py) are that engine's.
POISSON_RANGE = (-1.0, 0.5)
#: A guard against cases that would run for ever.
MAX_STEPS = 100_000_000

#: Quantities the LIGGGHTS cross-check compares (``attrition check``), the keys of ``[check]``.
CHECK_QUANTITIES: tuple[str, ...] = (
    "x",
    "v",
    "omega",
    "radius",
    "mass",
    "attrition",
    "attritionFlux",
    "attrition_erosive",
    "attrition_abrasive",
    "coating",
    "surfaceLiquidContent",
    "frictionalHeatingPower",
    "frictionalHeat",
    "species_mass",
)


class ExpectQuantity(NamedTuple):
    """A quantity an ``[[expect]]`` entry may name: its unit ("1": dimensionless), what
    it is taken of ("particle": one particle at the end of the run; "contact": the
    scene's first contact, as refmodel.outcome.measure measures it; "scene": the whole
    scene at the end of the run), whether the converged mode gives it too, and what it
    is (cases/README.md's vocabulary table, refmodel.expect.quantity_table)."""

    unit: str
    of: Literal["particle", "contact", "scene"]
    converged: bool
    meaning: str


#: The vocabulary of ``[[expect]]`` (refmodel/expect.py measures each one; cases/README.md).
EXPECT_QUANTITIES: dict[str, ExpectQuantity] = {
    **{f"{c}": ExpectQuantity("m", "particle", False, "position") for c in "xyz"},
    **{f"v{c}": ExpectQuantity("m/s", "particle", True, "velocity") for c in "xyz"},
    **{f"omega{c}": ExpectQuantity("rad/s", "particle", True, "angular velocity") for c in "xyz"},
    "radius": ExpectQuantity("m", "particle", True, "radius (changes with `changeParticleSize`)"),
    "mass": ExpectQuantity("kg", "particle", True, "mass (changes with `changeParticleMass`)"),
    "attrition": ExpectQuantity("1", "particle", True, "volume fraction lost"),
    "attrition_erosive": ExpectQuantity("1", "particle", True, "of it by erosion"),
    "attrition_abrasive": ExpectQuantity("1", "particle", True, "of it by abrasion"),
    "coating": ExpectQuantity("1", "particle", False, "coating left (`coatingAttrition`)"),
    "species_mass": ExpectQuantity(
        "kg", "particle", False, "mass of the `coatingSpeciesName` species left"
    ),
    "frictionalHeat": ExpectQuantity(
        "J", "particle", False, "frictional heat (`heating_tangential_history`)"
    ),
    "peak_force": ExpectQuantity(
        "N",
        "particle",
        False,
        "largest contact force on the particle over the run, m |Δv/Δt − g| a step",
    ),
    "restitution": ExpectQuantity("1", "contact", True, "−v_n(after) / v_n(before)"),
    "tangential_restitution": ExpectQuantity(
        "1", "contact", True, "of the contact point's tangential velocity"
    ),
    "contact_duration": ExpectQuantity("s", "contact", True, "from touch to separation"),
    "max_overlap": ExpectQuantity("m", "contact", True, "largest overlap"),
    **{
        f"momentum_{c}": ExpectQuantity("kg m/s", "scene", True, "total linear momentum")
        for c in "xyz"
    },
    **{f"com_{c}": ExpectQuantity("m", "scene", False, "centre of mass") for c in "xyz"},
    "kinetic_energy": ExpectQuantity("J", "scene", True, "translational and rotational"),
    "impacts": ExpectQuantity(
        "1", "scene", False, "contact starts the run recorded (with erosion active)"
    ),
    "attrition_max": ExpectQuantity("1", "scene", True, "the largest particle attrition"),
}
#: Where an expected value comes from: a named closed form (refmodel/closed_forms.py),
#: the converged mode, a LIGGGHTS 3.8 run, or our own output.
EXPECT_SOURCE_PATTERN = r"^(closed_form:[a-z0-9_]+|converged|liggghts-3\.8|regression)$"

NAME_PATTERN = r"^[a-z0-9_]+$"
SPECIES_PATTERN = r"^[A-Za-z][A-Za-z0-9_]{0,63}$"


def sphere_mass(diameter: float, density: float) -> float:
    """kg; LIGGGHTS' expression (atom_vec_sphere, ``set density``), so that masses agree
    to the last bit."""
    radius = 0.5 * diameter
    return 4.0 * math.pi / 3.0 * radius * radius * radius * density


class CaseError(ValueError):
    """A case that cannot be used; the message names the file, the field and the reason."""


def _finite(value: Any) -> Any:
    # runs before the range checks, so that NaN and inf get their own message
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError("must be a finite number")
    return value


# strict: a quoted "0.01" or a boolean is refused rather than converted
Finite = Annotated[float, Field(strict=True), BeforeValidator(_finite)]
NonNegative = Annotated[float, Field(strict=True, ge=0.0), BeforeValidator(_finite)]
Positive = Annotated[float, Field(strict=True, gt=0.0), BeforeValidator(_finite)]
Fraction = Annotated[float, Field(strict=True, ge=0.0, le=1.0), BeforeValidator(_finite)]
Count = Annotated[int, Field(strict=True, ge=1)]
FiniteVector = tuple[Finite, Finite, Finite]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True, frozen=True)


class Simulation(_Strict):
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


class ContactSettings(_Strict):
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

    def on(self, field: str) -> bool:
        """Whether the on/off keyword stored in attribute ``field`` is on."""
        return bool(getattr(self, field) == "on")


class Contact(_Strict):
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


class Material(_Strict):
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
        BeforeValidator(_finite),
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


class Interaction(_Strict):
    """The properties of one pair of atom types, for contacts between them."""

    # ln e is taken (the damping's beta): e > 0; e = 1 is elastic
    coefficient_restitution: Annotated[
        float, Field(strict=True, gt=0.0, le=1.0), BeforeValidator(_finite)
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


class Globals(_Strict):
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


class Particle(_Strict):
    """One sphere."""

    id: Count | None = Field(
        None,
        description="LIGGGHTS atom id; given to every listed particle or to none, unique, "
        "and not together with particle_blocks.",
        json_schema_extra=meta(unit=None, if_absent="its 1-based position in the file"),
    )
    type: Count = Field(
        description="Atom type: a key of [materials].", json_schema_extra=meta(unit=None)
    )
    diameter: Positive = Field(
        description="Diameter of the sphere.", json_schema_extra=meta(unit="m")
    )
    density: Positive = Field(
        description="Density of the sphere's material; wear does not change it.",
        json_schema_extra=meta(unit="kg/m^3"),
    )
    position: FiniteVector = Field(
        description="Position of the centre at the start.", json_schema_extra=meta(unit="m")
    )
    velocity: FiniteVector = Field(
        (0.0, 0.0, 0.0),
        description="Velocity at the start.",
        json_schema_extra=meta(unit="m/s"),
    )
    omega: FiniteVector = Field(
        (0.0, 0.0, 0.0),
        description="Angular velocity at the start.",
        json_schema_extra=meta(unit="rad/s"),
    )
    coating: Fraction | None = Field(
        None,
        description="Initial coating, as a fraction of the sphere's volume; used with "
        "coatingAttrition on.",
        json_schema_extra=meta(unit="1", if_absent="coatingInit, else 0"),
    )
    surface_liquid_content: NonNegative | None = Field(
        None,
        alias="surfaceLiquidContent",
        description="Liquid on the surface, compared with the type's maxMoisture when "
        "coatingAttrition is on; nothing in this kit changes it during a run.",
        json_schema_extra=meta(unit="1", if_absent="0"),
    )
    species_mass: dict[Annotated[str, Field(pattern=SPECIES_PATTERN)], NonNegative] = Field(
        default_factory=dict,
        description="Mass of each named species the sphere carries; the coatingSpeciesName "
        "species at most the sphere's mass, pi rho d^3 / 6.",
        json_schema_extra=meta(
            unit="kg", required_by="coatingSpeciesName (that species, on every particle)"
        ),
    )

    @property
    def radius(self) -> float:
        return 0.5 * self.diameter


def _vector(values: Any) -> tuple[float, float, float]:
    return (float(values[0]), float(values[1]), float(values[2]))


class ParticleBlock(_Strict):
    """Generated particles: a ``lattice`` block or a seeded ``random`` loose packing in
    the box [lo, hi]. One of ``diameter`` / ``diameter_range``, one of ``type`` /
    ``types``. Same block, same particles, everywhere."""

    kind: Literal["lattice", "random"] = Field(
        description="lattice: a simple cubic lattice; random: a loose random packing, each "
        "sphere jittered inside its own randomly chosen cell of 1.05 times the largest "
        "diameter, so that no two overlap.",
        json_schema_extra=meta(unit=None),
    )
    lo: FiniteVector = Field(
        description="Lower corner of the box that holds the spheres whole.",
        json_schema_extra=meta(unit="m"),
    )
    hi: FiniteVector = Field(
        description="Upper corner of the box, above lo on every axis.",
        json_schema_extra=meta(unit="m"),
    )
    count: Count | None = Field(
        None,
        description="Number of spheres, at most what the box holds; a lattice takes its "
        "first count sites, x fastest, then y, then z.",
        json_schema_extra=meta(unit="1", required_by="kind random", if_absent="every site"),
    )
    spacing: Positive | None = Field(
        None,
        description="Centre distance of a lattice. It may be below the largest diameter by "
        f"up to {MAX_INITIAL_OVERLAP / 2:.1%} (half the initial-overlap bound): a "
        "pre-compressed lattice.",
        json_schema_extra=meta(unit="m", if_absent="the largest diameter"),
    )
    diameter: Positive | None = Field(
        None,
        description="Diameter of every sphere.",
        json_schema_extra=meta(unit="m", required_by="a block without diameter_range"),
    )
    diameter_range: tuple[Positive, Positive] | None = Field(
        None,
        description="[smallest, largest]: each sphere's diameter is drawn uniformly from it.",
        json_schema_extra=meta(unit="m", required_by="a block without diameter"),
    )
    density: Positive = like(Particle, "density")
    type: Count | None = Field(
        None,
        description="Atom type of every sphere: a key of [materials].",
        json_schema_extra=meta(unit=None, required_by="a block without types"),
    )
    types: dict[Annotated[str, Field(pattern=r"^[1-9][0-9]*$")], Fraction] | None = Field(
        None,
        description='Share of the spheres of each atom type, { "1" = 0.7, "2" = 0.3 }; the '
        "shares add up to 1.",
        json_schema_extra=meta(unit="1", required_by="a block without type"),
    )
    velocity: FiniteVector = Field(
        (0.0, 0.0, 0.0),
        description="Velocity of every sphere at the start, before the spread.",
        json_schema_extra=meta(unit="m/s"),
    )
    velocity_spread: NonNegative = Field(
        0.0,
        description="Half-width of a uniform random term added to each velocity component.",
        json_schema_extra=meta(unit="m/s"),
    )
    seed: Annotated[int, Field(strict=True, ge=0)] = Field(
        0,
        description="Seed of NumPy's PCG64 generator, which draws diameters, cells, jitter, "
        "types and velocities in a fixed order.",
        json_schema_extra=meta(unit=None),
    )
    coating: Fraction | None = like(Particle, "coating", None)
    surface_liquid_content: NonNegative | None = like(Particle, "surface_liquid_content", None)
    species_mass: dict[Annotated[str, Field(pattern=SPECIES_PATTERN)], NonNegative] = like(
        Particle, "species_mass", {}
    )

    @model_validator(mode="after")
    def _consistent(self) -> ParticleBlock:
        if (self.diameter is None) == (self.diameter_range is None):
            raise ValueError("give exactly one of diameter and diameter_range")
        if self.diameter_range is not None and self.diameter_range[0] > self.diameter_range[1]:
            raise ValueError("diameter_range must be [smallest, largest]")
        if (self.type is None) == (self.types is None):
            raise ValueError("give exactly one of type and types")
        if self.types is not None and not math.isclose(sum(self.types.values()), 1.0):
            raise ValueError("types fractions must add up to 1")
        if any(h <= lo for lo, h in zip(self.lo, self.hi, strict=True)):
            raise ValueError("hi must exceed lo on every axis")
        if self.kind == "random" and self.count is None:
            raise ValueError("a random block needs count")
        d_max = self.diameter if self.diameter is not None else max(self.diameter_range or (0,))
        # a lattice may be pre-compressed, within the initial-overlap bound
        least = d_max * (1.0 - 0.5 * MAX_INITIAL_OVERLAP)
        if self.spacing is not None and self.spacing < least:
            raise ValueError(
                f"spacing {self.spacing:g} m is below the largest diameter {d_max:g} m by more "
                f"than the initial-overlap bound ({MAX_INITIAL_OVERLAP:g} of the radius)"
            )
        return self

    def particles(self) -> list[Particle]:
        """The block's particles, in generation order."""
        types = (
            {self.type: 1.0}
            if self.type is not None
            else {int(k): v for k, v in (self.types or {}).items()}
        )
        gen = generate_block(
            kind=self.kind,
            lo=self.lo,
            hi=self.hi,
            seed=self.seed,
            diameter=self.diameter,
            diameter_range=self.diameter_range,
            types=types,
            velocity=self.velocity,
            velocity_spread=self.velocity_spread,
            count=self.count,
            spacing=self.spacing,
        )
        return [
            Particle.model_construct(
                id=None,
                type=int(gen.type[k]),
                diameter=float(gen.diameter[k]),
                density=self.density,
                position=_vector(gen.position[k]),
                velocity=_vector(gen.velocity[k]),
                omega=(0.0, 0.0, 0.0),
                coating=self.coating,
                surface_liquid_content=self.surface_liquid_content,
                species_mass=dict(self.species_mass),
            )
            for k in range(len(gen.diameter))
        ]


class Wall(_Strict):
    """An infinite plane ``plane`` at ``offset`` (m), as a LIGGGHTS primitive wall; a
    non-zero in-plane ``velocity`` makes it shear (``fix wall/gran ... shear``)."""

    type: Count = Field(
        description="Atom type of the wall's material: a key of [materials].",
        json_schema_extra=meta(unit=None),
    )
    plane: Literal["xplane", "yplane", "zplane"] = Field(
        description="Orientation: the plane x, y or z = offset.", json_schema_extra=meta(unit=None)
    )
    offset: Finite = Field(
        description="Where the plane crosses its axis.", json_schema_extra=meta(unit="m")
    )
    velocity: FiniteVector = Field(
        (0.0, 0.0, 0.0),
        description="Velocity within the plane, along one axis only: the wall shears "
        "(LIGGGHTS' `shear`) and stays where it is.",
        json_schema_extra=meta(unit="m/s"),
    )

    @property
    def axis(self) -> int:
        return "xyz".index(self.plane[0])

    @model_validator(mode="after")
    def _shears_in_plane(self) -> Wall:
        if self.velocity[self.axis] != 0.0:
            raise located(("velocity",), "a plane wall moves only within its plane")
        if sum(v != 0.0 for v in self.velocity) > 1:
            raise located(("velocity",), "LIGGGHTS shears a plane wall along one axis only")
        return self


def _pair_key(key: str) -> tuple[int, int]:
    parts = key.split("-")
    if len(parts) != 2 or not all(p.isdigit() and p == str(int(p)) and int(p) >= 1 for p in parts):
        raise ValueError(f"the key '{key}' must look like 'I-J' with types I, J >= 1")
    i, j = int(parts[0]), int(parts[1])
    return (i, j) if i <= j else (j, i)


class Expectation(_Strict):
    """One expected value of the case's run (``[[expect]]``; refmodel/expect.py checks
    it, cases/README.md documents it). ``quantity`` of ``particle`` (its atom id; only
    for per-particle quantities), in the quantity's unit, must come within
    max(``tolerance`` |value|, ``floor``) of ``value``: ``tolerance`` is relative,
    ``floor`` absolute (for values at or near zero); both 0 ask for the exact value.
    The run is the case as ``attrition run`` runs it. ``converged_tolerance``, if
    given, holds the converged mode to the same value too (same floor)."""

    quantity: str = Field(
        description="What is expected, from the documented vocabulary (cases/README.md, "
        "[[expect]]): a per-particle state at the end of the run, a first-contact outcome "
        "or a quantity of the whole scene.",
        json_schema_extra=meta(unit=None),
    )
    particle: Count | None = Field(
        None,
        description="The atom id of the particle, for a per-particle quantity.",
        json_schema_extra=meta(unit=None, required_by="a per-particle quantity"),
    )
    value: Finite = Field(
        description="The expected value, in the quantity's SI unit (the vocabulary's table).",
        json_schema_extra=meta(unit=None),
    )
    tolerance: NonNegative = Field(
        description="Relative tolerance: the run passes within tolerance |value| (or floor).",
        json_schema_extra=meta(unit="1"),
    )
    floor: NonNegative = Field(
        0.0,
        description="Absolute tolerance in the quantity's unit, for values at or near zero; "
        "with tolerance 0 too, the exact value.",
        json_schema_extra=meta(unit=None),
    )
    source: Annotated[str, Field(pattern=EXPECT_SOURCE_PATTERN)] = Field(
        description="Where the value comes from: closed_form:NAME (recomputed from the case), "
        "converged (the converged mode), liggghts-3.8 (a LIGGGHTS run) or regression (this "
        "kit's own output, regenerable with attrition expect --update).",
        json_schema_extra=meta(unit=None),
    )
    note: str = Field(
        "",
        description="How the value was obtained and why the tolerance is what it is.",
        json_schema_extra=meta(unit=None, required_by="source liggghts-3.8"),
    )
    converged_tolerance: NonNegative | None = Field(
        None,
        description="If given, the converged mode is held to the same value too, within this "
        "relative tolerance (same floor).",
        json_schema_extra=meta(unit="1"),
    )

    @property
    def closed_form(self) -> str | None:
        """The closed form's name, for ``source = "closed_form:NAME"``."""
        return self.source.removeprefix("closed_form:") if ":" in self.source else None

    @property
    def uses_converged(self) -> bool:
        """Whether the converged mode gives the value or is held to it too."""
        return self.source == "converged" or self.converged_tolerance is not None

    def allowed(self, reference: float, tolerance: float | None = None) -> float:
        """The largest |got - reference| that passes, in the quantity's unit."""
        rel = self.tolerance if tolerance is None else tolerance
        return max(rel * abs(reference), self.floor)

    @field_validator("quantity")
    @classmethod
    def _known_quantity(cls, value: str) -> str:
        if value not in EXPECT_QUANTITIES:
            raise ValueError(f"unknown quantity '{value}'; known: {', '.join(EXPECT_QUANTITIES)}")
        return value

    @model_validator(mode="after")
    def _consistent(self) -> Expectation:
        q = EXPECT_QUANTITIES[self.quantity]
        if q.of == "particle" and self.particle is None:
            raise located(
                ("particle",), f"{self.quantity} is a per-particle quantity; give the particle's id"
            )
        if q.of != "particle" and self.particle is not None:
            raise located(
                ("particle",), f"{self.quantity} is a quantity of the {q.of}, not of a particle"
            )
        name = self.closed_form
        if name is not None:
            from refmodel.closed_forms import CLOSED_FORMS  # the registry reads Case: imported late

            form = CLOSED_FORMS.get(name)
            if form is None:
                raise located(
                    ("source",),
                    f"unknown closed form '{name}'; known: {', '.join(sorted(CLOSED_FORMS))}",
                )
            if self.quantity not in form.quantities:
                gives = ", ".join(sorted(form.quantities))
                raise located(
                    ("source",), f"closed form '{name}' gives {gives}, not {self.quantity}"
                )
        if self.uses_converged and not q.converged:
            raise ValueError(f"the converged mode does not give {self.quantity}")
        if self.source == "converged" and self.converged_tolerance is not None:
            raise located(("converged_tolerance",), "the converged mode is this entry's source")
        if self.source == "liggghts-3.8" and not self.note.strip():
            raise located(("note",), "a liggghts-3.8 value needs a note on how it was obtained")
        return self


class Case(_Strict):
    """A whole scene: one case file."""

    name: Annotated[str, Field(pattern=NAME_PATTERN, max_length=80)] = Field(
        description="Name of the case; in a case file, equal to the file's stem.",
        json_schema_extra=meta(unit=None),
    )
    description: str = Field(
        "", description="One line shown in listings.", json_schema_extra=meta(unit=None)
    )
    simulation: Simulation = Field(
        description="Time integration and sampling.", json_schema_extra=meta(unit=None)
    )
    contact: Contact = Field(
        Contact(),
        description="The contact model and its keywords.",
        json_schema_extra=meta(
            unit=None, if_absent="hertz and history/attrition, every keyword at its default"
        ),
    )
    materials: dict[str, Material] = Field(
        description="One table per atom type; the keys are the types 1, 2, ... N without "
        "gaps, as in LIGGGHTS.",
        json_schema_extra=meta(unit=None, key="T"),
    )
    interactions: dict[str, Interaction] = Field(
        description='One table per pair of types "I-J": every pair of 1..N exactly once, '
        '"J-I" being the same pair as "I-J".',
        json_schema_extra=meta(unit=None, key='"I-J"'),
    )
    globals: Globals = Field(
        default_factory=Globals,
        description="Global scalars of the model.",
        json_schema_extra=meta(unit=None, if_absent="empty"),
    )
    particles: list[Particle] = Field(
        default_factory=list,
        description="Spheres given one by one; with particle_blocks, at least one sphere in all.",
        json_schema_extra=meta(unit=None, if_absent="none"),
    )
    particle_blocks: list[ParticleBlock] = Field(
        default_factory=list,
        description="Generated spheres, after the listed ones.",
        json_schema_extra=meta(unit=None, if_absent="none"),
    )
    walls: list[Wall] = Field(
        default_factory=list,
        description="Infinite plane walls.",
        json_schema_extra=meta(unit=None, if_absent="none"),
    )
    check: dict[str, Positive] = Field(
        default_factory=dict,
        description="Tolerances of the LIGGGHTS cross-check, one per quantity "
        "(docs/harness.md); the reference model ignores them.",
        json_schema_extra=meta(unit="1", if_absent="the harness's defaults"),
    )
    expect: list[Expectation] = Field(
        default_factory=list,
        description="Expected values of the case's run, each with its tolerance and source "
        "(refmodel/expect.py, `attrition expect`).",
        json_schema_extra=meta(unit=None, if_absent="none"),
    )

    @field_validator("check")
    @classmethod
    def _known_quantities(cls, value: dict[str, float]) -> dict[str, float]:
        unknown = sorted(set(value) - set(CHECK_QUANTITIES))
        if unknown:
            raise ValueError(
                f"unknown quantity {', '.join(repr(k) for k in unknown)}; "
                f"known: {', '.join(CHECK_QUANTITIES)}"
            )
        return value

    @cached_property
    def bodies(self) -> tuple[Particle, ...]:
        """Every particle: the listed ones, then each block's, in order. LIGGGHTS atom
        IDs follow this order unless the listed particles give ids."""
        generated = [p for block in self.particle_blocks for p in block.particles()]
        return (*self.particles, *generated)

    def _origin(self, n: int) -> tuple[tuple[str, int], int]:
        """Where body ``n`` comes from: (("particles", n), n), or (("particle_blocks", b),
        k) for the k-th sphere of block b."""
        if n < len(self.particles):
            return ("particles", n), n
        n -= len(self.particles)
        for b, block in enumerate(self.particle_blocks):
            count = len(block.particles())
            if n < count:
                return ("particle_blocks", b), n
            n -= count
        raise IndexError(n)

    def label(self, n: int) -> str:
        """Where body ``n`` comes from, as a field path."""
        where, k = self._origin(n)
        path = field_path(where)
        return f"{path} (its particle {k})" if where[0] == "particle_blocks" else path

    @field_validator("materials")
    @classmethod
    def _types_contiguous(cls, value: dict[str, Material]) -> dict[str, Material]:
        keys = sorted(value)
        for k in keys:
            if not (k.isdigit() and k == str(int(k))):
                raise ValueError(
                    f"key '{k}' is not one of the atom types 1, 2, ... written plainly"
                )
        if sorted(int(k) for k in keys) != list(range(1, len(keys) + 1)):
            raise ValueError("material types must be 1..N without gaps, as in LIGGGHTS")
        return value

    @property
    def skin(self) -> float:
        """Neighbour-list skin (m): ``simulation.skin``, else half the smallest diameter."""
        given = self.simulation.skin
        return given if given is not None else 0.5 * min(p.diameter for p in self.bodies)

    @property
    def n_types(self) -> int:
        return len(self.materials)

    def material(self, t: int) -> Material:
        return self.materials[str(t)]

    def interaction(self, ti: int, tj: int) -> Interaction:
        """The properties of type pair (ti, tj), in either order."""
        return self._pairs[(min(ti, tj), max(ti, tj))]

    @cached_property
    def _pairs(self) -> dict[tuple[int, int], Interaction]:
        # once a case: an ensemble's case has hundreds of type pairs, each looked up often
        return {_pair_key(k): v for k, v in self.interactions.items()}

    @model_validator(mode="after")
    def _cross_checks(self) -> Case:
        self._check_blocks()
        self._check_interactions()
        self._check_types_and_ids()
        self._check_required_properties()
        self._check_bounded_shrinking()
        self._check_overlaps()
        self._check_expectations()
        return self

    @property
    def body_ids(self) -> tuple[int, ...]:
        """Atom id of every body, in ``bodies`` order: the given ids, else 1, 2, ..."""
        return tuple(p.id if p.id is not None else k + 1 for k, p in enumerate(self.bodies))

    def _check_expectations(self) -> None:
        """What an ``[[expect]]`` entry names must exist in this scene."""
        ids = set(self.body_ids)
        s = self.contact.settings
        needs = {
            "coating": (s.on("coating_attrition"), "coatingAttrition on"),
            "species_mass": (s.coating_species_name is not None, "coatingSpeciesName"),
            "frictionalHeat": (s.on("heating_tangential_history"), "heating_tangential_history on"),
            # m dv/dt is the force only while the mass stays
            "peak_force": (not s.on("change_particle_mass"), "changeParticleMass off"),
        }
        n_bodies = len(self.bodies)
        seen: dict[tuple[str, int | None, str], int] = {}
        for n, e in enumerate(self.expect):
            if e.particle is not None and e.particle not in ids:
                raise located(("expect", n, "particle"), f"no particle has id {e.particle}")
            ok, setting = needs.get(e.quantity, (True, ""))
            if not ok:
                raise located(("expect", n, "quantity"), f"{e.quantity} needs {setting}")
            of = EXPECT_QUANTITIES[e.quantity].of
            if of == "contact" and n_bodies > 2:
                raise located(
                    ("expect", n, "quantity"),
                    f"{e.quantity} is measured on a scene of one or two particles, not {n_bodies}",
                )
            if e.uses_converged and n_bodies > 2:
                raise located(
                    ("expect", n, "source"),
                    f"the converged mode solves one or two particles, not {n_bodies}",
                )
            key = (e.quantity, e.particle, e.source)
            if key in seen:
                raise located(
                    ("expect", n),
                    f"repeats expect[{seen[key]}] (same quantity, particle and source)",
                )
            seen[key] = n

    def _check_blocks(self) -> None:
        for b, block in enumerate(self.particle_blocks):
            try:
                if not block.particles():
                    raise ValueError("the box holds no particle")
            except ValueError as err:
                raise located(("particle_blocks", b), str(err)) from None
        if not self.bodies:
            raise located(("particles",), "a case needs at least one particle or particle block")
        if self.particle_blocks and any(p.id is not None for p in self.particles):
            raise located(("particles",), "ids cannot be given together with particle_blocks")

    def _check_interactions(self) -> None:
        seen: dict[tuple[int, int], str] = {}
        for key in self.interactions:
            try:
                pair = _pair_key(key)
            except ValueError as err:
                raise located(("interactions", key), str(err)) from None
            if pair in seen:
                raise located(("interactions", key), f"names the same type pair as '{seen[pair]}'")
            if max(pair) > self.n_types:
                raise located(("interactions", key), f"type {max(pair)} has no [materials] entry")
            seen[pair] = key
        for i in range(1, self.n_types + 1):
            for j in range(i, self.n_types + 1):
                if (i, j) not in seen:
                    raise located(
                        ("interactions", f"{i}-{j}"),
                        "the table of this type pair is missing (every pair of material "
                        "types needs one)",
                    )

    def _check_types_and_ids(self) -> None:
        for n, p in enumerate(self.bodies):
            if p.type > self.n_types:
                raise self._body_error(n, ("type",), f"type {p.type} has no [materials] entry")
        for n, w in enumerate(self.walls):
            if w.type > self.n_types:
                raise located(("walls", n, "type"), f"type {w.type} has no [materials] entry")
        ids = [p.id for p in self.particles]
        given = [i for i in ids if i is not None]
        if given and len(given) != len(ids):
            k = ids.index(None)
            raise located(("particles", k, "id"), "give an id to every particle or to none")
        first: dict[int, int] = {}
        for k, i in enumerate(ids):
            if i is None:
                continue
            if i in first:
                raise located(
                    ("particles", k, "id"),
                    f"ids must be unique: {i} is also the id of particles[{first[i]}]",
                )
            first[i] = k

    def _check_required_properties(self) -> None:
        s = self.contact.settings
        normal, tangential = self.contact.normal_model, self.contact.tangential_model
        particle_types = sorted({p.type for p in self.bodies})
        for field in normal.global_coefficients:
            if getattr(self.globals, field) is None:
                alias = str(Globals.model_fields[field].alias)
                raise located(("globals", alias), f"required by normal model {normal.name}")
        for key, inter in self.interactions.items():
            for field in tangential.pair_properties:
                if getattr(inter, field) is None:
                    alias = str(Interaction.model_fields[field].alias)
                    raise located(
                        ("interactions", key, alias), f"required by tangential {tangential.name}"
                    )
        if not tangential.wears:
            return
        for key, inter in self.interactions.items():
            if s.on("use_velocity_limit") and inter.velocity_limit is None:
                raise located(
                    ("interactions", key, "velocityLimit"), "required by useVelocityLimit on"
                )
            if s.on("use_force_limit") and inter.force_limit is None:
                raise located(("interactions", key, "forceLimit"), "required by useForceLimit on")
        for t in particle_types:
            mat = self.material(t)
            if s.on("use_attrition_limit") and mat.attrition_limit is None:
                raise located(
                    ("materials", str(t), "attritionLimit"),
                    "required by useAttritionLimit on (a particle has this type)",
                )
            if s.on("coating_attrition") and mat.max_moisture is None:
                raise located(
                    ("materials", str(t), "maxMoisture"),
                    "required by coatingAttrition on (a particle has this type)",
                )
        if s.on("coating_attrition") and self.globals.coating_init is None:
            if any(p.coating is None for p in self.bodies):
                raise located(
                    ("globals", "coatingInit"),
                    "required by coatingAttrition on (unless every particle sets coating)",
                )
        name = s.coating_species_name
        if name is not None:
            for n, p in enumerate(self.bodies):
                where = ("species_mass", name)
                if name not in p.species_mass:
                    raise self._body_error(n, where, "required by coatingSpeciesName")
                mass = sphere_mass(p.diameter, p.density)
                if p.species_mass[name] > mass:
                    raise self._body_error(n, where, f"exceeds the particle's mass ({mass:.6g} kg)")

    def effect_allowed(self, effect: str) -> bool:
        """Whether ``simulation.effects`` (if given) lets ``effect`` run."""
        effects = self.simulation.effects
        return effects is None or effect in effects

    def attrition_bounds(self, n: int, mass: float | None = None) -> list[float]:
        """The bounds the settings and effects put on body n's attrition (empty: it has
        none): attritionLimit (times the starting coating with coatingAttrition), the
        starting coating, and the coatingSpeciesName species over the body's mass
        (``mass`` kg, default sphere_mass's; the closed forms give their own)."""
        p, s = self.bodies[n], self.contact.settings
        coating0 = p.coating if p.coating is not None else self.globals.coating_init
        coating = s.on("coating_attrition") and self.effect_allowed("coating")
        bounds = []
        if s.on("use_attrition_limit") and self.effect_allowed("attrition_limit"):
            limit = self.material(p.type).attrition_limit or 0.0  # required where it wears
            bounds.append(limit * (coating0 or 0.0) if coating else limit)
        if coating:
            bounds.append(coating0 or 0.0)
        name = s.coating_species_name
        if name is not None and self.effect_allowed("species"):
            m = sphere_mass(p.diameter, p.density) if mass is None else mass
            bounds.append(p.species_mass[name] / m)
        return bounds

    def _check_bounded_shrinking(self) -> None:
        """With changeParticleMass or changeParticleSize on, every particle's attrition
        must stay below 1: a particle that wore away whole would get zero mass or size."""
        s = self.contact.settings
        shrinking = [
            k
            for k, effect in (
                ("changeParticleMass", "mass_change"),
                ("changeParticleSize", "size_change"),
            )
            if s.on("change_particle_mass" if effect == "mass_change" else "change_particle_size")
            and self.effect_allowed(effect)
        ]
        if not shrinking or not self.contact.tangential_model.wears:
            return
        for n in range(len(self.bodies)):
            bounds = self.attrition_bounds(n)
            if not bounds or min(bounds) >= 1.0:
                raise self._body_error(
                    n,
                    (),
                    f"{' and '.join(shrinking)} on needs the particle's "
                    "attrition bounded below 1 (useAttritionLimit with attritionLimit < 1, a "
                    "coating below 1, or a species mass below the particle's mass): a particle "
                    "that wore away whole would have no mass or size left",
                )

    def _check_overlaps(self) -> None:
        ps = self.bodies
        x = np.array([p.position for p in ps])
        r = np.array([p.radius for p in ps])
        if len(ps) > 1:
            pairs = cKDTree(x).query_pairs(2.0 * float(r.max()), output_type="ndarray")
            a, b = pairs[:, 0], pairs[:, 1]
            overlap = kinematics.pair_overlap(np.linalg.norm(x[a] - x[b], axis=1), r[a] + r[b])
            bad = np.flatnonzero(overlap > MAX_INITIAL_OVERLAP * np.minimum(r[a], r[b]))
            if len(bad):
                k = bad[np.argmin(np.minimum(a[bad], b[bad]))]
                first, second = sorted((int(a[k]), int(b[k])))
                # located at the later body: the one placed on top of the other
                raise self._body_error(
                    second,
                    ("position",),
                    f"overlaps {self.label(first)} by {overlap[k]:.6g} m, more than "
                    f"{MAX_INITIAL_OVERLAP:g} of the smaller radius",
                )
        for n, w in enumerate(self.walls):
            overlap = -kinematics.wall_gap(x[:, w.axis], w.offset, r)
            bad = np.flatnonzero(overlap > MAX_INITIAL_OVERLAP * r)
            if len(bad):
                k = int(bad[0])
                raise self._body_error(
                    k,
                    ("position",),
                    f"overlaps walls[{n}] by {overlap[k]:.6g} m, more than "
                    f"{MAX_INITIAL_OVERLAP:g} of its radius",
                )

    def _body_error(self, n: int, loc: tuple[str | int, ...], msg: str) -> ValidationError:
        """An error about body ``n`` at ``loc`` within it; a generated sphere is located
        at its block, and the message names which of the block's spheres it is."""
        where, k = self._origin(n)
        if where[0] == "particle_blocks":
            block = self.particle_blocks[where[1]]
            if loc and getattr(block, str(loc[0]), None) is None:
                loc = ()  # not a field the block sets (position; type given as types)
            msg = f"its particle {k}: {msg}"
        return located((*where, *loc), msg)


def located(loc: tuple[str | int, ...], msg: str) -> ValidationError:
    """The error of a check across fields, located at ``loc`` within the model whose
    validator raises it. pydantic puts the model's own location in front (``case`` in a
    request to the service), so the loader and the service both name the field the
    check is about, not the whole case."""
    return ValidationError.from_exception_data(
        "Case",
        [InitErrorDetails(type="value_error", loc=loc, input=None, ctx={"error": msg})],
    )


def field_path(loc: Sequence[int | str]) -> str:
    """A pydantic error location as a path: ``particles[0].type``,
    ``interactions."1-2".velocityLimit``, ``materials.1.poissonsRatio``. The one spelling
    of the loader's messages and of the service's 422 answers (service/errors.py)."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            key = part if part.replace("_", "a").isalnum() else f'"{part}"'
            out += f".{key}" if out else key
    return out


def _format_errors(source: str, err: ValidationError) -> str:
    lines = []
    for e in err.errors():
        msg = e["msg"].removeprefix("Value error, ")
        path = field_path(e["loc"])
        # only an input that is not a table at all has no location
        lines.append(f"{source}: {path}: {msg}" if path else f"{source}: {msg}")
    return "\n".join(lines)


def parse_case(data: dict[str, Any], source: str = "<case>") -> Case:
    """Validate a case given as a mapping (from TOML or JSON); raise CaseError on bad input."""
    try:
        return Case.model_validate(data)
    except ValidationError as err:
        raise CaseError(_format_errors(source, err)) from None


def _cases_dir() -> Path:
    """The bundled cases: package data ``refmodel/cases`` in an installed copy (the
    wheel maps the repository's ``cases/`` there), else ``cases/`` of the checkout."""
    here = Path(__file__).resolve().parent
    installed = here / "cases"
    return installed if installed.is_dir() else here.parent / "cases"


#: the case files shipped with the project (``attrition cases``, ``GET /v1/cases``)
CASES_DIR = _cases_dir()


def bundled_cases() -> list[Path]:
    """The case files shipped in ``cases/``, sorted by name."""
    return sorted(CASES_DIR.glob("*.toml"))


def with_changes(case: Case, **tables: dict[str, Any]) -> Case:
    """``case`` dumped, its top-level tables updated from ``tables`` and parsed again.

    The update goes one level deeper: ``contact={"settings": {"a": "on"}}`` sets ``a``
    in the contact's settings and keeps the others. Any other value replaces what was
    there; an empty mapping too, so ``contact={"settings": {}}`` leaves no settings.
    The changed case carries no ``[[expect]]`` entries: they hold for the case as
    written, not for a variant of it."""
    data = case.model_dump(by_alias=True, exclude_unset=True, mode="json")
    data.pop("expect", None)
    for table, values in tables.items():
        node = data.setdefault(table, {})
        for key, value in values.items():
            if isinstance(value, dict) and value and isinstance(node.get(key), dict):
                node[key].update(value)
            else:
                node[key] = dict(value) if isinstance(value, dict) else value
    return parse_case(data, case.name)


def load_case_data(path: str | Path) -> tuple[Case, dict[str, Any]]:
    """Read and validate one case file: the case and the TOML it was read from. Its
    ``name`` must equal the file stem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise CaseError(f"{path}: cannot read: {err.strerror}") from None
    except UnicodeDecodeError:
        raise CaseError(f"{path}: not UTF-8 text") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise CaseError(f"{path}: not valid TOML: {err}") from None
    case = parse_case(data, str(path))
    if case.name != path.stem:
        raise CaseError(f"{path}: name: '{case.name}' must equal the file stem '{path.stem}'")
    return case, data


def load_case(path: str | Path) -> Case:
    """Read and validate one case file; its ``name`` must equal the file stem."""
    return load_case_data(path)[0]
