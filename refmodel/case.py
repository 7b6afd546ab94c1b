"""The case format: one TOML file a scene, validated here.

This module is the contract shared by the reference model, the HTTP service and
the LIGGGHTS harness. Field names at the edge are the seed's keywords
(``useVelocityLimit``, ``abrasiveWearSeverity`` ...); inside Python they are
snake_case attributes with the seed name as alias. Fields may be added later,
never renamed.

Units are SI throughout: m, s, kg, Pa, N.
"""

from __future__ import annotations

import math
import tomllib
from functools import cached_property
from pathlib import Path
from typing import Annotated, Any, Literal, get_args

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
from scipy.spatial import cKDTree

from .generate import generate_block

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
    """Time integration: ``timestep`` and ``duration`` in s, ``gravity`` in m/s^2."""

    timestep: Positive
    duration: Positive
    gravity: FiniteVector = (0.0, 0.0, 0.0)
    output_every: Count = 100
    effects: tuple[Effect, ...] | None = None
    skin: Positive | None = None  # m; neighbour-list skin, default half the smallest diameter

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

    use_velocity_limit: OnOff = Field("off", alias="useVelocityLimit")
    use_force_limit: OnOff = Field("off", alias="useForceLimit")
    use_attrition_limit: OnOff = Field("off", alias="useAttritionLimit")
    output_attrition_separate: OnOff = Field("off", alias="outputAttritionSeparate")
    heating_tangential_history: OnOff = Field("off", alias="heating_tangential_history")
    coating_species_name: Annotated[str, Field(pattern=SPECIES_PATTERN)] | None = Field(
        None, alias="coatingSpeciesName"
    )
    change_particle_mass: OnOff = Field("off", alias="changeParticleMass")
    change_particle_size: OnOff = Field("off", alias="changeParticleSize")
    coating_attrition: OnOff = Field("off", alias="coatingAttrition")

    @model_validator(mode="after")
    def _one_coating_mechanism(self) -> ContactSettings:
        if self.coating_species_name is not None and self.coating_attrition == "on":
            raise ValueError(
                "coatingSpeciesName and coatingAttrition are two alternative ways to tie "
                "attrition to a species; use one"
            )
        return self

    def on(self, field: str) -> bool:
        """Whether the on/off keyword stored in attribute ``field`` is on."""
        return bool(getattr(self, field) == "on")


class Contact(_Strict):
    """The contact model: ``pair_style gran model NORMAL tangential TANGENTIAL``."""

    normal: Literal["hertz", "hooke"] = "hertz"
    tangential: Literal["history", "no_history", "history/attrition"] = "history/attrition"
    settings: ContactSettings = ContactSettings()

    @model_validator(mode="after")
    def _settings_need_attrition(self) -> Contact:
        if self.tangential != "history/attrition":
            defaults = ContactSettings()
            for name, info in ContactSettings.model_fields.items():
                if name == "heating_tangential_history":
                    continue  # also a keyword of plain `history`
                if getattr(self.settings, name) != getattr(defaults, name):
                    raise ValueError(
                        f"settings.{info.alias} applies only to tangential "
                        f"'history/attrition', not '{self.tangential}'"
                    )
            if self.tangential == "no_history" and self.settings.on("heating_tangential_history"):
                raise ValueError(
                    "settings.heating_tangential_history applies to 'history' or "
                    "'history/attrition', not 'no_history'"
                )
        return self


class Material(_Strict):
    """Per-atom-type properties; ``youngsModulus`` in Pa."""

    youngs_modulus: Positive = Field(alias="youngsModulus")
    poissons_ratio: Annotated[
        float, Field(strict=True, gt=POISSON_RANGE[0], le=POISSON_RANGE[1]),
        BeforeValidator(_finite),
    ] = Field(alias="poissonsRatio")
    attrition_limit: Fraction | None = Field(None, alias="attritionLimit")
    max_moisture: NonNegative | None = Field(None, alias="maxMoisture")


class Interaction(_Strict):
    """Per-type-pair properties. Severities in 1/(N m) and 1/(Pa m); limits in m/s and N."""

    # ln e is taken (the damping's beta): e > 0; e = 1 is elastic
    coefficient_restitution: Annotated[
        float, Field(strict=True, gt=0.0, le=1.0), BeforeValidator(_finite)
    ] = Field(alias="coefficientRestitution")
    coefficient_friction: NonNegative = Field(alias="coefficientFriction")
    abrasive_wear_severity: NonNegative | None = Field(None, alias="abrasiveWearSeverity")
    erosive_wear_severity: NonNegative | None = Field(None, alias="erosiveWearSeverity")
    velocity_limit: NonNegative | None = Field(None, alias="velocityLimit")
    force_limit: NonNegative | None = Field(None, alias="forceLimit")


class Globals(_Strict):
    """Global scalars: ``coatingInit`` (volume fraction), ``characteristicVelocity`` (m/s)."""

    coating_init: Fraction | None = Field(None, alias="coatingInit")
    characteristic_velocity: Positive | None = Field(None, alias="characteristicVelocity")


class Particle(_Strict):
    """One sphere: ``diameter`` in m, ``density`` in kg/m^3, ``omega`` in rad/s."""

    id: Count | None = None
    type: Count
    diameter: Positive
    density: Positive
    position: FiniteVector
    velocity: FiniteVector = (0.0, 0.0, 0.0)
    omega: FiniteVector = (0.0, 0.0, 0.0)
    coating: Fraction | None = None
    surface_liquid_content: NonNegative | None = Field(None, alias="surfaceLiquidContent")
    species_mass: dict[Annotated[str, Field(pattern=SPECIES_PATTERN)], NonNegative] = Field(
        default_factory=dict
    )

    @property
    def radius(self) -> float:
        return 0.5 * self.diameter


def _vector(values: Any) -> tuple[float, float, float]:
    return (float(values[0]), float(values[1]), float(values[2]))


class ParticleBlock(_Strict):
    """Generated particles: a ``lattice`` block or a seeded ``random`` loose packing in
    the box [lo, hi] (m). One of ``diameter`` / ``diameter_range`` (uniform), one of
    ``type`` / ``types`` (fractions by type). Same block, same particles, everywhere."""

    kind: Literal["lattice", "random"]
    lo: FiniteVector
    hi: FiniteVector
    count: Count | None = None
    spacing: Positive | None = None
    diameter: Positive | None = None
    diameter_range: tuple[Positive, Positive] | None = None
    density: Positive
    type: Count | None = None
    types: dict[Annotated[str, Field(pattern=r"^[1-9][0-9]*$")], Fraction] | None = None
    velocity: FiniteVector = (0.0, 0.0, 0.0)
    velocity_spread: NonNegative = 0.0
    seed: Annotated[int, Field(strict=True, ge=0)] = 0
    coating: Fraction | None = None
    surface_liquid_content: NonNegative | None = Field(None, alias="surfaceLiquidContent")
    species_mass: dict[Annotated[str, Field(pattern=SPECIES_PATTERN)], NonNegative] = Field(
        default_factory=dict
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
        types = {self.type: 1.0} if self.type is not None else {
            int(k): v for k, v in (self.types or {}).items()
        }  # fmt: skip
        gen = generate_block(
            kind=self.kind, lo=self.lo, hi=self.hi, seed=self.seed, diameter=self.diameter,
            diameter_range=self.diameter_range, types=types, velocity=self.velocity,
            velocity_spread=self.velocity_spread, count=self.count, spacing=self.spacing,
        )  # fmt: skip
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
            )  # fmt: skip
            for k in range(len(gen.diameter))
        ]


class Wall(_Strict):
    """An infinite plane ``plane`` at ``offset`` (m), as a LIGGGHTS primitive wall; a
    non-zero in-plane ``velocity`` makes it shear (``fix wall/gran ... shear``)."""

    type: Count
    plane: Literal["xplane", "yplane", "zplane"]
    offset: Finite
    velocity: FiniteVector = (0.0, 0.0, 0.0)  # m/s, in the plane: the wall shears

    @property
    def axis(self) -> int:
        return "xyz".index(self.plane[0])

    @model_validator(mode="after")
    def _shears_in_plane(self) -> Wall:
        if self.velocity[self.axis] != 0.0:
            raise ValueError("velocity: a plane wall moves only within its plane")
        if sum(v != 0.0 for v in self.velocity) > 1:
            raise ValueError("velocity: LIGGGHTS shears a plane wall along one axis only")
        return self


def _pair_key(key: str) -> tuple[int, int]:
    parts = key.split("-")
    if len(parts) != 2 or not all(p.isdigit() and p == str(int(p)) and int(p) >= 1 for p in parts):
        raise ValueError(f"interactions: key '{key}' must look like 'I-J' with types I, J >= 1")
    i, j = int(parts[0]), int(parts[1])
    return (i, j) if i <= j else (j, i)


class Case(_Strict):
    """A whole scene. ``materials`` keys are atom types '1', '2', ...; ``interactions`` keys
    are type pairs 'I-J' (symmetric)."""

    name: Annotated[str, Field(pattern=NAME_PATTERN, max_length=80)]
    description: str = ""
    simulation: Simulation
    contact: Contact = Contact()
    materials: dict[str, Material]
    interactions: dict[str, Interaction]
    globals: Globals = Field(default_factory=Globals)
    particles: list[Particle] = Field(default_factory=list)
    particle_blocks: list[ParticleBlock] = Field(default_factory=list)
    walls: list[Wall] = Field(default_factory=list)
    #: relative tolerances of the LIGGGHTS cross-check, per quantity (docs/harness.md)
    check: dict[str, Positive] = Field(default_factory=dict)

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

    def label(self, n: int) -> str:
        """Where body ``n`` comes from, as a field path."""
        if n < len(self.particles):
            return f"particles[{n}]"
        n -= len(self.particles)
        for b, block in enumerate(self.particle_blocks):
            count = len(block.particles())
            if n < count:
                return f"particle_blocks[{b}] (its particle {n})"
            n -= count
        raise IndexError(n)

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
        return self._pairs()[(min(ti, tj), max(ti, tj))]

    def _pairs(self) -> dict[tuple[int, int], Interaction]:
        return {_pair_key(k): v for k, v in self.interactions.items()}

    @model_validator(mode="after")
    def _cross_checks(self) -> Case:
        self._check_blocks()
        self._check_interactions()
        self._check_types_and_ids()
        self._check_required_properties()
        self._check_bounded_shrinking()
        self._check_overlaps()
        return self

    def _check_blocks(self) -> None:
        for b, block in enumerate(self.particle_blocks):
            try:
                if not block.particles():
                    raise ValueError("the box holds no particle")
            except ValueError as err:
                raise ValueError(f"particle_blocks[{b}]: {err}") from None
        if not self.bodies:
            raise ValueError("particles: a case needs at least one particle or particle block")
        if self.particle_blocks and any(p.id is not None for p in self.particles):
            raise ValueError("particles: ids cannot be given together with particle_blocks")

    def _check_interactions(self) -> None:
        seen: dict[tuple[int, int], str] = {}
        for key in self.interactions:
            pair = _pair_key(key)
            if pair in seen:
                raise ValueError(f"interactions '{key}' and '{seen[pair]}' name the same type pair")
            if max(pair) > self.n_types:
                raise ValueError(f'interactions."{key}": type {max(pair)} has no [materials] entry')
            seen[pair] = key
        for i in range(1, self.n_types + 1):
            for j in range(i, self.n_types + 1):
                if (i, j) not in seen:
                    raise ValueError(f'interactions."{i}-{j}" is missing')

    def _check_types_and_ids(self) -> None:
        for n, p in enumerate(self.bodies):
            if p.type > self.n_types:
                raise ValueError(f"{self.label(n)}.type: type {p.type} has no [materials] entry")
        for n, w in enumerate(self.walls):
            if w.type > self.n_types:
                raise ValueError(f"walls[{n}].type: type {w.type} has no [materials] entry")
        ids = [p.id for p in self.particles]
        given = [i for i in ids if i is not None]
        if given and len(given) != len(ids):
            raise ValueError("particles: give an id to every particle or to none")
        if len(set(given)) != len(given):
            raise ValueError("particles: ids must be unique")

    def _check_required_properties(self) -> None:
        s = self.contact.settings
        attrition = self.contact.tangential == "history/attrition"
        particle_types = sorted({p.type for p in self.bodies})
        pairs = self._pairs()
        if self.contact.normal == "hooke" and self.globals.characteristic_velocity is None:
            raise ValueError("globals.characteristicVelocity is required by normal model hooke")
        if not attrition:
            return
        for (i, j), inter in pairs.items():
            where = f'interactions."{i}-{j}"'
            for field in ("abrasive_wear_severity", "erosive_wear_severity"):
                if getattr(inter, field) is None:
                    alias = Interaction.model_fields[field].alias
                    raise ValueError(f"{where}.{alias} is required by tangential history/attrition")
            if s.on("use_velocity_limit") and inter.velocity_limit is None:
                raise ValueError(f"{where}.velocityLimit is required by useVelocityLimit on")
            if s.on("use_force_limit") and inter.force_limit is None:
                raise ValueError(f"{where}.forceLimit is required by useForceLimit on")
        for t in particle_types:
            mat = self.material(t)
            if s.on("use_attrition_limit") and mat.attrition_limit is None:
                raise ValueError(
                    f"materials.{t}.attritionLimit is required by useAttritionLimit on"
                )
            if s.on("coating_attrition") and mat.max_moisture is None:
                raise ValueError(f"materials.{t}.maxMoisture is required by coatingAttrition on")
        if s.on("coating_attrition") and self.globals.coating_init is None:
            if any(p.coating is None for p in self.bodies):
                raise ValueError(
                    "globals.coatingInit is required by coatingAttrition on "
                    "(unless every particle sets coating)"
                )
        name = s.coating_species_name
        if name is not None:
            for n, p in enumerate(self.bodies):
                if name not in p.species_mass:
                    raise ValueError(
                        f"{self.label(n)}.species_mass.{name} is required by coatingSpeciesName"
                    )
                mass = sphere_mass(p.diameter, p.density)
                if p.species_mass[name] > mass:
                    raise ValueError(
                        f"{self.label(n)}.species_mass.{name} exceeds the particle's mass "
                        f"({mass:.6g} kg)"
                    )

    def effect_allowed(self, effect: str) -> bool:
        """Whether ``simulation.effects`` (if given) lets ``effect`` run."""
        effects = self.simulation.effects
        return effects is None or effect in effects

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
        if not shrinking or self.contact.tangential != "history/attrition":
            return
        for n, p in enumerate(self.bodies):
            bounds = []
            coating0 = p.coating if p.coating is not None else self.globals.coating_init
            coating = s.on("coating_attrition") and self.effect_allowed("coating")
            if s.on("use_attrition_limit") and self.effect_allowed("attrition_limit"):
                limit = self.material(p.type).attrition_limit
                assert limit is not None  # checked before
                bounds.append(limit * (coating0 or 0.0) if coating else limit)
            if coating:
                bounds.append(coating0 or 0.0)
            name = s.coating_species_name
            if name is not None and self.effect_allowed("species"):
                bounds.append(p.species_mass[name] / sphere_mass(p.diameter, p.density))
            if not bounds or min(bounds) >= 1.0:
                raise ValueError(
                    f"{self.label(n)}: {' and '.join(shrinking)} on needs the particle's "
                    "attrition bounded below 1 (useAttritionLimit with attritionLimit < 1, a "
                    "coating below 1, or a species mass below the particle's mass): a particle "
                    "that wore away whole would have no mass or size left"
                )

    def _check_overlaps(self) -> None:
        ps = self.bodies
        x = np.array([p.position for p in ps])
        r = np.array([p.radius for p in ps])
        if len(ps) > 1:
            pairs = cKDTree(x).query_pairs(2.0 * float(r.max()), output_type="ndarray")
            a, b = pairs[:, 0], pairs[:, 1]
            overlap = r[a] + r[b] - np.linalg.norm(x[a] - x[b], axis=1)
            bad = np.flatnonzero(overlap > MAX_INITIAL_OVERLAP * np.minimum(r[a], r[b]))
            if len(bad):
                k = bad[np.argmin(np.minimum(a[bad], b[bad]))]
                first, second = sorted((int(a[k]), int(b[k])))
                raise ValueError(
                    f"{self.label(first)} and {self.label(second)} overlap by "
                    f"{overlap[k]:.6g} m, more than {MAX_INITIAL_OVERLAP:g} of the smaller radius"
                )
        for n, w in enumerate(self.walls):
            overlap = r - np.abs(x[:, w.axis] - w.offset)
            bad = np.flatnonzero(overlap > MAX_INITIAL_OVERLAP * r)
            if len(bad):
                k = int(bad[0])
                raise ValueError(
                    f"{self.label(k)} overlaps walls[{n}] by {overlap[k]:.6g} m, more than "
                    f"{MAX_INITIAL_OVERLAP:g} of its radius"
                )


def _field_path(loc: tuple[int | str, ...]) -> str:
    """``particles[0].type``, ``interactions."1-2".velocityLimit``: one style everywhere."""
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
        path = _field_path(e["loc"])
        # whole-scene checks carry the field path in their message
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
    there; an empty mapping too, so ``contact={"settings": {}}`` leaves no settings."""
    data = case.model_dump(by_alias=True, exclude_unset=True, mode="json")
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
