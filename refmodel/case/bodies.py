"""The bodies of a case file: particles, particle blocks (generated particles) and plane
walls; the other tables are in refmodel.case.tables.

Field names at the edge are the case format's keywords (``surfaceLiquidContent`` ...);
inside Python they are snake_case attributes with the keyword as alias. Each field
carries its description, unit and what makes it required (refmodel.case.schema
``meta``); ``GET /v1/model`` and the field tables of cases/README.md are read from them
(``python -m refmodel.case.schema_doc``). Units are SI: m, s, kg."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from refmodel.case.errors import located
from refmodel.case.fields import (
    MAX_INITIAL_OVERLAP,
    SPECIES_PATTERN,
    Count,
    Finite,
    FiniteVector,
    Fraction,
    NonNegative,
    Positive,
    StrictModel,
)
from refmodel.case.generate import BlockKind, generate_block
from refmodel.case.schema import like, meta


class Particle(StrictModel):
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


class ParticleBlock(StrictModel):
    """Generated particles: a ``lattice`` block or a seeded ``random`` loose packing in
    the box [lo, hi]. One of ``diameter`` / ``diameter_range``, one of ``type`` /
    ``types``. Same block, same particles, everywhere."""

    kind: BlockKind = Field(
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


class Wall(StrictModel):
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
