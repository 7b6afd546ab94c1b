"""Hertz normal force: LIGGGHTS 3.8 ``normal_model_hertz.h``.

With S = sqrt(R* deltan):

    kn = 4/3 Y* S,  kt = 8 G* S,  Sn = 2 Y* S
    gamman = -2 sqrt(5/6) beta sqrt(Sn m*),  gammat = -2 sqrt(5/6) beta sqrt(kt m*)
    Fn = kn deltan - gamman vn

The force is signed: with LIGGGHTS' default ``limitForce off`` the damping can make it
attractive at the end of a contact. beta (< 0 for e < 1) comes from the restitution
(refmodel.contact.properties). So kn, kt ~ sqrt(delta) sqrt(R*) and gamman, gammat ~ delta^(1/4)
R*^(1/4) m*^(1/2).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from refmodel import analytic
from refmodel.contact.base import NormalForce, NormalModel, Scaling
from refmodel.contact.properties import PropertyTables

Array = NDArray[np.float64]

SQRT_FIVE_OVER_SIX = 0.91287092917527685576161630466800355658790782499663875


def hertz(
    deltan: Array,
    vn: Array,
    reff: Array,
    meff: Array,
    youngs_eff: Array,
    shear_eff: Array,
    beta: Array,
) -> NormalForce:
    """Hertz normal force with LIGGGHTS' viscoelastic damping: overlap ``deltan`` (m),
    normal velocity ``vn`` (m/s), R* (m), m* (kg), Y* and G* (Pa), beta."""
    shape = np.broadcast_shapes(*(np.shape(v) for v in (deltan, vn, reff, meff)))
    y, g, b = (np.broadcast_to(v, shape) for v in (youngs_eff, shear_eff, beta))
    return hertz_from(hertz_constants(y, g, b), deltan, vn, reff, meff)


def hertz_constants(youngs_eff: Array, shear_eff: Array, beta: Array) -> Array:
    """The factors of S and of sqrt(S m*) that stay constant for a type pair, rows
    (4, ...): 2 Y*, 8 G*, 4/3 Y* (of Sn, kt and kn) and -2 sqrt(5/6) beta (of the
    dampings), each rounded as LIGGGHTS rounds it (its expressions, left to right)."""
    y, g, b = np.broadcast_arrays(youngs_eff, shear_eff, beta)
    return np.array([2.0 * y, 8.0 * g, 4.0 / 3.0 * y, -2.0 * SQRT_FIVE_OVER_SIX * b], dtype=float)


def hertz_from(c: Array, deltan: Array, vn: Array, reff: Array, meff: Array) -> NormalForce:
    """:func:`hertz` with the constants ``c`` of :func:`hertz_constants`: Sn, kt and kn
    as one product, gamman and gammat as another."""
    sqrtval = np.sqrt(reff * deltan)
    k = c[:3] * sqrtval  # Sn, kt (= St), kn
    gamma = c[3] * np.sqrt(k[:2] * meff)  # gamman, gammat
    fn = -gamma[0] * vn + k[2] * deltan
    return NormalForce(fn=fn, kn=k[2], kt=k[1], gamman=gamma[0], gammat=gamma[1])


class Hertz(NormalModel):
    """``normal hertz``."""

    name = "hertz"
    pair_coefficients = ("youngs_eff", "shear_eff", "beta_eff")
    # the tangent stiffness dF/d(delta) = 3/2 kn
    tangent_factor = 1.5
    scaling = Scaling(
        k_overlap=0.5, g_overlap=0.25, k_reff=0.5, k_meff=0.0, g_reff=0.25, g_meff=0.5
    )

    def constants(self, tables: PropertyTables, ti: Any, tj: Any) -> Array:
        t = tables
        return hertz_constants(t.youngs_eff[ti, tj], t.shear_eff[ti, tj], t.beta_eff[ti, tj])

    def force_from(
        self,
        constants: Array,
        tables: PropertyTables,
        deltan: Array,
        vn: Array,
        reff: Array,
        meff: Array,
    ) -> NormalForce:
        return hertz_from(constants, deltan, vn, reff, meff)

    def force(
        self, deltan: Array, vn: Array, reff: Array, meff: Array, **c: Array | float
    ) -> NormalForce:
        return hertz(
            deltan,
            vn,
            reff,
            meff,
            np.asarray(c["youngs_eff"]),
            np.asarray(c["shear_eff"]),
            np.asarray(c["beta_eff"]),
        )

    def scale(self, delta: float) -> tuple[float, float]:
        sq = math.sqrt(delta)
        return sq, math.sqrt(sq)

    def size_scale(self, q_reff: float, q_meff: float) -> tuple[float, float]:
        return math.sqrt(q_reff), math.sqrt(math.sqrt(q_reff) * q_meff)

    def contact_time(self, m_eff: float, r_eff: float, speed: float, **c: float) -> float | None:
        if speed <= 0.0:
            return None  # t_c grows without bound as the speed goes to 0
        return analytic.hertz_contact_time(m_eff, r_eff, c["youngs_eff"], speed)

    def duration_estimate(self, kn1: float, m_eff: float, speed: float) -> float:
        # energy: m v^2 / 2 = 2/5 kn1 delta^(5/2); the duration is about 3 delta_max / v
        if speed > 0.0:
            return 3.0 * (1.25 * m_eff * speed * speed / kn1) ** 0.4 / speed
        return 1e-6


MODEL = Hertz()
