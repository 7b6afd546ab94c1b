"""A case's materials and interactions combined into LIGGGHTS' property tables
(refmodel.contact.properties)."""

from __future__ import annotations

import numpy as np

from refmodel.case.model import Case
from refmodel.contact.properties import (
    Array,
    PropertyTables,
    beta_from_restitution,
    shear_eff,
    youngs_eff,
)


def build_tables(case: Case) -> PropertyTables:
    """Combine the case's materials and interactions into LIGGGHTS' tables."""
    n = case.n_types
    y = np.array([case.material(t).youngs_modulus for t in range(1, n + 1)])
    nu = np.array([case.material(t).poissons_ratio for t in range(1, n + 1)])
    yi, yj = np.meshgrid(y, y, indexing="ij")
    nui, nuj = np.meshgrid(nu, nu, indexing="ij")

    def pair_table(field: str, missing: float) -> Array:
        out = np.full((n, n), missing)
        for i in range(n):
            for j in range(n):
                value = getattr(case.interaction(i + 1, j + 1), field)
                if value is not None:
                    out[i, j] = value
        return out

    restitution = pair_table("coefficient_restitution", 1.0)
    limits = [case.material(t).attrition_limit for t in range(1, n + 1)]
    moisture = [case.material(t).max_moisture for t in range(1, n + 1)]
    char_vel = case.globals.characteristic_velocity
    return PropertyTables(
        youngs_eff=np.asarray(youngs_eff(yi, nui, yj, nuj)),
        shear_eff=np.asarray(shear_eff(yi, nui, yj, nuj)),
        restitution_log=np.log(restitution),
        beta_eff=np.asarray(beta_from_restitution(restitution)),
        friction=pair_table("coefficient_friction", 0.0),
        abrasive_severity=pair_table("abrasive_wear_severity", 0.0),
        erosive_severity=pair_table("erosive_wear_severity", 0.0),
        velocity_limit=pair_table("velocity_limit", 0.0),
        force_limit=pair_table("force_limit", 0.0),
        attrition_limit=np.array([np.inf if v is None else v for v in limits]),
        max_moisture=np.array([0.0 if v is None else v for v in moisture]),
        characteristic_velocity=float("nan") if char_vel is None else char_vel,
    )
