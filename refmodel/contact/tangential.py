"""Tangential contact forces: LIGGGHTS 3.8 ``tangential_model_history.h`` and
``tangential_model_no_history.h``.

history: the shear displacement grows by ``vtr dt`` and is rotated into the
current tangent plane (only on steps that update history, not in the set-up force
evaluation); the elastic force ``-kt shear`` is capped at ``mu |Fn|`` (the shear is
rescaled so that ``kt |shear| = mu |Fn|``); while sticking the damping
``-gammat vtr`` is added without re-checking the cap, so |Ft| may exceed mu |Fn|.

no_history: ``Ft = -gamma vtr`` with gamma = gammat, or mu |Fn| / |vtr| where that
is smaller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass
class TangentialForce:
    """Per-contact tangential force on particle i (N), and the power LIGGGHTS' history
    model reports as dissipated (W, the ``P_diss`` of ``heating_tangential_history``)."""

    ft: Array
    p_diss: Array


def history(
    shear: Array,
    vtr: Array,
    en: Array,
    fn: Array,
    kt: Array,
    gammat: Array,
    mu: Array,
    dt: float,
    update_history: bool,
    heating: bool = True,
) -> TangentialForce:
    """History (spring-slider) tangential force. ``shear`` (C, 3), in m, is updated in place.

    The dissipated power is ``(Fs^2 - Ff^2) / (dt kt)`` while sliding and
    ``gammat |vtr|^2`` while sticking, as LIGGGHTS computes it; with ``heating``
    False it is not computed (zeros)."""
    if update_history:
        shear += vtr * dt
        rsht = np.einsum("ij,ij->i", shear, en)
        shear -= rsht[:, None] * en
    shrmag = np.sqrt(np.einsum("ij,ij->i", shear, shear))
    ft = -(kt[:, None] * shear)
    ft_shear = kt * shrmag
    ft_friction = mu * np.abs(fn)
    sliding = ft_shear > ft_friction
    p_diss = np.zeros(len(fn))
    if np.any(sliding):
        s = sliding
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(shrmag[s] != 0.0, ft_friction[s] / ft_shear[s], 0.0)
        ft[s] *= ratio[:, None]
        p_diss[s] = (ft_shear[s] - ft_friction[s]) * (ft_shear[s] + ft_friction[s]) / (dt * kt[s])
        if update_history:
            shear[s] = -ft[s] / kt[s][:, None]
    stick = ~sliding
    ft[stick] -= gammat[stick][:, None] * vtr[stick]
    if heating:
        p_diss[stick] = gammat[stick] * np.einsum("ij,ij->i", vtr[stick], vtr[stick])
    return TangentialForce(ft=ft, p_diss=p_diss)


def no_history(vtr: Array, fn: Array, gammat: Array, mu: Array) -> TangentialForce:
    """Viscous tangential force capped by Coulomb friction."""
    vrel = np.sqrt(np.einsum("ij,ij->i", vtr, vtr))
    ft_friction = mu * np.abs(fn)
    capped = ft_friction < gammat * vrel
    with np.errstate(divide="ignore", invalid="ignore"):
        gamma = np.where(capped, ft_friction / vrel, gammat)
    return TangentialForce(ft=-gamma[:, None] * vtr, p_diss=np.zeros(len(fn)))
