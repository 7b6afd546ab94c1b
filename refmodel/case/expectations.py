"""The vocabulary of ``[[expect]]``: the quantities an entry may name, the sources of its
value, and the entry itself (refmodel.study.expect checks it against a run)."""

from __future__ import annotations

from typing import Annotated, Literal, NamedTuple

from pydantic import (
    Field,
    field_validator,
    model_validator,
)

from refmodel.case.errors import located
from refmodel.case.fields import Count, Finite, NonNegative, StrictModel
from refmodel.case.schema import meta


class ExpectQuantity(NamedTuple):
    """A quantity an ``[[expect]]`` entry may name: its unit ("1": dimensionless), what
    it is taken of ("particle": one particle at the end of the run; "contact": the
    scene's first contact, as refmodel.integrate.outcome.measure measures it; "scene": the whole
    scene at the end of the run), whether the converged mode gives it too, and what it
    is (cases/README.md's vocabulary table, refmodel.study.expect_tables.quantity_table)."""

    unit: str
    of: Literal["particle", "contact", "scene"]
    converged: bool
    meaning: str


#: The vocabulary of ``[[expect]]`` (refmodel/study/expect.py measures each one; cases/README.md).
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


#: The closed forms an entry may name as its source (``closed_form:NAME``) and the
#: quantities each gives; refmodel.study.closed_forms computes exactly these.
_V = ("vx", "vy", "vz")
_OMEGA = ("omegax", "omegay", "omegaz")
CLOSED_FORM_QUANTITIES: dict[str, frozenset[str]] = {
    "hertz_contact_time": frozenset({"contact_duration"}),
    "hertz_max_overlap": frozenset({"max_overlap"}),
    "hertz_max_force": frozenset({"peak_force"}),
    "hooke_contact_time": frozenset({"contact_duration"}),
    "hooke_max_overlap": frozenset({"max_overlap"}),
    "coefficient_restitution": frozenset({"restitution"}),
    "central_rebound": frozenset(_V),
    "slide_to_roll_speed": frozenset({*_V, *_OMEGA}),
    "slide_to_roll_abrasion": frozenset({"attrition_abrasive"}),
    "slide_to_roll_heat": frozenset({"frictionalHeat"}),
    "erosion_normal_impact": frozenset({"attrition_erosive"}),
    "oblique_gross_sliding": frozenset({*_V, *_OMEGA, "tangential_restitution"}),
    "attrition_cap": frozenset({"attrition", "coating", "species_mass", "mass", "radius"}),
    "initial_momentum": frozenset({"momentum_x", "momentum_y", "momentum_z"}),
    "initial_kinetic_energy": frozenset({"kinetic_energy"}),
}
#: Where an expected value comes from: a named closed form (refmodel/study/closed_forms.py),
#: the converged mode, a LIGGGHTS 3.8 run, or our own output.
EXPECT_SOURCE_PATTERN = r"^(closed_form:[a-z0-9_]+|converged|liggghts-3\.8|regression)$"


class Expectation(StrictModel):
    """One expected value of the case's run (``[[expect]]``; refmodel/study/expect.py checks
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
            gives_quantities = CLOSED_FORM_QUANTITIES.get(name)
            if gives_quantities is None:
                known = ", ".join(sorted(CLOSED_FORM_QUANTITIES))
                raise located(("source",), f"unknown closed form '{name}'; known: {known}")
            if self.quantity not in gives_quantities:
                gives = ", ".join(sorted(gives_quantities))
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
