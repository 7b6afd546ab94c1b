"""Tangential ``history/attrition``: the forces of ``history``, unchanged, and the wear of
the particles in contact (the seed document; docs/model.md R1-R17).

The mechanics are :mod:`refmodel.contact.history`'s. What this model adds is declared
here and computed by the wear stages of the pipeline (refmodel.case.pipeline): erosion once
per contact and abrasion every step (laws in refmodel.wear), the per-particle caps and
what follows the attrition (refmodel.wear.accounting). It accepts all the seed's settings.
"""

from __future__ import annotations

from refmodel.contact.history import History


class HistoryAttrition(History):
    """``tangential history/attrition``."""

    name = "history/attrition"
    wears = True
    # the model's per-pair properties; zero is valid and switches a law off (R17)
    pair_properties = ("abrasive_wear_severity", "erosive_wear_severity")
    settings = frozenset(
        {
            "use_velocity_limit",
            "use_force_limit",
            "use_attrition_limit",
            "output_attrition_separate",
            "heating_tangential_history",
            "coating_species_name",
            "change_particle_mass",
            "change_particle_size",
            "coating_attrition",
        }
    )
    mechanics = "history"


MODEL = HistoryAttrition()
