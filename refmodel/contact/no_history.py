"""Tangential ``no_history``: LIGGGHTS 3.8 ``tangential_model_no_history.h``.

``Ft = -gamma vtr`` with gamma = gammat of the normal model, or ``mu |Fn| / |vtr|`` where
that is smaller (Coulomb friction caps the viscous force). It keeps no history.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from .base import NormalForce, TangentialForce, TangentialModel
from .kinematics import Kinematics, dot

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


class NoHistory(TangentialModel):
    """``tangential no_history``."""

    name = "no_history"
    mechanics = "no_history"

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
        return no_history(kin.vtr, cn.fn, cn.gammat, mu)


MODEL = NoHistory()
