"""Hertz normal force in LAMMPS' dialect: ``pair_style granular`` (and ``fix wall/gran
granular``) ``hertz KN C damping tsuji tangential mindlin KT XGT MU``, as LAMMPS 29 Sep 2021
computes it (src/GRANULAR/pair_granular.cpp:323-428, fix_wall_gran.cpp:1166-1264).

The kit writes KN = 4/3 Y*, KT = 8 G*, XGT = 2 sqrt(G*/Y*) (:func:`coefficients`) and the C
of refmodel.contact.lammps_damping; LAMMPS then computes, with a = sqrt(delta R*):

    knfac = KN a,  Fne = (KN delta) a,  gamma_n = alpha sqrt(m* knfac),  alpha = p(C)
    Fn = Fne + (-gamma_n vn),  kt = KT a,  gamma_t = XGT gamma_n

That is LIGGGHTS' Hertz law (refmodel.contact.hertz) with alpha = sqrt(5) |beta|, in another
order of operations and with alpha from the fit p (equal to sqrt(5)|beta| to 5e-16): the
two agree to a few ulps. The force is signed (no ``limit_damping``), as LIGGGHTS' default.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from refmodel.contact.base import NormalForce
from refmodel.contact.hertz import Hertz
from refmodel.contact.lammps_damping import tsuji_alpha
from refmodel.contact.properties import PropertyTables

Array = NDArray[np.float64]


def coefficients(youngs_eff: float, shear_eff: float) -> tuple[float, float, float]:
    """(KN, KT, XGT) of ``hertz KN ... tangential mindlin KT XGT MU`` for a type pair
    with Y* and G* (Pa): 4/3 Y* (Pa) as LIGGGHTS rounds it, 8 G* (Pa) and 2 sqrt(G*/Y*)."""
    return 4.0 / 3.0 * youngs_eff, 8.0 * shear_eff, 2.0 * math.sqrt(shear_eff / youngs_eff)


def _alphas(beta: Array, wall: bool) -> Array:
    """p(C) per entry of ``beta``, as the pair style (or fix wall/gran) evaluates it: one
    solve per distinct beta (a table has a few; per-contact arrays repeat them)."""
    distinct, inverse = np.unique(np.asarray(beta, dtype=float), return_inverse=True)
    alpha = np.array([tsuji_alpha(float(b), wall) for b in distinct], dtype=float)
    return alpha[inverse].reshape(np.shape(beta))


def hertz_lammps_constants(
    youngs_eff: Array, shear_eff: Array, beta: Array, wall: bool = False
) -> Array:
    """Rows (4, ...) KN, KT, XGT, alpha of type pairs with Y*, G* (Pa) and beta."""
    y, g, b = np.broadcast_arrays(
        np.asarray(youngs_eff, float), np.asarray(shear_eff, float), np.asarray(beta, float)
    )
    with np.errstate(invalid="ignore"):  # nan entries of an ensemble's combined tables
        return np.array(
            [4.0 / 3.0 * y, 8.0 * g, 2.0 * np.sqrt(g / y), _alphas(b, wall)], dtype=float
        )


def hertz_lammps_from(c: Array, deltan: Array, vn: Array, reff: Array, meff: Array) -> NormalForce:
    """The normal force of contacts with the constants ``c`` (rows KN, KT, XGT, alpha), in
    LAMMPS' order of operations (pair_granular.cpp:348-376, 427-428)."""
    a = np.sqrt(deltan * reff)  # dR = delta*Reff; a = sqrt(dR)
    knfac = c[0] * a
    fne = c[0] * deltan * a  # Fne = knfac*delta with knfac = E, then Fne *= a
    gamman = c[3] * np.sqrt(meff * knfac)  # damp_normal_prefactor
    fn = fne + -gamman * vn  # Fntot = Fne + Fdamp, Fdamp = -damp_normal_prefactor*vnnr
    return NormalForce(fn=fn, kn=knfac, kt=c[1] * a, gamman=gamman, gammat=c[2] * gamman)


class HertzLammps(Hertz):
    """``normal hertz`` in the lammps dialect (the damping switch ``lammps``). The wall's
    alpha is fix wall/gran's p(C) (:meth:`wall_constants`)."""

    def constants(self, tables: PropertyTables, ti: Any, tj: Any) -> Array:
        t = tables
        return hertz_lammps_constants(t.youngs_eff[ti, tj], t.shear_eff[ti, tj], t.beta_eff[ti, tj])

    def wall_constants(self, tables: PropertyTables, ti: Any, tj: Any) -> Array:
        t = tables
        return hertz_lammps_constants(
            t.youngs_eff[ti, tj], t.shear_eff[ti, tj], t.beta_eff[ti, tj], wall=True
        )

    def force_from(
        self,
        constants: Array,
        tables: PropertyTables,
        deltan: Array,
        vn: Array,
        reff: Array,
        meff: Array,
    ) -> NormalForce:
        return hertz_lammps_from(constants, deltan, vn, reff, meff)

    def force(
        self, deltan: Array, vn: Array, reff: Array, meff: Array, **c: Array | float
    ) -> NormalForce:
        shape = np.broadcast_shapes(*(np.shape(v) for v in (deltan, vn, reff, meff)))
        y, g, b = (np.broadcast_to(np.asarray(c[k]), shape) for k in self.pair_coefficients)
        return hertz_lammps_from(hertz_lammps_constants(y, g, b), deltan, vn, reff, meff)


MODEL = HertzLammps()
