"""What a run writes: ``summary.json`` (with the run's ``warnings``, records of
refmodel.integrate.run_warnings), ``timeseries.csv`` and ``attrition.png``.

Per-particle output names are the seed's (``attrition``, ``attritionFlux``,
``attrition_erosive``, ``attrition_abrasive``, ``coating``,
``surfaceLiquidContent``); an output appears only when its setting is on.
Every file is written to a temporary name first and renamed, so a failed run
never leaves a half-written file behind."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from refmodel.case.outputs import CONTACT_SERIES, STATE_COLUMNS, wear_outputs
from refmodel.case.scene import Particles
from refmodel.integrate.results import Result, Samples
from refmodel.wear.accounting import coating_left
from refmodel.write import atomic_write

MAX_PLOTTED_PARTICLES = 12
Array = NDArray[np.float64]


def _outputs(result: Result) -> tuple[str, ...]:
    """The wear outputs of the run: those its settings, as its stages run them, enable."""
    told = result.pipeline.staged_settings(result.scene.case).settings
    return wear_outputs(told)


#: the wear outputs the time series carries, each a sample's per-particle values
SAMPLED: dict[str, Callable[[Samples, Particles, int], Array]] = {
    "attrition": lambda s, p, n: s.attrition[n],
    "attritionFlux": lambda s, p, n: s.flux[n],
    "attrition_erosive": lambda s, p, n: s.erosive[n],
    "attrition_abrasive": lambda s, p, n: s.abrasive[n],
    "coating": lambda s, p, n: coating_left(p.coating0, s.attrition[n]),
    "frictionalHeatingPower": lambda s, p, n: s.heating_power[n],
}


def summary(result: Result) -> dict[str, Any]:
    """The run's summary as a JSON-ready mapping (units: SI)."""
    scene, p = result.scene, result.scene.particles
    outputs = _outputs(result)
    species = scene.case.contact.settings.coating_species_name
    # each Result property builds a whole array: read them once, not per particle
    attrition, flux = result.attrition, result.flux
    separate = "attrition_erosive" in outputs
    erosive, abrasive = (result.erosive, result.abrasive) if separate else (None, None)
    coating = result.coating if "coating" in outputs else None
    species_mass = result.species_mass if "species_mass" in outputs else None
    heating = "frictionalHeatingPower" in outputs
    power, heat = (result.heating_power, result.heat) if heating else (None, None)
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
        if species_mass is not None and species is not None:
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
        # what the run found about its numbers (refmodel.integrate.run_warnings)
        "warnings": [w.record() for w in result.warnings],
    }


def timeseries_rows(result: Result) -> tuple[list[str], list[list[float | int]]]:
    """Header and rows of the time series: one row per sample and particle; a run
    with ``contact_series`` adds the :data:`CONTACT_SERIES` columns at the end."""
    sampled = [name for name in _outputs(result) if name in SAMPLED]
    header = ["step", "time", "id", *STATE_COLUMNS, *sampled]
    s, p = result.samples, result.scene.particles
    contacts = bool(s.normal_force)  # only a run with contact_series samples them
    if contacts:
        header += list(CONTACT_SERIES)
    dt = result.scene.dt
    rows: list[list[float | int]] = []
    for n, step in enumerate(s.step):
        values = [SAMPLED[name](s, p, n) for name in sampled]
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
                *(v[k] for v in values),
            ]
            if contacts:
                row += [s.normal_force[n][k], s.overlap[n][k]]
            rows.append([v if isinstance(v, int) else float(v) for v in row])
    return header, rows


def plot_attrition(result: Result) -> bytes:
    """PNG of attrition against time, one line a particle (the first few)."""
    # lazily, for start-up time: no plotting library at import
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
