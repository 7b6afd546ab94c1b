"""What every contact sub-model provides: the contract of a normal and of a tangential
model, and the per-contact results they return.

A sub-model is one module of this package (``hertz.py``, ``history.py`` ...) holding one
instance of a subclass of :class:`NormalModel` or :class:`TangentialModel`; the registry
(:mod:`refmodel.contact.registry`) maps the case's names to them. Nothing outside the
registry compares model names: code asks the model what it needs and what it does.

Arrays are per contact, vectors component-major (3, C) (see
:mod:`refmodel.contact.kinematics`). Units SI.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from refmodel.contact.kinematics import Kinematics
from refmodel.contact.properties import PropertyTables

Array = NDArray[np.float64]


@dataclass
class NormalForce:
    """Per-contact normal force (N, signed, positive = repulsive), the stiffnesses kn, kt
    (N/m) and damping coefficients gamman, gammat (N s/m) the tangential model uses."""

    fn: Array
    kn: Array
    kt: Array
    gamman: Array
    gammat: Array


@dataclass
class TangentialForce:
    """Per-contact tangential force on particle i (N), and the power LIGGGHTS' history
    model reports as dissipated (W, the ``P_diss`` of ``heating_tangential_history``)."""

    ft: Array
    p_diss: Array
    #: |vtr|^2 per contact where the law computed it (else None), for the wear
    vtr_sq: Array | None = None


@dataclass(frozen=True)
class Scaling:
    """How a normal law's coefficients scale, for the converged mode (which takes them at
    unit overlap, at the contact start's R* and m*, and scales them as the contact goes):
    kn, kt ~ delta^k_overlap R*^k_reff m*^k_meff and gamman, gammat ~ delta^g_overlap
    R*^g_reff m*^g_meff."""

    k_overlap: float
    g_overlap: float
    k_reff: float
    k_meff: float
    g_reff: float
    g_meff: float


class NormalModel(ABC):
    """A normal contact law. The contract, for implementers:

    1. ``name``: the keyword of ``contact.normal`` in a case and in LIGGGHTS.
    2. ``pair_coefficients``: the per-type-pair tables of
       :class:`refmodel.contact.properties.PropertyTables` the law takes, by attribute name;
       :meth:`coefficients` gathers them (per contact, for the stepper) and they reach
       :meth:`force` by name.
    3. ``global_coefficients``: the fields of ``[globals]`` (attribute names of
       :class:`refmodel.case.tables.Globals`) the law needs; the case validator requires them.
       They reach :meth:`force` as floats, by name.
    4. :meth:`force`: the vectorised law, in LIGGGHTS' arithmetic (bit for bit).
    5. ``tangent_factor``: dF/d(delta) of the elastic part over kn (the time-step checks).
    6. ``scaling`` and :meth:`scale`: the exponents of the coefficients in the overlap,
       R* and m*, and the factors delta^a, delta^b on Python floats (converged mode).
    7. :meth:`contact_time`: the elastic contact time at an approach speed (advisor), and
       :meth:`duration_estimate`, a rough one from the unit-overlap stiffness (the
       converged mode's step control).
    """

    name: ClassVar[str]
    pair_coefficients: ClassVar[tuple[str, ...]]
    global_coefficients: ClassVar[tuple[str, ...]] = ()
    tangent_factor: ClassVar[float]
    scaling: ClassVar[Scaling]

    def coefficients(self, tables: PropertyTables, ti: Any, tj: Any) -> dict[str, Any]:
        """Items 2 and 3 for type (index) ``ti`` with ``tj``, by name: the pair tables at
        ``[ti, tj]`` (arrays of 0-based types, or ints) and the global scalars."""
        out = {name: getattr(tables, name)[ti, tj] for name in self.pair_coefficients}
        out.update({name: getattr(tables, name) for name in self.global_coefficients})
        return out

    def constants(self, tables: PropertyTables, ti: Any, tj: Any) -> Array:
        """The per-contact constants of contacts of types ``ti`` with ``tj`` (arrays of
        0-based types), rows (K, C): the stepper gathers them once per set of candidate
        contacts and hands them to :meth:`force_from`. By default the pair tables of item
        2, in their order; a law may store products of them that stay constant."""
        return tables.pair_rows(self.pair_coefficients, ti, tj)

    def wall_constants(self, tables: PropertyTables, ti: Any, tj: Any) -> Array:
        """:meth:`constants` of particle-wall contacts (particle type ``ti``, wall type
        ``tj``): the same rows, unless a law computes a wall's otherwise (LAMMPS'
        fix wall/gran evaluates its damping fit with ``pow``: hertz_lammps)."""
        return self.constants(tables, ti, tj)

    def force_from(
        self,
        constants: Array,
        tables: PropertyTables,
        deltan: Array,
        vn: Array,
        reff: Array,
        meff: Array,
    ) -> NormalForce:
        """:meth:`force` with the pair coefficients given as :meth:`constants` (rows of
        the contacts'), the global ones read from ``tables``."""
        out: dict[str, Any] = dict(zip(self.pair_coefficients, constants, strict=True))
        out.update({name: getattr(tables, name) for name in self.global_coefficients})
        return self.force(deltan, vn, reff, meff, **out)

    @abstractmethod
    def force(
        self, deltan: Array, vn: Array, reff: Array, meff: Array, **coefficients: Array | float
    ) -> NormalForce:
        """The normal force of contacts with overlap ``deltan`` (m), normal relative
        velocity ``vn`` (m/s, negative approaching), R* (m) and m* (kg), and their
        coefficients (items 2 and 3)."""

    @abstractmethod
    def scale(self, delta: float) -> tuple[float, float]:
        """(delta^k_overlap, delta^g_overlap) for an overlap delta >= 0 (m), as floats."""

    @abstractmethod
    def size_scale(self, q_reff: float, q_meff: float) -> tuple[float, float]:
        """(k, gamma) factors when R* and m* change by the ratios q_reff, q_meff."""

    @abstractmethod
    def contact_time(
        self, m_eff: float, r_eff: float, speed: float, **coefficients: float
    ) -> float | None:
        """Elastic contact time (s) of effective mass ``m_eff`` (kg) and radius ``r_eff``
        (m) at approach ``speed`` (m/s), with the coefficients of item 2 and 3 as floats;
        None if it has none (nothing approaches)."""

    @abstractmethod
    def duration_estimate(self, kn1: float, m_eff: float, speed: float) -> float:
        """A rough elastic duration (s) for choosing integration steps."""


#: (width or None for a scalar, dtype) of a contact's history slot
Slot = tuple[int | None, type]

#: A dialect's history update (switch ``history_update``, refmodel.contact.dialect):
#: ``update(shear, slip, en, kt, fscrit, dt)`` moves the shear displacement (3, C) m in
#: place by the slip velocity (3, C) m/s over dt (s), with the unit normals (3, C), the
#: tangential stiffness (N/m) and the Coulomb bound mu |Fn| (N) per contact.
HistoryUpdate = Callable[[Array, Array, Array, Array, Array, float], None]


@dataclass(frozen=True)
class CoulombCap:
    """A dialect's Coulomb cap (switch ``coulomb_cap``): ``spring(shear, vtr, fn, kt,
    gammat, mu, update_history)`` the capped force (3, C) N of a spring-slider, resetting
    the shear (3, C) m in place where it slides when ``update_history``;
    ``viscous(vtr, fn, gammat, mu)`` the capped force of a dashpot (no_history)."""

    spring: Callable[[Array, Array, Array, Array, Array, Array, bool], Array]
    viscous: Callable[[Array, Array, Array, Array], Array]


class TangentialModel(ABC):
    """A tangential contact law. The contract, for implementers:

    1. ``name``: the keyword of ``contact.tangential`` in a case and in LIGGGHTS.
    2. ``slots``: the per-contact history it keeps (slot name -> (width, dtype)); the
       stepper allocates the slots, carries them across neighbour rebuilds and passes them
       to :meth:`force` by name.
    3. ``pair_properties``: the fields of ``[interactions."I-J"]`` it requires of every
       type pair (attribute names of :class:`refmodel.case.tables.Interaction`).
    4. ``wears``: whether the wear stages (erosion, abrasion and what follows them) can
       run with it (``history/attrition``).
    5. ``settings``: the ``contact.settings`` it accepts (attribute names of
       :class:`refmodel.case.tables.ContactSettings`); any other setting must keep its default.
    6. ``mechanics``: the name of the model with the same forces and no wear, the one a
       code without wear runs for the mechanics-only cross-check.
    7. ``continuous``: whether the converged mode implements its continuous limit.
    8. :meth:`force`: the vectorised law, in LIGGGHTS' arithmetic; it updates its
       slots in place when ``update_history``.
    9. :meth:`dialect_variant`: the model with a dialect's history update and Coulomb
       cap (refmodel.contact.dialect); by default the model itself, unchanged.
    """

    name: ClassVar[str]
    slots: ClassVar[Mapping[str, Slot]] = {}
    pair_properties: ClassVar[tuple[str, ...]] = ()
    wears: ClassVar[bool] = False
    settings: ClassVar[frozenset[str]] = frozenset()
    mechanics: ClassVar[str]
    continuous: ClassVar[bool] = False

    @abstractmethod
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
        """The tangential force of contacts ``kin``: ``cn`` their normal force, ``mu``
        the friction coefficient, ``dt`` the step (s); ``heating``: compute the
        dissipated power (else zeros); ``slip`` (3, C) m/s: the velocity that moves a
        spring (``kin.vtr`` but in the synchronised mode)."""

    def dialect_variant(self, update: HistoryUpdate, cap: CoulombCap) -> TangentialModel:
        """This law with the history update ``update`` and the Coulomb cap ``cap`` of a
        dialect (item 9). A variant keeps the name, slots, properties and settings; it
        computes no dissipated power unless it is the model itself (``heats``)."""
        return self

    @property
    def heats(self) -> bool:
        """Whether :meth:`force` computes the dissipated power (``heating``): LIGGGHTS'
        formula, so the model itself, not a dialect's variant of it."""
        return True
