"""The contact sub-models by name: the one place where a case's model names are looked up.

Adding a sub-model is a new module in this package with one instance of a
:class:`refmodel.contact.base.NormalModel` or ``TangentialModel`` subclass, and one line
below (or, from outside the package, a call of :func:`register`). Every part of the kit
(stepper, converged mode, advisor, time-step checks, case validator, pipeline, LIGGGHTS
script writer) asks the model it gets from here what it needs and does.

A dialect (refmodel.contact.dialect) names one variant of each of its switches; the
variants are looked up here too, in :data:`SWITCHES` (switch -> value -> variant).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Literal, TypeVar, overload

from refmodel.contact import (
    hertz,
    hertz_lammps,
    history,
    history_attrition,
    hooke,
    kinematics,
    no_history,
)
from refmodel.contact.base import CoulombCap, HistoryUpdate, NormalModel, TangentialModel

NORMAL: dict[str, NormalModel] = {m.name: m for m in (hertz.MODEL, hooke.MODEL)}
TANGENTIAL: dict[str, TangentialModel] = {
    m.name: m for m in (no_history.MODEL, history.MODEL, history_attrition.MODEL)
}

# -- the variants of a dialect's switches (refmodel.contact.dialect), by value -------------

#: slip_arm: the lever of the contact-point velocity (kinematics.SlipArm)
SLIP_ARM = {"contact_point": kinematics.CONTACT_POINT, "radius": kinematics.RADIUS}
#: wall_torque_arm: a wall contact's torque arm, (radius, deltan) -> m
WALL_TORQUE_ARM = {"contact_point": kinematics.lever_arm, "radius": kinematics.full_radius}
#: history_update: how the shear displacement moves (base.HistoryUpdate)
HISTORY_UPDATE = {
    "increment_project": history.increment_project,
    "rotate_increment": history.rotate_increment,
}
#: coulomb_cap: what the Coulomb bound mu |Fn| limits (base.CoulombCap)
COULOMB_CAP = {
    "elastic": CoulombCap(spring=history.elastic_cap, viscous=no_history.viscous_cap),
    "total": CoulombCap(spring=history.total_cap, viscous=no_history.no_history_lammps),
}
#: damping: the normal models' damping and arithmetic, by normal model name. LAMMPS'
#: hooke with ``damping velocity`` is LIGGGHTS' hooke bit for bit where it can express it
#: (one R* and m* a type pair: refmodel.contact.lammps), so its variant is hooke itself.
DAMPING: dict[str, dict[str, NormalModel]] = {
    "liggghts": NORMAL,
    "lammps": {"hertz": hertz_lammps.MODEL, "hooke": hooke.MODEL},
}
#: pair_history: whether a particle pair's tangential history is cleared as soon as it does
#: not touch (LAMMPS, pair_granular.cpp:282-287) or at the next neighbour rebuild (LIGGGHTS)
PAIR_HISTORY = {"rebuild": False, "apart": True}

#: the switches of a dialect (the fields of refmodel.contact.dialect.Dialect)
Switch = Literal[
    "slip_arm", "wall_torque_arm", "history_update", "coulomb_cap", "damping", "pair_history"
]

SWITCHES: dict[Switch, Mapping[str, object]] = {
    "slip_arm": SLIP_ARM,
    "wall_torque_arm": WALL_TORQUE_ARM,
    "history_update": HISTORY_UPDATE,
    "coulomb_cap": COULOMB_CAP,
    "damping": DAMPING,
    "pair_history": PAIR_HISTORY,
}


class UnknownModel(ValueError):
    """A model name that no sub-model has; the message lists the names there are."""


M = TypeVar("M", NormalModel, TangentialModel)


def _lookup(table: dict[str, M], kind: str, name: str) -> M:
    try:
        return table[name]
    except KeyError:
        raise UnknownModel(
            f"no {kind} model '{name}'; the models are {', '.join(map(repr, table))}"
        ) from None


def normal_model(name: str, damping: str = "liggghts") -> NormalModel:
    """The normal model called ``name`` (``contact.normal``), in the variant of the
    dialect switch ``damping`` (the model itself for "liggghts")."""
    models: dict[str, NormalModel] = variant("damping", damping)
    if name not in models:
        _lookup(NORMAL, "normal", name)  # an unknown model: that error first
        raise UnknownModel(f"the damping '{damping}' has no variant of normal model '{name}'")
    return models[name]


def unknown_switch(name: str) -> UnknownModel:
    """The error of a dialect switch ``name`` that :data:`SWITCHES` has not."""
    return UnknownModel(
        f"no dialect switch '{name}'; the switches are {', '.join(map(repr, SWITCHES))}"
    )


# each switch's variants have their own type: a misspelt switch matches no overload
@overload
def variant(switch: Literal["slip_arm"], value: str) -> kinematics.SlipArm: ...
@overload
def variant(switch: Literal["wall_torque_arm"], value: str) -> Callable[[Any, Any], Any]: ...
@overload
def variant(switch: Literal["history_update"], value: str) -> HistoryUpdate: ...
@overload
def variant(switch: Literal["coulomb_cap"], value: str) -> CoulombCap: ...
@overload
def variant(switch: Literal["damping"], value: str) -> dict[str, NormalModel]: ...
@overload
def variant(switch: Literal["pair_history"], value: str) -> bool: ...
def variant(switch: Switch, value: str) -> object:
    """The variant ``value`` of the dialect switch ``switch`` (:data:`SWITCHES`)."""
    table = SWITCHES.get(switch)
    if table is None:
        raise unknown_switch(switch)
    try:
        return table[value]
    except KeyError:
        raise UnknownModel(
            f"no {switch} '{value}'; the values are {', '.join(map(repr, table))}"
        ) from None


def tangential_model(name: str) -> TangentialModel:
    """The tangential model called ``name`` (``contact.tangential``)."""
    return _lookup(TANGENTIAL, "tangential", name)


def register(model: NormalModel | TangentialModel) -> None:
    """Add ``model`` under its name (a model of that name is replaced)."""
    if isinstance(model, NormalModel):
        NORMAL[model.name] = model
    elif isinstance(model, TangentialModel):
        TANGENTIAL[model.name] = model
    else:
        raise TypeError(f"not a contact sub-model: {model!r}")


def unregister(model: NormalModel | TangentialModel) -> None:
    """Remove ``model`` (a test's toy model, say)."""
    table: dict = NORMAL if isinstance(model, NormalModel) else TANGENTIAL
    if table.get(model.name) is model:
        del table[model.name]
