"""Benchmark scenes: a dense bed of spheres on a floor, as a validated case."""

from __future__ import annotations

from typing import Any

from refmodel.case.files import parse_case
from refmodel.case.model import Case
from refmodel.case.tables import Interaction
from refmodel.contact import tangential_model

DIAMETER = 0.004  # m
#: (nx, ny, layers) of the beds of about 2, 200, 2,000 and 20,000 particles
SIZES = {2: (1, 1, 2), 200: (5, 5, 8), 2000: (10, 10, 20), 20000: (25, 25, 32)}


def dense_bed(
    n: int,
    steps: int,
    tangential: str = "history",
    settings: dict[str, Any] | None = None,
    interaction: dict[str, Any] | None = None,
    material: dict[str, Any] | None = None,
    globals_: dict[str, Any] | None = None,
) -> Case:
    """A simple-cubic lattice of ``n`` (a key of SIZES) 4 mm spheres pre-compressed by
    0.1 %, on a floor under gravity: every inner sphere has six contacts."""
    nx, ny, nz = SIZES[n]
    spacing = 0.999 * DIAMETER
    lo_z = 0.5 * DIAMETER - 0.5 * spacing  # the lowest layer touches the floor
    inter = {"coefficientRestitution": 0.5, "coefficientFriction": 0.5}
    # the tangential model's own per-pair properties, zero: its laws are off
    inter |= {
        Interaction.model_fields[f].alias or f: 0.0
        for f in tangential_model(tangential).pair_properties
    }
    data = {
        "name": f"dense_bed_{n}",
        "simulation": {
            "timestep": 1.0e-5,
            "duration": steps * 1.0e-5,
            "gravity": [0.0, 0.0, -9.81],
            "output_every": steps,
            "skin": 0.1 * DIAMETER,
        },
        "contact": {"normal": "hertz", "tangential": tangential, "settings": settings or {}},
        "materials": {"1": {"youngsModulus": 5.0e6, "poissonsRatio": 0.45, **(material or {})}},
        "interactions": {"1-1": inter | (interaction or {})},
        "globals": globals_ or {},
        "particle_blocks": [
            {
                "kind": "lattice",
                "lo": [0.0, 0.0, lo_z],
                "hi": [
                    (nx - 1) * spacing + DIAMETER + 1e-6,
                    (ny - 1) * spacing + DIAMETER + 1e-6,
                    lo_z + (nz - 1) * spacing + DIAMETER + 1e-6,
                ],
                "spacing": spacing,
                "diameter": DIAMETER,
                "density": 2500.0,
                "type": 1,
                "count": nx * ny * nz,
            }
        ],
        "walls": [{"type": 1, "plane": "zplane", "offset": 0.0}],
    }
    return parse_case(data, f"dense_bed_{n}")
