"""The contact sub-models by name: the one place where a case's model names are looked up.

Adding a sub-model is a new module in this package with one instance of a
:class:`refmodel.contact.base.NormalModel` or ``TangentialModel`` subclass, and one line
below (or, from outside the package, a call of :func:`register`). Every part of the kit
(stepper, converged mode, advisor, time-step checks, case validator, pipeline, LIGGGHTS
script writer) asks the model it gets from here what it needs and does.
"""

from __future__ import annotations

from typing import TypeVar

from . import hertz, history, history_attrition, hooke, no_history
from .base import NormalModel, TangentialModel

NORMAL: dict[str, NormalModel] = {m.name: m for m in (hertz.MODEL, hooke.MODEL)}
TANGENTIAL: dict[str, TangentialModel] = {
    m.name: m for m in (no_history.MODEL, history.MODEL, history_attrition.MODEL)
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


def normal_model(name: str) -> NormalModel:
    """The normal model called ``name`` (``contact.normal``)."""
    return _lookup(NORMAL, "normal", name)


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
