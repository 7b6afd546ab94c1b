"""Which per-particle outputs a case has: each output documented once (unit, meaning,
the setting that adds it), and the one rule of which outputs a run with given settings
gives (:func:`wear_outputs`). The reference's summary and time series
(refmodel.integrate.output), the LIGGGHTS dumps the harness asks for, its comparison and
the post-processor all ask :func:`wear_outputs`; ``GET /v1/model`` and the service's
response schema read :data:`PARTICLE_OUTPUTS`."""

from __future__ import annotations

from dataclasses import dataclass

from refmodel.case.tables import ContactSettings, SettingField


@dataclass(frozen=True)
class Output:
    """One per-particle output: ``unit`` (SI, "1" dimensionless, None for a label),
    what it is, and ``setting``, the ContactSettings attribute that adds it (None:
    always written)."""

    unit: str | None
    description: str
    setting: SettingField | None = None

    @property
    def required_by(self) -> str | None:
        """The setting that adds it, as a case file writes it (``coatingAttrition on``)."""
        if self.setting is None:
            return None
        alias = str(ContactSettings.model_fields[self.setting].alias)
        return alias if self.setting == "coating_species_name" else f"{alias} on"


#: Every entry of a particle in summary.json, documented once: ``GET /v1/model`` and the
#: service's response schema (service/schemas.py ParticleSummary) read it from here.
PARTICLE_OUTPUTS: dict[str, Output] = {
    "id": Output(None, "LIGGGHTS atom id."),
    "type": Output(None, "Atom type."),
    "radius": Output("m", "Radius at the end of the run."),
    "mass": Output("kg", "Mass at the end of the run."),
    "position": Output("m", "Position of the centre at the end of the run."),
    "velocity": Output("m/s", "Velocity at the end of the run."),
    "omega": Output("rad/s", "Angular velocity at the end of the run."),
    "attrition": Output(
        "1",
        "Volume lost to erosion and abrasion over the run, as a fraction of the particle's "
        "initial volume.",
    ),
    "attritionFlux": Output(
        "1/s", "The last step's increase of attrition divided by the time step."
    ),
    "attrition_erosive": Output(
        "1", "The part of attrition lost to erosion (impacts).", "output_attrition_separate"
    ),
    "attrition_abrasive": Output(
        "1", "The part of attrition lost to abrasion (sliding).", "output_attrition_separate"
    ),
    "coating": Output(
        "1", "Coating left, as a fraction of the particle's volume.", "coating_attrition"
    ),
    "surfaceLiquidContent": Output(
        "1",
        "The particle's surface liquid content, which gates coating wear.",
        "coating_attrition",
    ),
    "species_mass": Output(
        "kg", "Mass of the coatingSpeciesName species left on the particle.", "coating_species_name"
    ),
    "frictionalHeatingPower": Output(
        "W",
        "Frictional power heating the particle's surface in the last step (half of each "
        "contact's dissipated power).",
        "heating_tangential_history",
    ),
    "frictionalHeat": Output(
        "J",
        "Frictional heat the particle's surface took over the run.",
        "heating_tangential_history",
    ),
}


#: The time series' contact columns, written only for a run with ``contact_series``
#: (refmodel.integrate.runner.run): the contact force's normal part and the overlap, as the
#: force evaluation of the sampled step computed them.
CONTACT_SERIES: dict[str, Output] = {
    "normalForce": Output(
        "N",
        "Normal contact force on the particle: the sum over its contacts (pairs and walls) "
        "of the normal model's F_n (elastic plus damping, signed, positive repulsive), "
        "as the sampled step applied it; 0 without contact.",
    ),
    "overlap": Output(
        "m",
        "Overlap delta_n of the particle's contacts (the largest if it has several), as "
        "the sampled step saw it; 0 without contact.",
    ),
}


#: Per-particle state columns, named as LIGGGHTS' ``dump custom`` names them.
STATE_COLUMNS = (
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "omegax",
    "omegay",
    "omegaz",
    "radius",
    "mass",
)


def enabled(settings: ContactSettings, name: str) -> bool:
    """Whether a run with ``settings`` gives the per-particle output ``name``: always, or
    its setting is on (a species named, for ``coatingSpeciesName``)."""
    setting = PARTICLE_OUTPUTS[name].setting
    return setting is None or getattr(settings, setting) not in (None, "off")


#: the outputs of the wear model, after the particle's state, in summary.json's order
WEAR_OUTPUTS = tuple(PARTICLE_OUTPUTS)[tuple(PARTICLE_OUTPUTS).index("attrition") :]


def wear_outputs(settings: ContactSettings) -> tuple[str, ...]:
    """The wear outputs a history/attrition run told ``settings`` gives, in
    :data:`WEAR_OUTPUTS` order: ``attrition`` and ``attritionFlux``, and each output a
    setting enables. The settings are those the run is told: a case's settings with the
    stages its pipeline leaves out off (refmodel.case.pipeline.Pipeline.staged_settings)."""
    return tuple(name for name in WEAR_OUTPUTS if enabled(settings, name))
