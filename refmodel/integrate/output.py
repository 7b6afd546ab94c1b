"""What a run writes: ``summary.json``, ``timeseries.csv`` and ``attrition.png``.

Per-particle output names are the seed's (``attrition``, ``attritionFlux``,
``attrition_erosive``, ``attrition_abrasive``, ``coating``,
``surfaceLiquidContent``); an output appears only when its setting is on.
Every file is written to a temporary name first and renamed, so a failed run
never leaves a half-written file behind."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from refmodel.integrate.stepper import Result
from refmodel.write import atomic_write

MAX_PLOTTED_PARTICLES = 12


@dataclass(frozen=True)
class Output:
    """One per-particle output: ``unit`` (SI, "1" dimensionless, None for a label),
    what it is, and ``required_by``, the setting that adds it (None: always written)."""

    unit: str | None
    description: str
    required_by: str | None = None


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
        "1", "The part of attrition lost to erosion (impacts).", "outputAttritionSeparate on"
    ),
    "attrition_abrasive": Output(
        "1", "The part of attrition lost to abrasion (sliding).", "outputAttritionSeparate on"
    ),
    "coating": Output(
        "1", "Coating left, as a fraction of the particle's volume.", "coatingAttrition on"
    ),
    "surfaceLiquidContent": Output(
        "1",
        "The particle's surface liquid content, which gates coating wear.",
        "coatingAttrition on",
    ),
    "species_mass": Output(
        "kg", "Mass of the coatingSpeciesName species left on the particle.", "coatingSpeciesName"
    ),
    "frictionalHeatingPower": Output(
        "W",
        "Frictional power heating the particle's surface in the last step (half of each "
        "contact's dissipated power).",
        "heating_tangential_history on",
    ),
    "frictionalHeat": Output(
        "J",
        "Frictional heat the particle's surface took over the run.",
        "heating_tangential_history on",
    ),
}


#: The time series' contact columns, written only for a run with ``contact_series``
#: (refmodel.integrate.run): the contact force's normal part and the overlap, as the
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


def _columns(result: Result) -> dict[str, bool]:
    s = result.scene.case.contact.settings
    pipe = result.pipeline
    return {
        "separate": s.on("output_attrition_separate"),
        "coating": pipe.active("coating"),
        "species": pipe.active("species"),
        "heating": pipe.active("heating"),
    }


def summary(result: Result) -> dict[str, Any]:
    """The run's summary as a JSON-ready mapping (units: SI)."""
    scene, p = result.scene, result.scene.particles
    cols = _columns(result)
    species = scene.case.contact.settings.coating_species_name
    # each Result property builds a whole array: read them once, not per particle
    attrition, flux = result.attrition, result.flux
    erosive, abrasive = (result.erosive, result.abrasive) if cols["separate"] else (None, None)
    coating = result.coating if cols["coating"] else None
    species_mass = result.species_mass if cols["species"] and species is not None else None
    power, heat = (result.heating_power, result.heat) if cols["heating"] else (None, None)
    particles = []
    for k in range(p.n):
        row: dict[str, Any] = {
            "id": int(p.ids[k]),
            "type": int(p.type[k]) + 1,
            "radius": float(p.radius[k]),
            "mass": float(p.mass[k]),
            "position": p.x[k].tolist(),
            "velocity": p.v[k].tolist(),
            "omega": p.omega[k].tolist(),
            "attrition": float(attrition[k]),
            "attritionFlux": float(flux[k]),
        }
        if erosive is not None and abrasive is not None:
            row["attrition_erosive"] = float(erosive[k])
            row["attrition_abrasive"] = float(abrasive[k])
        if coating is not None:
            row["coating"] = float(coating[k])
            row["surfaceLiquidContent"] = float(p.surface_liquid[k])
        if species_mass is not None:
            row["species_mass"] = {species: float(species_mass[k])}
        if power is not None and heat is not None:
            row["frictionalHeatingPower"] = float(power[k])
            row["frictionalHeat"] = float(heat[k])
        particles.append(row)
    return {
        "case": scene.case.name,
        "steps": scene.steps,
        "time": scene.steps * scene.dt,
        "timestep": scene.dt,
        "effects": result.pipeline.effects,
        "elapsed_s": result.elapsed_s,
        "impacts": len(result.impacts),
        "particles": particles,
    }


def timeseries_rows(result: Result) -> tuple[list[str], list[list[float | int]]]:
    """Header and rows of the time series: one row per sample and particle; a run
    with ``contact_series`` adds the :data:`CONTACT_SERIES` columns at the end."""
    cols = _columns(result)
    header = ["step", "time", "id", *STATE_COLUMNS, "attrition", "attritionFlux"]
    if cols["separate"]:
        header += ["attrition_erosive", "attrition_abrasive"]
    if cols["coating"]:
        header += ["coating"]
    if cols["heating"]:
        header += ["frictionalHeatingPower"]
    s, p = result.samples, result.scene.particles
    contacts = bool(s.normal_force)  # only a run with contact_series samples them
    if contacts:
        header += list(CONTACT_SERIES)
    dt = result.scene.dt
    rows: list[list[float | int]] = []
    for n, step in enumerate(s.step):
        coating = np.maximum(p.coating0 - s.attrition[n], 0.0) if cols["coating"] else None
        for k in range(p.n):
            row: list[float | int] = [
                step,
                step * dt,
                int(p.ids[k]),
                *s.x[n][k],
                *s.v[n][k],
                *s.omega[n][k],
                s.radius[n][k],
                s.mass[n][k],
                s.attrition[n][k],
                s.flux[n][k],
            ]
            if cols["separate"]:
                row += [s.erosive[n][k], s.abrasive[n][k]]
            if coating is not None:
                row += [coating[k]]
            if cols["heating"]:
                row += [s.heating_power[n][k]]
            if contacts:
                row += [s.normal_force[n][k], s.overlap[n][k]]
            rows.append([v if isinstance(v, int) else float(v) for v in row])
    return header, rows


def plot_attrition(result: Result) -> bytes:
    """PNG of attrition against time, one line a particle (the first few)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s, p = result.samples, result.scene.particles
    t = np.asarray(s.step) * result.scene.dt
    a = np.asarray(s.attrition)
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    for k in range(min(p.n, MAX_PLOTTED_PARTICLES)):
        ax.plot(t * 1e3, a[:, k], label=f"particle {p.ids[k]}")
    if p.n > MAX_PLOTTED_PARTICLES:
        ax.plot(t * 1e3, a.mean(axis=1), "k--", label="mean of all")
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("attrition (volume fraction)")
    ax.set_title(result.scene.case.name)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def write_outputs(result: Result, out_dir: str | Path) -> dict[str, Path]:
    """Write the three files into ``out_dir`` (created if needed); return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    header, rows = timeseries_rows(result)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(header)
    writer.writerows([[repr(v) if isinstance(v, float) else v for v in r] for r in rows])
    files = {
        "summary": out / "summary.json",
        "timeseries": out / "timeseries.csv",
        "plot": out / "attrition.png",
    }
    payloads = {
        "summary": (json.dumps(summary(result), indent=2, allow_nan=False) + "\n").encode(),
        "timeseries": text.getvalue().encode(),
        "plot": plot_attrition(result),
    }
    for key, path in files.items():
        atomic_write(path, payloads[key])
    return files
