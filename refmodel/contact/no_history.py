"""Tangential ``no_history``: LIGGGHTS 3.8 ``tangential_model_no_history.h``.

``Ft = -gamma vtr`` with gamma = gammat of the normal model, or ``mu |Fn| / |vtr|`` where
that is smaller (Coulomb friction caps the viscous force). It keeps no history. LAMMPS'
``linear_nohistory`` is the same law in another arithmetic (:func:`no_history_lammps`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import NDArray

from refmodel.contact.base import (
    CoulombCap,
    HistoryUpdate,
    NormalForce,
    TangentialForce,
    TangentialModel,
)
from refmodel.contact.kinematics import Kinematics, dot

Array = NDArray[np.float64]


def no_history(vtr: Array, fn: Array, gammat: Array, mu: Array) -> TangentialForce:
    """Viscous tangential force capped by Coulomb friction: ``vtr`` (3, C) m/s, ``fn`` N,
    ``gammat`` N s/m, ``mu``."""
    vrel = np.sqrt(dot(vtr, vtr))
    ft_friction = mu * np.abs(fn)
    capped = ft_friction < gammat * vrel
    with np.errstate(divide="ignore", invalid="ignore"):
        gamma = np.where(capped, ft_friction / vrel, gammat)
    return TangentialForce(ft=-gamma * vtr, p_diss=np.zeros(len(fn)))


def viscous_cap(vtr: Array, fn: Array, gammat: Array, mu: Array) -> Array:
    """:func:`no_history`'s force (3, C) N, as a dialect's Coulomb cap of a dashpot."""
    return no_history(vtr, fn, gammat, mu).ft


def no_history_lammps(vtr: Array, fn: Array, gammat: Array, mu: Array) -> Array:
    """LAMMPS' ``linear_nohistory`` (pair_granular.cpp:533-540): ``Ft = MIN(Fscrit,
    gammat |vtr|) / |vtr|`` (0 where vtr = 0), the force -Ft vtr (3, C) N."""
    vrel = np.sqrt(dot(vtr, vtr))
    fs = gammat * vrel
    fscrit = mu * np.abs(fn)
    with np.errstate(divide="ignore", invalid="ignore"):
        ft = np.where(vrel != 0.0, np.where(fscrit < fs, fscrit, fs) / vrel, 0.0)
    return -ft * vtr


class NoHistory(TangentialModel):
    """``tangential no_history``."""

    name = "no_history"
    mechanics = "no_history"

    def __init__(self, viscous: Callable[[Array, Array, Array, Array], Array] | None = None):
        self.viscous = viscous  # a dialect's cap of the dashpot; None: no_history itself

    def dialect_variant(self, update: HistoryUpdate, cap: CoulombCap) -> TangentialModel:
        return self if cap.viscous is viscous_cap else type(self)(cap.viscous)

    def force(
        self,
        kin: Kinematics,
        cn: NormalForce,
        slots: Mapping[str, Array],
        mu: Array,
        dt: float,
        update_history: bool,
        heating: bool,
        slip: Array,
    ) -> TangentialForce:
        if self.viscous is not None:
            ft = self.viscous(kin.vtr, cn.fn, cn.gammat, mu)
            return TangentialForce(ft=ft, p_diss=np.zeros(len(cn.fn)))
        return no_history(kin.vtr, cn.fn, cn.gammat, mu)


MODEL = NoHistory()
