"""LAMMPS' tsuji damping coefficient, solved from the restitution.

``damping tsuji`` takes an argument C and damps with alpha = p(C) sqrt(m* kn') (kn' the
Hertz tangent stiffness factor KN sqrt(R* delta)), p the polynomial fit of Tsuji et al.
(1992). LIGGGHTS' Hertz damping equals it when alpha = sqrt(5) |beta|, beta = ln e /
sqrt(ln^2 e + pi^2) (docs/harness.md, "LAMMPS"), so C is the root of p(C) = sqrt(5)
|beta|. pair_granular.cpp (``coeff``) and fix_wall_gran.cpp (``init``) evaluate p in two
ways (``square``/``cube``/``powint`` against ``pow``); each gets the C that its own
evaluation turns into the closest double to the target.

TODO(dialect): the ``dialect`` branch adds this pair of functions to refmodel (C from the
restitution, and p(C) as LAMMPS evaluates it); once it has landed, use those and delete
this module.
"""

from __future__ import annotations

import math
from collections.abc import Callable

#: the fit's coefficients, constant term first (pair_granular.cpp, PairGranular::coeff)
TSUJI_FIT = (1.2728, -4.2783, 11.087, -22.348, 27.467, -18.022, 4.8218)
#: p falls monotonically from +inf to its one real minimum, at C = 1.1186 (p = -0.031);
#: the roots wanted lie below it (C > 1 only for e within about 4e-4 of 1)
ROOT_BRACKET = (-2.0, 1.1185914)


def _powint(x: float, n: int) -> float:
    """math_special.h ``powint``: x^n by repeated squaring, for n >= 1."""
    if x == 0.0:
        return 0.0
    y, w = 1.0, x
    while n:
        if n & 1:
            y *= w
        n >>= 1
        w *= w
    return y


def tsuji_pair(c: float) -> float:
    """p(C) as pair_granular.cpp evaluates it (``square``, ``cube``, ``powint``)."""
    a = TSUJI_FIT
    return (
        a[0]
        + a[1] * c
        + a[2] * (c * c)
        + a[3] * (c * c * c)
        + a[4] * _powint(c, 4)
        + a[5] * _powint(c, 5)
        + a[6] * _powint(c, 6)
    )


def tsuji_wall(c: float) -> float:
    """p(C) as fix_wall_gran.cpp evaluates it (``pow``)."""
    a = TSUJI_FIT
    return (
        a[0]
        + a[1] * c
        + a[2] * math.pow(c, 2)
        + a[3] * math.pow(c, 3)
        + a[4] * math.pow(c, 4)
        + a[5] * math.pow(c, 5)
        + a[6] * math.pow(c, 6)
    )


def tsuji_argument(alpha: float, fit: Callable[[float], float] = tsuji_pair) -> float:
    """The C whose ``fit(C)`` is closest to ``alpha`` (>= 0): bisection over the doubles
    of ROOT_BRACKET, where p falls monotonically, then the nearest of the last two."""
    lo, hi = ROOT_BRACKET
    if not fit(hi) <= alpha <= fit(lo):
        raise ValueError(f"no tsuji argument gives damping {alpha!r}")
    while True:
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if fit(mid) > alpha:
            lo = mid
        else:
            hi = mid
    return min((lo, hi), key=lambda c: abs(fit(c) - alpha))


def lammps_alpha(beta: float) -> float:
    """The alpha = sqrt(5) |beta| at which LAMMPS' tsuji damping is LIGGGHTS' (beta <= 0)."""
    return math.sqrt(5.0) * abs(beta)
