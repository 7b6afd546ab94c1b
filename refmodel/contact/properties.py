"""Per-type and per-type-pair property tables, combined as LIGGGHTS 3.8 does.

``global_properties.cpp`` of LIGGGHTS 3.8 defines, for types i and j:

- Y*  = 1 / ((1 - nu_i^2) / Y_i + (1 - nu_j^2) / Y_j)                       [Pa]
- G*  = 1 / (2 (2 - nu_i)(1 + nu_i) / Y_i + 2 (2 - nu_j)(1 + nu_j) / Y_j)    [Pa]
- beta = ln(e) / sqrt(ln(e)^2 + pi^2)                                        [-]

Tables are indexed with 0-based types (LIGGGHTS type 1 is row 0)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PropertyTables:
    """Per-pair matrices (n_types, n_types) and per-type vectors (n_types,)."""

    youngs_eff: Array  # Pa
    shear_eff: Array  # Pa
    restitution_log: Array  # ln(e)
    beta_eff: Array  # -
    friction: Array  # -
    abrasive_severity: Array  # 1/(N m)
    erosive_severity: Array  # 1/(Pa m)
    velocity_limit: Array  # m/s
    force_limit: Array  # N
    attrition_limit: Array  # -, per type (inf where not given)
    max_moisture: Array  # -, per type (0 where not given)
    characteristic_velocity: float  # m/s, hooke only (nan where not given)

    def pair_rows(self, names: Sequence[str], ti: Any, tj: Any) -> Array:
        """The pair tables ``names`` (attribute names) at ``[ti, tj]`` (arrays of 0-based
        types), as rows (K, C)."""
        rows = [getattr(self, name)[ti, tj] for name in names]
        return np.array(rows, dtype=float).reshape(len(rows), -1)


def youngs_eff(y_i: Array, nu_i: Array, y_j: Array, nu_j: Array) -> Array:
    """Effective Young's modulus Y* in Pa, as LIGGGHTS' createYeff."""
    return 1.0 / ((1.0 - nu_i**2.0) / y_i + (1.0 - nu_j**2.0) / y_j)


def shear_eff(y_i: Array, nu_i: Array, y_j: Array, nu_j: Array) -> Array:
    """Effective shear modulus G* in Pa, as LIGGGHTS' createGeff."""
    return 1.0 / (2.0 * (2.0 - nu_i) * (1.0 + nu_i) / y_i + 2.0 * (2.0 - nu_j) * (1.0 + nu_j) / y_j)


def beta_from_restitution(e: Array) -> Array:
    """Damping ratio beta (negative for e < 1), as LIGGGHTS' createBetaEff."""
    log_e = np.log(e)
    return log_e / np.sqrt(log_e**2.0 + np.pi**2.0)
