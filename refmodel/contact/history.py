"""Tangential ``history``: LIGGGHTS 3.8 ``tangential_model_history.h``.

The shear displacement grows by ``vtr dt`` and is rotated into the current tangent plane
(only on steps that update history, not in the set-up force evaluation); the elastic
force ``-kt shear`` is capped at ``mu |Fn|`` (the shear is rescaled so that
``kt |shear| = mu |Fn|``); while sticking the damping ``-gammat vtr`` is added without
re-checking the cap, so |Ft| may exceed mu |Fn|. The converged mode implements this
model's continuous limit (refmodel.converged).

A dialect (refmodel.contact.dialect) may replace the history update and the Coulomb cap
with LAMMPS' (:func:`rotate_increment`, :func:`total_cap`); LIGGGHTS' pair of them
(:func:`increment_project`, :func:`elastic_cap`) runs as the one law :func:`history`.
"""

from __future__ import annotations

from collections.abc import Mapping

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

#: LAMMPS' threshold of the frame update: |shear . n| kt > EPSILON mu |Fn| (pair_granular.cpp:53)
EPSILON = 1e-10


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
    ft, ft_shear, ft_friction, sliding = _cap(
        shear, shrmag, vtr, fn, kt, gammat, mu, update_history
    )
    if heating and np.count_nonzero(sliding):
        excess = (ft_shear - ft_friction) * (ft_shear + ft_friction)
        np.divide(excess, dt * kt, out=p_diss, where=sliding)
    return TangentialForce(ft=ft, p_diss=p_diss, vtr_sq=vtr_sq)


def _cap(
    shear: Array,
    shrmag: Array,
    vtr: Array,
    fn: Array,
    kt: Array,
    gammat: Array,
    mu: Array,
    update_history: bool,
) -> tuple[Array, Array, Array, NDArray[np.bool_]]:
    """LIGGGHTS' Coulomb cap given |shear| (m): the tangential force, kt |shear| and
    mu |Fn| (N), and the sliding contacts (kt |shear| > mu |Fn|); see :func:`elastic_cap`."""
    ft = -(kt * shear)
    ft_shear = kt * shrmag
    ft_friction = mu * np.abs(fn)
    sliding = ft_shear > ft_friction
    if np.count_nonzero(sliding):
        # ft_friction / ft_shear where sliding (LIGGGHTS takes 0 where |shear| = 0, but
        # a sliding contact has kt |shear| > mu |Fn| >= 0, so |shear| > 0 there), 1 else
        ratio = np.divide(ft_friction, ft_shear, out=np.ones(len(fn)), where=sliding)
        ft *= ratio
        if update_history:
            np.divide(-ft, kt, out=shear, where=sliding)
    # damping only while sticking; adding 0 * vtr elsewhere leaves those forces exact
    ft -= np.where(sliding, 0.0, gammat) * vtr
    return ft, ft_shear, ft_friction, sliding


def increment_project(
    shear: Array, slip: Array, en: Array, kt: Array, fscrit: Array, dt: float
) -> None:
    """LIGGGHTS' history update (tangential_model_history.h): ``shear += slip dt``, then
    the shear's normal component is removed (its length is not kept)."""
    shear += slip * dt
    shear -= dot(shear, en) * en


def rotate_increment(
    shear: Array, slip: Array, en: Array, kt: Array, fscrit: Array, dt: float
) -> None:
    """LAMMPS' history update (pair_granular.cpp:450-481, fix_wall_gran.cpp:1294-1324):
    where ``|shear . n| kt > 1e-10 mu |Fn|`` the old shear is projected onto the current
    tangent plane and rescaled to its old length (0 if the projection is 0), then
    ``shear += slip dt``."""
    rsht = dot(shear, en)
    frame = np.abs(rsht) * kt > EPSILON * fscrit
    if np.count_nonzero(frame):
        shrmag = np.sqrt(dot(shear, shear))
        projected = shear - rsht * en
        prjmag = np.sqrt(dot(projected, projected))
        scalefac = np.divide(shrmag, prjmag, out=np.zeros(len(kt)), where=prjmag > 0)
        np.copyto(shear, projected * scalefac, where=frame)
    shear += slip * dt


def elastic_cap(
    shear: Array, vtr: Array, fn: Array, kt: Array, gammat: Array, mu: Array, update_history: bool
) -> Array:
    """LIGGGHTS' Coulomb cap (:func:`history` without the heating): the elastic force
    ``-kt shear`` is capped at mu |Fn| (and the shear reset to match it); the damping
    ``-gammat vtr`` is added only while sticking."""
    shrmag = np.sqrt(dot(shear, shear))
    return _cap(shear, shrmag, vtr, fn, kt, gammat, mu, update_history)[0]


def total_cap(
    shear: Array, vtr: Array, fn: Array, kt: Array, gammat: Array, mu: Array, update_history: bool
) -> Array:
    """LAMMPS' Coulomb cap (pair_granular.cpp:495-532, fix_wall_gran.cpp:1339-1375): the
    whole force ``fs = -kt shear - gammat vtr`` is capped, ``|fs| <= Fscrit = mu |Fn|``;
    where it slides the shear is reset to ``-(Fscrit fs/|fs| + gammat vtr) / kt``, so that
    the next step's elastic force carries the cap, and where it slides with a zero shear
    (the set-up evaluation of a contact touching at t = 0) the force is 0.

    LAMMPS resets the shear in the set-up evaluation too; the shear is 0 there (contacts
    start with none), so nothing is reset and ``update_history`` only keeps a gathered
    copy from being written."""
    fscrit = mu * np.abs(fn)
    fs = -kt * shear - gammat * vtr
    fsmag = np.sqrt(dot(fs, fs))
    sliding = fsmag > fscrit
    if not np.count_nonzero(sliding):
        return fs
    shrmag = np.sqrt(dot(shear, shear))
    held = sliding & (shrmag != 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        if update_history:
            reset = (-1.0 / kt) * (fscrit * fs / fsmag + gammat * vtr)
            np.copyto(shear, reset, where=held)
        capped = fs * (fscrit / fsmag)
    return np.where(held, capped, np.where(sliding, 0.0, fs))


class History(TangentialModel):
    """``tangential history``: a spring-slider with the shear displacement as history.
    ``update`` and ``cap``: a dialect's variants (LIGGGHTS' by default, :func:`history`)."""

    name = "history"
    slots = {"shear": (3, float)}
    # heating_tangential_history is a keyword of the history model itself
    settings = frozenset({"heating_tangential_history"})
    mechanics = "history"
    continuous = True

    def __init__(self, update: HistoryUpdate | None = None, cap: CoulombCap | None = None) -> None:
        self.update, self.cap = update, cap

    def dialect_variant(self, update: HistoryUpdate, cap: CoulombCap) -> TangentialModel:
        if update is increment_project and cap.spring is elastic_cap:
            return self
        return type(self)(update, cap)

    @property
    def heats(self) -> bool:
        return self.cap is None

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
        if self.update is not None and self.cap is not None:
            # a dialect's update and cap, the shear updated in place; no dissipated power
            shear = slots["shear"]
            if update_history:
                self.update(shear, slip, kin.en, cn.kt, mu * np.abs(cn.fn), dt)
            ft = self.cap.spring(shear, kin.vtr, cn.fn, cn.kt, cn.gammat, mu, update_history)
            return TangentialForce(ft=ft, p_diss=np.zeros(len(cn.fn)))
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
