"""Hooke normal force, stiffness from the characteristic velocity: LIGGGHTS 3.8
``normal_model_hooke.h``.

With v_c the characteristic velocity (``globals.characteristicVelocity``):

    kn = 16/15 sqrt(R*) Y* (15 m* v_c^2 / (16 sqrt(R*) Y*))^(1/5),  kt = kn
    gamman = sqrt(4 m* kn ln(e)^2 / (ln(e)^2 + pi^2)),  gammat = gamman
    Fn = kn deltan - gamman vn

So the coefficients do not depend on the overlap; kn ~ R*^(2/5) m*^(1/5) and gamman ~
R*^(1/5) m*^(3/5).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from refmodel.contact.base import NormalForce, NormalModel, Scaling

Array = NDArray[np.float64]


def hooke(
    deltan: Array,
    vn: Array,
    reff: Array,
    meff: Array,
    youngs_eff: Array,
    restitution_log: Array,
    characteristic_velocity: float,
) -> NormalForce:
    """Hooke normal force as LIGGGHTS: overlap ``deltan`` (m), normal velocity ``vn``
    (m/s), R* (m), m* (kg), Y* (Pa), ln(e), v_c (m/s)."""
    sqrtval = np.sqrt(reff)
    kn = (
        16.0
        / 15.0
        * sqrtval
        * youngs_eff
        * (15.0 * meff * characteristic_velocity**2 / (16.0 * sqrtval * youngs_eff)) ** 0.2
    )
    log_sq = restitution_log * restitution_log
    gamman = np.sqrt(4.0 * meff * kn * log_sq / (log_sq + np.pi * np.pi))
    fn = -gamman * vn + kn * deltan
    return NormalForce(fn=fn, kn=kn, kt=kn.copy(), gamman=gamman, gammat=gamman)


class Hooke(NormalModel):
    """``normal hooke``."""

    name = "hooke"
    pair_coefficients = ("youngs_eff", "restitution_log")
    global_coefficients = ("characteristic_velocity",)
    tangent_factor = 1.0
    scaling = Scaling(k_overlap=0.0, g_overlap=0.0, k_reff=0.4, k_meff=0.2, g_reff=0.2, g_meff=0.6)

    def force(
        self, deltan: Array, vn: Array, reff: Array, meff: Array, **c: Array | float
    ) -> NormalForce:
        return hooke(
            deltan,
            vn,
            reff,
            meff,
            np.asarray(c["youngs_eff"]),
            np.asarray(c["restitution_log"]),
            float(c["characteristic_velocity"]),
        )

    def scale(self, delta: float) -> tuple[float, float]:
        return 1.0, 1.0

    def size_scale(self, q_reff: float, q_meff: float) -> tuple[float, float]:
        return q_reff**0.4 * q_meff**0.2, q_reff**0.2 * q_meff**0.6

    def contact_time(self, m_eff: float, r_eff: float, speed: float, **c: float) -> float | None:
        one = np.ones(1)
        kn = hooke(
            np.zeros(1),
            np.zeros(1),
            r_eff * one,
            m_eff * one,
            c["youngs_eff"] * one,
            c["restitution_log"] * one,
            c["characteristic_velocity"],
        ).kn
        # a linear spring's half period, whatever the speed
        return float(np.pi * np.sqrt(m_eff / kn[0]))

    def duration_estimate(self, kn1: float, m_eff: float, speed: float) -> float:
        return math.pi * math.sqrt(m_eff / kn1)


MODEL = Hooke()
