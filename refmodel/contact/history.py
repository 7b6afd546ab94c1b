"""Tangential ``history``: LIGGGHTS 3.8 ``tangential_model_history.h``.

The shear displacement grows by ``vtr dt`` and is rotated into the current tangent plane
(only on steps that update history, not in the set-up force evaluation); the elastic
force ``-kt shear`` is capped at ``mu |Fn|`` (the shear is rescaled so that
``kt |shear| = mu |Fn|``); while sticking the damping ``-gammat vtr`` is added without
re-checking the cap, so |Ft| may exceed mu |Fn|. The converged mode implements this
model's continuous limit (refmodel.converged).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from .base import NormalForce, TangentialForce, TangentialModel
from .kinematics import Kinematics, dot

Array = NDArray[np.float64]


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
    slip: Array | None = None,
) -> TangentialForce:
    """History (spring-slider) tangential force. ``shear`` (3, C), in m, is updated in
    place; vectors are (3, C). ``slip`` (m/s), if given, is the velocity that moves
    the spring (the synchronised mode's half-step ``vtr``); ``vtr`` is the one the
    damping sees. LIGGGHTS uses ``vtr`` for both.

    The dissipated power is ``(Fs^2 - Ff^2) / (dt kt)`` while sliding and
    ``gammat |vtr|^2`` while sticking, as LIGGGHTS computes it; with ``heating``
    False it is not computed (zeros)."""
    if update_history:
        shear += (vtr if slip is None else slip) * dt
        rsht = dot(shear, en)
        shear -= rsht * en
    vtr_sq = None
    if heating:  # |shear|^2 and |vtr|^2 as one product
        both = np.concatenate((shear, vtr)).reshape(2, 3, -1)
        both *= both
        squares = both[:, 0] + both[:, 1] + both[:, 2]
        shrmag = np.sqrt(squares[0])
        # while sticking: gammat |vtr|^2; the sliding contacts' entries are replaced below
        vtr_sq = squares[1]
        p_diss = gammat * vtr_sq
    else:
        shrmag = np.sqrt(dot(shear, shear))
        p_diss = np.zeros(len(fn))
    ft = -(kt * shear)
    ft_shear = kt * shrmag
    ft_friction = mu * np.abs(fn)
    sliding = ft_shear > ft_friction
    if np.count_nonzero(sliding):
        # ft_friction / ft_shear where sliding (LIGGGHTS takes 0 where |shear| = 0, but
        # a sliding contact has kt |shear| > mu |Fn| >= 0, so |shear| > 0 there), 1 else
        ratio = np.divide(ft_friction, ft_shear, out=np.ones(len(fn)), where=sliding)
        ft *= ratio
        if heating:
            excess = (ft_shear - ft_friction) * (ft_shear + ft_friction)
            np.divide(excess, dt * kt, out=p_diss, where=sliding)
        if update_history:
            np.divide(-ft, kt, out=shear, where=sliding)
    # damping only while sticking; adding 0 * vtr elsewhere leaves those forces exact
    ft -= np.where(sliding, 0.0, gammat) * vtr
    return TangentialForce(ft=ft, p_diss=p_diss, vtr_sq=vtr_sq)


class History(TangentialModel):
    """``tangential history``: a spring-slider with the shear displacement as history."""

    name = "history"
    slots = {"shear": (3, float)}
    # heating_tangential_history is a keyword of the history model itself
    settings = frozenset({"heating_tangential_history"})
    mechanics = "history"
    continuous = True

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
        return history(
            slots["shear"],
            kin.vtr,
            kin.en,
            cn.fn,
            cn.kt,
            cn.gammat,
            mu,
            dt,
            update_history,
            heating=heating,
            slip=slip,
        )


MODEL = History()
