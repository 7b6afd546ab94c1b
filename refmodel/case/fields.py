"""The field types of the case format, its strict base model and its bounds.

Numbers are strict (a quoted "0.01" or a boolean is refused rather than converted) and
finite; units are SI throughout: m, s, kg, Pa, N."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, get_args

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
)

OnOff = Literal["on", "off"]


Vector3 = tuple[float, float, float]


#: Effects a scene may ask for in ``simulation.effects``.
Effect = Literal[
    "erosion",
    "abrasion",
    "attrition_limit",
    "coating",
    "species",
    "heating",
    "mass_change",
    "size_change",
]


EFFECTS: tuple[str, ...] = get_args(Effect)


#: A bound on the initial overlap of two bodies, as a fraction of the smaller radius.
MAX_INITIAL_OVERLAP = 0.05


#: Poisson's ratio of an isotropic elastic solid: -1 < nu <= 0.5 (a positive shear and
#: bulk modulus); Y* and G* need only |nu| < 1. The bounds here are the model's; an
#: engine's own (LIGGGHTS': harness/engines/liggghts/limits.py) are that engine's.
POISSON_RANGE = (-1.0, 0.5)


#: A guard against cases that would run for ever.
MAX_STEPS = 100_000_000


NAME_PATTERN = r"^[a-z0-9_]+$"


SPECIES_PATTERN = r"^[A-Za-z][A-Za-z0-9_]{0,63}$"


def sphere_mass(diameter: float, density: float) -> float:
    """kg; LIGGGHTS' expression (atom_vec_sphere, ``set density``), so that masses agree
    to the last bit."""
    radius = 0.5 * diameter
    return 4.0 * math.pi / 3.0 * radius * radius * radius * density


def finite_number(value: Any) -> Any:
    # runs before the range checks, so that NaN and inf get their own message
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError("must be a finite number")
    return value


# strict: a quoted "0.01" or a boolean is refused rather than converted
Finite = Annotated[float, Field(strict=True), BeforeValidator(finite_number)]


NonNegative = Annotated[float, Field(strict=True, ge=0.0), BeforeValidator(finite_number)]


Positive = Annotated[float, Field(strict=True, gt=0.0), BeforeValidator(finite_number)]


Fraction = Annotated[float, Field(strict=True, ge=0.0, le=1.0), BeforeValidator(finite_number)]


Count = Annotated[int, Field(strict=True, ge=1)]


FiniteVector = tuple[Finite, Finite, Finite]


class StrictModel(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True, frozen=True)
