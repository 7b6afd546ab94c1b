"""An axis's values as given: a list, or a generator (``linspace``, ``logspace``, and
the seeded random samples ``uniform`` and ``loguniform``) with start, stop and count;
the command line's syntax for them. Units: those of the field the axis varies."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: the ways values are given; the random ones draw from the sweep's seed
GENERATORS = ("values", "linspace", "logspace", "uniform", "loguniform")
RANDOM_GENERATORS = ("uniform", "loguniform")
#: generators whose values are spread geometrically (plotted on a log scale)
LOG_GENERATORS = ("logspace", "loguniform")


@dataclass(frozen=True)
class Values:
    """How an axis's values are given: ``kind`` one of :data:`GENERATORS`; for
    ``values`` the numbers themselves, for a generator (start, stop, count)."""

    kind: str
    numbers: tuple[float, ...]

    @property
    def random(self) -> bool:
        return self.kind in RANDOM_GENERATORS

    @property
    def log(self) -> bool:
        return self.kind in LOG_GENERATORS

    def check(self) -> None:
        """ValueError naming what is wrong with the numbers (no axis named: the caller
        puts it in front)."""
        if self.kind not in GENERATORS:
            raise ValueError(f"unknown generator '{self.kind}'; known: {', '.join(GENERATORS)}")
        if not all(math.isfinite(x) for x in self.numbers):
            raise ValueError("every number must be finite")
        if self.kind == "values":
            if not self.numbers:
                raise ValueError("give at least one value")
            return
        if len(self.numbers) != 3:
            raise ValueError(f"{self.kind} takes start, stop and count, e.g. {self.kind}:1:10:5")
        a, b, n = self.numbers
        if n != int(n) or n < 1:
            raise ValueError(f"the count must be a whole number >= 1, not {n:g}")
        if self.log and not (a > 0 and b > 0):
            raise ValueError(f"{self.kind} needs start and stop > 0, not {a:g} and {b:g}")
        if self.random and not a <= b:
            raise ValueError(f"{self.kind} needs start <= stop, not {a:g} > {b:g}")

    @property
    def count(self) -> int:
        return len(self.numbers) if self.kind == "values" else int(self.numbers[2])

    def generate(self, rng: np.random.Generator | None) -> Array:
        """The values; a random kind draws ``count`` numbers from ``rng``."""
        if self.kind == "values":
            return np.array(self.numbers, dtype=np.float64)
        a, b, n = self.numbers[0], self.numbers[1], int(self.numbers[2])
        if self.kind == "linspace":
            return np.linspace(a, b, n)
        if self.kind == "logspace":
            return np.geomspace(a, b, n)
        assert rng is not None, "a random axis needs the sweep's generator"
        if self.kind == "uniform":
            return rng.uniform(a, b, n)
        return np.exp(rng.uniform(math.log(a), math.log(b), n))

    def spec(self) -> list[float] | list[float | int]:
        """As written in a sweep file's ``[[vary]]`` table (and in sweep.json)."""
        if self.kind == "values":
            return list(self.numbers)
        return [self.numbers[0], self.numbers[1], int(self.numbers[2])]


def parse_values(text: str) -> Values:
    """The command line's value syntax: ``1,2,5`` (a list, one number too),
    ``linspace:A:B:N``, ``logspace:A:B:N``, ``uniform:A:B:N``, ``loguniform:A:B:N``."""
    kind, sep, rest = text.partition(":")
    if sep:
        parts = rest.split(":")
    else:
        kind, parts = "values", text.split(",")
    try:
        numbers = tuple(float(p) for p in parts)
    except ValueError:
        raise ValueError(
            f"'{text}' is not a list of numbers (1,2,5) nor GENERATOR:START:STOP:COUNT "
            f"with a generator of {', '.join(GENERATORS[1:])}"
        ) from None
    values = Values(kind, numbers)
    values.check()
    return values
