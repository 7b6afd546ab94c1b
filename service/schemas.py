"""Request and response schemas of the HTTP API, kept apart.

Field names at the edge are the seed's (``abrasiveWearSeverity``, ``useVelocityLimit``
...); bounds come from the case schema (refmodel/case/) through service/fields.py.
Every number must be finite: JSON ``NaN`` and ``Infinity`` are refused with 422.

Every field has its description and unit (refmodel/case/schema.py ``meta``); a field that is
a case quantity takes them from the case's field (``like``), a particle's output from
refmodel.case.outputs.PARTICLE_OUTPUTS."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Annotated, Any, ClassVar, Literal, TypeVar

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticUndefined

from refmodel.case.bodies import Particle
from refmodel.case.fields import OnOff
from refmodel.case.model import Case
from refmodel.case.outputs import CONTACT_SERIES, PARTICLE_OUTPUTS
from refmodel.case.schema import like, meta
from refmodel.case.tables import ContactSettings, Interaction, Material, Simulation
from refmodel.integrate.run_warnings import WARNINGS
from refmodel.study.sweep.values import GENERATORS, Values
from service.fields import finite
from service.settings import MAX_BATCH

AbrasiveSeverity = Annotated[float, finite(Interaction, "abrasive_wear_severity")]
ErosiveSeverity = Annotated[float, finite(Interaction, "erosive_wear_severity")]
VelocityLimit = Annotated[float, finite(Interaction, "velocity_limit")]
ForceLimit = Annotated[float, finite(Interaction, "force_limit")]
AttritionLimit = Annotated[float, finite(Material, "attrition_limit")]
Density = Annotated[float, finite(Particle, "density")]
Diameter = Annotated[float, finite(Particle, "diameter")]
NormalForce = Annotated[float, finite()]  # signed: the laws use |F_n|
SlidingDistance = Annotated[float, finite(ge=0.0)]
ImpactSpeed = Annotated[float, finite()]  # signed: the laws use |u|
SoFar = Annotated[float, finite(ge=0.0, le=1.0)]


T = TypeVar("T")
#: a column of 1 to MAX_BATCH values
Column = Annotated[list[T], Field(min_length=1, max_length=MAX_BATCH)]


def _field(
    default: Any = PydanticUndefined,
    *,
    unit: str | None,
    description: str,
    required_by: str | None = None,
) -> Any:
    extra = meta(unit=unit, required_by=required_by)
    return Field(default, description=description, json_schema_extra=extra)


#: each input of a wear request, documented once for the one-contact and the batch call:
#: call it with the field's default (none: required)
INPUTS: dict[str, Callable[..., Any]] = {
    "useVelocityLimit": partial(like, ContactSettings, "use_velocity_limit"),
    "useForceLimit": partial(like, ContactSettings, "use_force_limit"),
    "useAttritionLimit": partial(like, ContactSettings, "use_attrition_limit"),
    "normalForce": partial(
        _field,
        unit="N",
        description="Normal force F_n of the contact; the law takes its "
        "magnitude, so its sign does not matter.",
    ),
    "slidingDistance": partial(
        _field,
        unit="m",
        description="Sliding distance ds of the contact, the length of "
        "its relative tangential displacement.",
    ),
    "impactSpeed": partial(
        _field,
        unit="m/s",
        description="Impact speed u: the normal component of the "
        "relative velocity at first contact; the law takes its magnitude.",
    ),
    "density": partial(like, Particle, "density"),
    "diameter": partial(like, Particle, "diameter"),
    "abrasiveWearSeverity": partial(like, Interaction, "abrasive_wear_severity", required_by=None),
    "erosiveWearSeverity": partial(like, Interaction, "erosive_wear_severity", required_by=None),
    "attritionSoFar": partial(
        _field,
        unit="1",
        description="Attrition of the particle before this contact, a "
        "fraction of its initial volume; the attrition cap counts it.",
    ),
    "velocityLimit": partial(like, Interaction, "velocity_limit"),
    "forceLimit": partial(like, Interaction, "force_limit"),
    "attritionLimit": partial(
        like, Material, "attrition_limit", required_by="useAttritionLimit on"
    ),
}


class _Request(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    useVelocityLimit: OnOff = INPUTS["useVelocityLimit"]("off")
    useForceLimit: OnOff = INPUTS["useForceLimit"]("off")
    useAttritionLimit: OnOff = INPUTS["useAttritionLimit"]("off")

    #: (keyword, property it requires)
    REQUIRES: ClassVar[tuple[tuple[str, str], ...]] = (
        ("useVelocityLimit", "velocityLimit"),
        ("useForceLimit", "forceLimit"),
        ("useAttritionLimit", "attritionLimit"),
    )

    #: the kernel's (refmodel.wear.laws.wear_batch) argument of each input field
    KERNEL_ARGS: ClassVar[tuple[tuple[str, str], ...]] = (
        ("normalForce", "normal_force"),
        ("slidingDistance", "sliding_distance"),
        ("impactSpeed", "impact_speed"),
        ("density", "density"),
        ("diameter", "diameter"),
        ("abrasiveWearSeverity", "abrasive_severity"),
        ("erosiveWearSeverity", "erosive_severity"),
        ("attritionSoFar", "attrition_so_far"),
        ("velocityLimit", "velocity_limit"),
        ("forceLimit", "force_limit"),
        ("attritionLimit", "attrition_limit"),
    )

    def kernel_args(self) -> dict[str, Any]:
        """The request as the kernel's keyword arguments; a limit whose keyword is off
        is None (the kernel's "off")."""
        off = {prop for key, prop in self.REQUIRES if getattr(self, key) != "on"}
        return {arg: None if name in off else getattr(self, name) for name, arg in self.KERNEL_ARGS}

    def missing(self) -> list[tuple[str, str]]:
        """(field, reason) for each property a keyword that is on requires but is absent."""
        return [
            (prop, f"{prop} is required by {key} on")
            for key, prop in self.REQUIRES
            if getattr(self, key) == "on" and getattr(self, prop) is None
        ]


class WearRequest(_Request):
    """One contact of one particle: one impact at ``impactSpeed`` plus sliding
    ``slidingDistance`` under ``normalForce``. A limit is used only when its
    ``use...Limit`` is on."""

    normalForce: NormalForce = INPUTS["normalForce"]()
    slidingDistance: SlidingDistance = INPUTS["slidingDistance"]()
    impactSpeed: ImpactSpeed = INPUTS["impactSpeed"]()
    density: Density = INPUTS["density"]()
    diameter: Diameter = INPUTS["diameter"]()
    abrasiveWearSeverity: AbrasiveSeverity = INPUTS["abrasiveWearSeverity"]()
    erosiveWearSeverity: ErosiveSeverity = INPUTS["erosiveWearSeverity"]()
    attritionSoFar: SoFar = INPUTS["attritionSoFar"](0.0)
    velocityLimit: VelocityLimit | None = INPUTS["velocityLimit"](None)
    forceLimit: ForceLimit | None = INPUTS["forceLimit"](None)
    attritionLimit: AttritionLimit | None = INPUTS["attritionLimit"](None)


class WearBatchRequest(_Request):
    """Columns of N contacts; the per-material fields (and ``attritionSoFar``) may be a
    single number for all. Every list must have N entries, N = len(normalForce)."""

    normalForce: Column[NormalForce] = INPUTS["normalForce"]()
    slidingDistance: Column[SlidingDistance] = INPUTS["slidingDistance"]()
    impactSpeed: Column[ImpactSpeed] = INPUTS["impactSpeed"]()
    density: Density | Column[Density] = INPUTS["density"]()
    diameter: Diameter | Column[Diameter] = INPUTS["diameter"]()
    abrasiveWearSeverity: AbrasiveSeverity | Column[AbrasiveSeverity] = INPUTS[
        "abrasiveWearSeverity"
    ]()
    erosiveWearSeverity: ErosiveSeverity | Column[ErosiveSeverity] = INPUTS["erosiveWearSeverity"]()
    attritionSoFar: SoFar | Column[SoFar] = INPUTS["attritionSoFar"](0.0)
    velocityLimit: VelocityLimit | Column[VelocityLimit] | None = INPUTS["velocityLimit"](None)
    forceLimit: ForceLimit | Column[ForceLimit] | None = INPUTS["forceLimit"](None)
    attritionLimit: AttritionLimit | Column[AttritionLimit] | None = INPUTS["attritionLimit"](None)

    def mismatched(self) -> list[tuple[str, str]]:
        """(field, reason) for each column whose length differs from normalForce's."""
        n = len(self.normalForce)
        return [
            (name, f"has {len(value)} values, normalForce has {n}")
            for name, value in self
            if isinstance(value, list) and len(value) != n
        ]


#: the outputs of one contact, documented once for the one-contact and the batch answer
OUTPUTS: dict[str, Callable[..., Any]] = {
    "xi_abrasive": partial(
        _field,
        unit="1",
        description="Abrasion of this contact, alpha_a |F_n| ds (zero "
        "below the force limit), as granted under the attrition cap: a fraction of the "
        "particle's initial volume.",
    ),
    "xi_erosive": partial(
        _field,
        unit="1",
        description="Erosion of this contact, alpha_e u^2 rho d (zero "
        "at or below the velocity limit), as granted under the attrition cap: a fraction "
        "of the particle's initial volume.",
    ),
    "attrition": partial(
        _field,
        unit="1",
        description="The particle's attrition after this contact: "
        "attritionSoFar plus the two granted increments.",
    ),
    "velocity": partial(
        _field,
        unit=None,
        description="useVelocityLimit held the erosion at zero (|u| <= velocityLimit).",
    ),
    "force": partial(
        _field,
        unit=None,
        description="useForceLimit held the abrasion at zero (|F_n| < forceLimit).",
    ),
    "capped": partial(
        _field,
        unit=None,
        description="The attrition cap (attritionLimit with "
        "useAttritionLimit on, else the whole volume) scaled the increments down.",
    ),
    "limits": partial(_field, unit=None, description="Which limits acted."),
}


class Limits(BaseModel):
    """Which limits acted on the contact."""

    velocity: bool = OUTPUTS["velocity"]()
    force: bool = OUTPUTS["force"]()
    attrition: bool = OUTPUTS["capped"]()


class WearResponse(BaseModel):
    """The wear of one contact, in fractions of the particle's initial volume."""

    xi_abrasive: float = OUTPUTS["xi_abrasive"]()
    xi_erosive: float = OUTPUTS["xi_erosive"]()
    attrition: float = OUTPUTS["attrition"]()
    limits: Limits = OUTPUTS["limits"]()


class LimitColumns(BaseModel):
    """Which limits acted, one entry a contact."""

    velocity: list[bool] = OUTPUTS["velocity"]()
    force: list[bool] = OUTPUTS["force"]()
    attrition: list[bool] = OUTPUTS["capped"]()


class WearBatchResponse(BaseModel):
    """The wear of N contacts, one column entry a contact, in request order."""

    count: int = _field(unit="1", description="Number of contacts N.")
    xi_abrasive: list[float] = OUTPUTS["xi_abrasive"]()
    xi_erosive: list[float] = OUTPUTS["xi_erosive"]()
    attrition: list[float] = OUTPUTS["attrition"]()
    limits: LimitColumns = OUTPUTS["limits"]()


class CaseInfo(BaseModel):
    """A bundled case."""

    name: str = like(Case, "name")
    description: str = like(Case, "description")
    bodies: int = _field(unit="1", description="Number of particles, listed and generated.")
    steps: int = _field(unit="1", description="Number of time steps of a run.")


class CaseDetail(CaseInfo):
    """A bundled case and its content."""

    case: dict[str, Any] = _field(
        unit=None, description="The case as its file gives it, tables as objects."
    )


class Health(BaseModel):
    """The server is up."""

    status: str = _field(unit=None, description='"ok" while the server answers.')
    version: str = _field(unit=None, description="Version of attrition-kit.")


_TIMESERIES = partial(
    _field, unit=None, description="Also return the time series (all samples of all particles)."
)


class SimulateRequest(BaseModel):
    """A case in the case format (the TOML file's tables as JSON objects)."""

    model_config = ConfigDict(extra="forbid")

    case: Case = _field(unit=None, description="The case to run, in the case format.")
    timeseries: bool = _TIMESERIES(False)
    contacts: bool = _field(
        False,
        unit=None,
        description="Also put each particle's contact columns into the time series: "
        + "; ".join(f"{k} ({o.unit}): {o.description}" for k, o in CONTACT_SERIES.items())
        + " Needs timeseries.",
    )


class RunOptions(BaseModel):
    """Options of ``POST /v1/cases/{name}/run``."""

    model_config = ConfigDict(extra="forbid")

    timeseries: bool = _TIMESERIES(False)


def _output(name: str, default: Any = PydanticUndefined) -> Any:
    out = PARTICLE_OUTPUTS[name]
    return _field(default, unit=out.unit, description=out.description, required_by=out.required_by)


class ParticleSummary(BaseModel):
    """One particle at the end of the run; the optional fields appear when the case's
    settings produce them (outputAttritionSeparate, coatingAttrition, the coating
    species, heating_tangential_history)."""

    id: int = _output("id")
    type: int = _output("type")
    radius: float = _output("radius")
    mass: float = _output("mass")
    position: list[float] = _output("position")
    velocity: list[float] = _output("velocity")
    omega: list[float] = _output("omega")
    attrition: float = _output("attrition")
    attritionFlux: float = _output("attritionFlux")
    attrition_erosive: float | None = _output("attrition_erosive", None)
    attrition_abrasive: float | None = _output("attrition_abrasive", None)
    coating: float | None = _output("coating", None)
    surfaceLiquidContent: float | None = _output("surfaceLiquidContent", None)
    species_mass: dict[str, float] | None = _output("species_mass", None)
    frictionalHeatingPower: float | None = _output("frictionalHeatingPower", None)
    frictionalHeat: float | None = _output("frictionalHeat", None)


class TimeSeries(BaseModel):
    """One row a sample and particle."""

    columns: list[str] = _field(
        unit=None,
        description="Names of the row entries: step, time, id, the state as "
        "LIGGGHTS' dump names it (x, vx, omegax, radius, mass ...) and the outputs, then "
        "with contacts normalForce (N) and overlap (m); SI units.",
    )
    rows: list[list[float]] = _field(unit=None, description="The rows, in sample order.")


class RunWarningRecord(BaseModel):
    """A warning about the run's numbers (docs/model.md, "Warnings")."""

    code: str = _field(
        unit=None,
        description="What was found, one of: "
        + "; ".join(f"{k.code} ({k.raised})" for k in WARNINGS.values())
        + ".",
    )
    particle: int | None = _field(
        unit=None, description="The particle's id (as in particles[].id); null for the case."
    )
    step: int | None = _field(
        unit="1", description="The step it was found at; null if before the run (the advisor)."
    )
    message: str = _field(unit=None, description="The warning, for people.")


class SimulateResponse(BaseModel):
    """The run's summary at its end."""

    case: str = like(Case, "name")
    steps: int = _field(unit="1", description="Number of time steps run.")
    time: float = _field(unit="s", description="Simulated time, steps x timestep.")
    timestep: float = like(Simulation, "timestep")
    effects: list[str] = _field(
        unit=None, description="The wear stages that ran (attrition run --explain says why)."
    )
    elapsed_s: float = _field(unit="s", description="Wall-clock time of the run.")
    impacts: int = _field(unit="1", description="Number of erosion events (first contacts).")
    particles: list[ParticleSummary] = _field(
        unit=None, description="Every particle at the end of the run."
    )
    timeseries: TimeSeries | None = _field(
        None, unit=None, description="The time series, when asked for."
    )
    warnings: list[RunWarningRecord] = _field(
        unit=None,
        description="What the time-step advisor and the run found about these numbers, "
        "in order (empty: nothing). A run that cannot be physics is refused (422) instead.",
    )


class Problem(BaseModel):
    """An error that is not about one field (400, 404, 413, 503, 504)."""

    detail: str = _field(unit=None, description="What went wrong.")


class FieldError(BaseModel):
    """One field's problem."""

    field: str = _field(
        unit=None,
        description="Its path in the request, spelled as the case loader spells "
        'it: case.particles[0].type, case.interactions."1-2".velocityLimit, normalForce[3].',
    )
    loc: list[str | int] = _field(unit=None, description="The same path as pydantic's list.")
    msg: str = _field(unit=None, description="Why the field is refused.")
    type: str = _field(unit=None, description="pydantic's error type (value_error ...).")


class ValidationProblem(BaseModel):
    """422: every field that is wrong, and why."""

    detail: list[FieldError] = _field(unit=None, description="One entry a refused field.")


# -- sweeps (POST /v1/sweep, docs/sweeps.md) -----------------------------------------

SweepNumber = Annotated[float, Field(allow_inf_nan=False)]
#: a generator's start, stop and count
Generator = Annotated[list[SweepNumber], Field(min_length=3, max_length=3)]
#: the generators of refmodel.study.sweep.values.GENERATORS but ``values`` (a list of its
#: own)
GENERATOR_HELP = {
    "linspace": "count values evenly spaced from start to stop (numpy.linspace)",
    "logspace": "count values spaced geometrically from start to stop, both > 0 "
    "(numpy.geomspace: the values themselves, not their exponents)",
    "uniform": "count random values, uniform on [start, stop), drawn from seed",
    "loguniform": "count random values, exp(uniform(ln start, ln stop)), start and "
    "stop > 0, drawn from seed",
}
_AXIS_NUMBERS = "; in the unit of the field the path names (impact.angle: deg)."


def _generator(kind: str) -> Any:
    return _field(
        None,
        unit=None,
        description=f"[start, stop, count]: {GENERATOR_HELP[kind]}" + _AXIS_NUMBERS,
    )


class SweepAxis(BaseModel):
    """One axis, as a sweep file's ``[[vary]]`` table: the path of a numeric field of
    the case (or an impact helper) and exactly one of ``values``, ``linspace``,
    ``logspace``, ``uniform``, ``loguniform``."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {"path": "impact.speed", "linspace": [1.0, 4.0, 4]},
                {"path": "impact.angle", "values": [0.0, 30.0, 60.0]},
                {"path": "materials.1.youngsModulus", "logspace": [5e6, 5e8, 3]},
            ]
        },
    )

    path: str = Field(
        min_length=1,
        max_length=200,
        description="The field varied, by the case file's keywords, dotted "
        "(materials.1.youngsModulus, interactions.1-2.erosiveWearSeverity, "
        "particles.1.diameter, particles.1.velocity.0: lists counted from 1, vector "
        "components from 0), or an impact helper: impact.speed (m/s), impact.angle "
        "(deg, 0 head-on to 90 grazing), impact.spin (rad/s), in the base case's "
        "impact frame (docs/sweeps.md).",
        json_schema_extra=meta(unit=None, examples=["impact.speed"]),
    )
    values: list[SweepNumber] | None = _field(
        None, unit=None, description="The values themselves, in this order" + _AXIS_NUMBERS
    )
    linspace: Generator | None = _generator("linspace")
    logspace: Generator | None = _generator("logspace")
    uniform: Generator | None = _generator("uniform")
    loguniform: Generator | None = _generator("loguniform")

    @field_validator("values", "linspace", "logspace", "uniform", "loguniform")
    @classmethod
    def _numbers(cls, numbers: list[float] | None, info: ValidationInfo) -> list[float] | None:
        # the sweep module's own check, so that its reasons are the ones the CLI prints
        if numbers is not None:
            assert info.field_name is not None
            Values(info.field_name, tuple(numbers)).check()
        return numbers

    @model_validator(mode="after")
    def _one_generator(self) -> SweepAxis:
        if len(self.given()) != 1:
            raise ValueError(
                f"give exactly one of {', '.join(GENERATORS)}, not {len(self.given())}"
            )
        return self

    def given(self) -> list[tuple[str, list[float]]]:
        """(generator, numbers) of each generator given (one, when valid)."""
        return [
            (kind, numbers)
            for kind in ("values", *GENERATOR_HELP)
            if (numbers := getattr(self, kind)) is not None
        ]


class SweepRequest(BaseModel):
    """A case and the axes to sweep it over (docs/sweeps.md): the members are the case
    with the axes' values applied, run by the reference model as one vectorised
    ensemble (refmodel.integrate.ensemble)."""

    model_config = ConfigDict(extra="forbid")

    case: Case = _field(
        unit=None,
        description="The base case, in the case format (as POST /v1/simulate takes "
        "it): one particle and walls, or two particles.",
    )
    axes: list[SweepAxis] = Field(
        min_length=1,
        max_length=8,
        description="The axes, the first the slowest of a product.",
        json_schema_extra=meta(
            unit=None,
            examples=[
                [
                    {"path": "impact.speed", "linspace": [1.0, 4.0, 4]},
                    {"path": "impact.angle", "values": [0.0, 45.0]},
                ]
            ],
        ),
    )
    combine: Literal["product", "zip"] = _field(
        "product",
        unit=None,
        description="product: every combination, the first axis slowest; zip: member m "
        "takes the m-th value of each axis (equal lengths).",
    )
    seed: int | None = Field(
        None,
        ge=0,
        le=2**63 - 1,
        description="Seed of the random axes (uniform, loguniform): the same seed draws "
        "the same values. Without one a seed is drawn and returned; a sweep without "
        "random axes has none (null).",
        json_schema_extra=meta(unit=None),
    )
    mode: Literal["standard", "synchronised"] = _field(
        "standard",
        unit=None,
        description="The fixed-step integration mode (docs/model.md): standard is "
        "LIGGGHTS' step, synchronised moves the tangential spring with the half "
        "step's relative velocity.",
    )


class SweepAxisResult(BaseModel):
    """An axis of the sweep as it ran: its path, unit, how its values were given and
    the values themselves."""

    path: str = _field(unit=None, description="The path varied.")
    unit: str = _field(
        unit=None,
        description='The unit of its values ("" where the field has none; impact.angle deg).',
    )
    generator: str = _field(
        unit=None, description="values, linspace, logspace, uniform or loguniform."
    )
    arguments: list[float] = _field(
        unit=None,
        description="The values as given, or a generator's start, stop and count.",
    )
    values: list[float] = _field(
        unit=None, description="The axis's values, in order (random ones as drawn)."
    )


#: a cell of a sweep's table: a number, a member's index, a reason, or null
Cell = float | int | str | None


class SweepResponse(BaseModel):
    """The sweep's table, one entry a member in member order, as columns: the columns
    of ``attrition sweep``'s sweep.csv (docs/sweeps.md) with their units. A cell the
    csv leaves empty (a member without contact) or that is not finite (NaN: a contact
    that has not ended) is null. With ``Accept: text/csv`` the answer is instead the
    bytes of the sweep.csv ``attrition sweep`` writes for the same sweep."""

    case: str = like(Case, "name")
    mode: str = _field(unit=None, description="The integration mode it ran in.")
    combine: str = _field(unit=None, description="product or zip.")
    members: int = _field(unit="1", description="Number of members (rows).")
    seed: int | None = _field(
        unit=None, description="The random axes' seed (drawn if none was given); null without."
    )
    axes: list[SweepAxisResult] = _field(unit=None, description="The axes, in order.")
    columns: dict[str, list[Cell]] = _field(
        unit=None,
        description="Each column of sweep.csv by name, in its order: member (index), one "
        "an axis (by its path), vx_K ... omegaz_K, restitution, tangential_restitution, "
        "contact_duration, max_overlap, attrition_K, attrition_erosive_K, "
        "attrition_abrasive_K (and coating_K, species_mass_K, frictionalHeat_K as the "
        "case's settings add them), no_contact (null, or why a member had no contact), "
        "warnings (null, or the codes of the member's warnings joined by ;). "
        "Units in units.",
    )
    units: dict[str, str] = _field(
        unit=None,
        description='Each column\'s unit: SI, "1" dimensionless, "" for the index and labels.',
    )
    sweep_hash: str = _field(
        unit=None,
        description="sha256 of the spec and mode, as sweep.json's: equal hashes, the same sweep.",
    )
    elapsed_s: float = _field(unit="s", description="Wall-clock time of the run.")
    warnings: list[list[RunWarningRecord]] = _field(
        unit=None,
        description="One list a member, in member order: what the time-step advisor and the "
        "member's run found about its numbers (the warnings column has their codes).",
    )
