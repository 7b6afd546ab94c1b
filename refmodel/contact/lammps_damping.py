"""LAMMPS' ``damping tsuji``: the coefficient C the kit writes, and the prefactor alpha
LAMMPS makes of it. Shared by the lammps dialect (refmodel.contact.hertz_lammps) and the
LAMMPS input writer, so that both use the same C and the same alpha, bit for bit.

LAMMPS 29 Sep 2021 (Debian 20220106) damps a Hertz contact with gamma_n = alpha sqrt(m* kn),
kn = KN sqrt(R* delta), where ``damping tsuji C`` gives alpha by a polynomial fit:

    p(C) = 1.2728 - 4.2783 C + 11.087 C^2 - 22.348 C^3 + 27.467 C^4 - 18.022 C^5 + 4.8218 C^6

evaluated in two ways: ``pair_style granular`` with ``square``, ``cube`` and ``powint``
(src/GRANULAR/pair_granular.cpp:990, math_special.h), ``fix wall/gran granular`` with
``pow`` (src/GRANULAR/fix_wall_gran.cpp:537). About a third of the C give alphas an ulp or
more apart, so the two are kept apart here. LIGGGHTS' gamma_n is LAMMPS' with alpha =
sqrt(5) |beta|, beta = ln e / sqrt(ln^2 e + pi^2) (refmodel.contact.properties), so the kit writes
the C with p(C) = sqrt(5) |beta| (not e itself: e = 0.5 needs C = 0.3667), solved with the
pair style's p for ``pair_coeff`` and with the wall's for ``fix wall/gran`` (``wall``).

p falls from +inf (C -> -inf) through p(0) = 1.2728 and p(1) = 0.0003 to 0 at C = 1.00065
and is monotonic there (its first minimum is at C = 1.1186): every e in (0, 1) has one C,
negative for e < 0.1136 (sqrt(5) |beta| > 1.2728; LAMMPS does not range-check C) and above
1 for e > 0.99959. For e = 1 (beta = 0) no C gives alpha = 0 exactly: the kit writes
``damping velocity`` with coefficient 0 (gamma_n = 0 * 1).

fix wall/gran converts C in ``init()``, which LAMMPS calls at every ``run`` command with
``pre yes`` (the default): a script with two such runs damps its walls with p(p(C)).
One ``run`` (or later runs with ``pre no``) keeps p(C).
"""

from __future__ import annotations

import math
from functools import lru_cache

#: the coefficients of p, constant term first, as LAMMPS writes them
_P = (1.2728, -4.2783, 11.087, -22.348, 27.467, -18.022, 4.8218)
SQRT_FIVE = math.sqrt(5.0)
#: p decreases on (-inf, 1.1186]; its root is near 1.00065, and p(1.1) < 0
_C_MAX = 1.1


def _powint(x: float, n: int) -> float:
    """LAMMPS' ``MathSpecial::powint`` (math_special.h) for n > 0: binary powering."""
    if x == 0.0:
        return 0.0
    yy, ww = 1.0, x
    while n:
        if n & 1:
            yy *= ww
        n >>= 1
        ww *= ww
    return yy


def tsuji_alpha_pair(c: float) -> float:
    """alpha = p(C) as ``pair_style granular`` computes it (pair_granular.cpp:990-991):
    ``1.2728-4.2783*cor+11.087*square(cor)-22.348*cube(cor)+27.467*powint(cor,4)-
    18.022*powint(cor,5)+4.8218*powint(cor,6)``, summed left to right."""
    a0, a1, a2, a3, a4, a5, a6 = _P
    return (
        a0
        + a1 * c
        + a2 * (c * c)
        + a3 * (c * c * c)
        + a4 * _powint(c, 4)
        + a5 * _powint(c, 5)
        + a6 * _powint(c, 6)
    )


def tsuji_alpha_wall(c: float) -> float:
    """alpha = p(C) as ``fix wall/gran granular`` computes it (fix_wall_gran.cpp:537-539),
    with the C library's ``pow`` (Python's math.pow is the same function)."""
    a0, a1, a2, a3, a4, a5, a6 = _P
    pw = math.pow
    return (
        a0 + a1 * c + a2 * pw(c, 2) + a3 * pw(c, 3) + a4 * pw(c, 4) + a5 * pw(c, 5) + a6 * pw(c, 6)
    )


def tsuji_target(beta: float) -> float:
    """The alpha that makes LAMMPS' tsuji damping LIGGGHTS' viscoelastic one: sqrt(5)|beta|."""
    return SQRT_FIVE * abs(beta)


@lru_cache(maxsize=4096)
def tsuji_coefficient(beta: float, wall: bool = False) -> float:
    """The C of ``damping tsuji C`` for LIGGGHTS' damping ratio ``beta`` (-1 < beta < 0,
    ``PropertyTables.beta_eff``): the double whose :func:`tsuji_alpha_pair` (with
    ``wall``, :func:`tsuji_alpha_wall`) is nearest to sqrt(5) |beta|. Bisection on p,
    which decreases on the bracket, to adjacent doubles, then the best of the 64 doubles
    either side (rounding makes p, in floating point, not quite monotonic from one double
    to the next). ValueError for beta = 0 (e = 1:
    write ``damping velocity`` with 0, :func:`damping_keyword`) or a beta out of range."""
    if not -1.0 < beta < 0.0:
        raise ValueError(
            f"beta must be in (-1, 0) for damping tsuji (0 < e < 1), not {beta!r}"
            + ("; e = 1 is damping velocity 0" if beta == 0.0 else "")
        )
    p = tsuji_alpha_wall if wall else tsuji_alpha_pair
    target = tsuji_target(beta)
    hi = _C_MAX  # p(hi) < 0 < target
    lo = 0.0
    while p(lo) <= target:  # p -> +inf as C -> -inf
        lo = 2.0 * lo - 1.0
    while True:
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if p(mid) > target:
            lo = mid
        else:
            hi = mid
    best, err = lo, abs(p(lo) - target)
    for toward in (-math.inf, math.inf):
        c = lo
        for _ in range(64):
            c = math.nextafter(c, toward)
            e = abs(p(c) - target)
            if e < err:
                best, err = c, e
    return best


def damping_keyword(beta: float, wall: bool = False) -> tuple[str, float]:
    """The LAMMPS damping model and its coefficient for ``beta``, for ``pair_coeff`` (or,
    ``wall``, for ``fix wall/gran``): ("tsuji", C) for beta < 0, ("velocity", 0.0) for
    beta = 0 (e = 1)."""
    if beta == 0.0:
        return "velocity", 0.0
    return "tsuji", tsuji_coefficient(beta, wall)


def tsuji_alpha(beta: float, wall: bool = False) -> float:
    """The alpha LAMMPS damps with when given :func:`damping_keyword` (``beta``, ``wall``):
    p(C) as the pair style (or, ``wall``, as fix wall/gran) evaluates it, 0 for e = 1 (nan
    for a nan beta: the cross-set entries of an ensemble's tables, never used)."""
    if math.isnan(beta):
        return math.nan
    if beta == 0.0:  # damping velocity 0: gamma_n = 0 * 1
        return 0.0
    c = tsuji_coefficient(beta, wall)
    return tsuji_alpha_wall(c) if wall else tsuji_alpha_pair(c)
