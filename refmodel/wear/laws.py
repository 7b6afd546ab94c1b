"""The wear laws of ``tangential history/attrition`` and the limits on them.

All quantities are volume fractions of a particle's initial volume (dimensionless).

- Erosion (Ghadiri & Zhang), once per contact, at its first step in contact:
  ``xi_e = alpha_e u^2 rho_p d_p`` with u the normal relative speed (m/s), rho_p the
  particle's density (kg/m^3) and d_p its diameter (m). With useVelocityLimit on,
  only impacts with u > u_0 erode.
- Abrasion (Archard), every step in contact: ``xi_a = alpha_a |F_n| ds`` with ds the
  relative tangential displacement of that step at the contact point (m). With
  useForceLimit on, steps with |F_n| < F_n,min do not abrade.
- A particle's total loss never exceeds its cap (its whole volume, and the
  attrition limit, coating or species left where those apply); a step that would
  exceed it is scaled down, erosive and abrasive parts alike, so that the total
  lands exactly on the cap.

These functions are the batch kernel: the time stepper calls ``erosion``,
``abrasion`` and ``clamp`` on the contacts of a step, and ``wear_batch`` (the HTTP
API's and the benchmarks' entry) calls the same three on cache-sized chunks of
many contacts, writing in place into preallocated outputs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def _output(out: Array | None, *inputs: ArrayLike | None) -> Array:
    """``out``, or a new array of the inputs' broadcast shape."""
    if out is not None:
        return out
    return np.empty(np.broadcast_shapes(*(np.shape(v) for v in inputs if v is not None)))


def erosion(
    u: ArrayLike,
    density: ArrayLike,
    diameter: ArrayLike,
    severity: ArrayLike,
    velocity_limit: ArrayLike | None = None,
    out: Array | None = None,
) -> Array:
    """Erosive volume fraction of one impact at normal speed |u| (m/s).

    ``velocity_limit`` (m/s), when given, is u_0 of useVelocityLimit on: no erosion
    unless |u| > u_0. ``out``: where to write the result (same shape as u)."""
    xi = np.abs(u, out=_output(out, u, density, diameter, severity, velocity_limit))
    fast = None if velocity_limit is None else xi > velocity_limit
    np.multiply(xi, xi, out=xi)
    xi *= severity
    xi *= density
    xi *= diameter
    if fast is not None:
        xi *= fast
    return xi


def abrasion(
    normal_force: ArrayLike,
    sliding_distance: ArrayLike,
    severity: ArrayLike,
    force_limit: ArrayLike | None = None,
    out: Array | None = None,
) -> Array:
    """Abrasive volume fraction for normal force |F_n| (N) over sliding distance ds (m).

    ``force_limit`` (N), when given, is F_n,min of useForceLimit on: no abrasion
    while |F_n| < F_n,min. ``out``: where to write the result."""
    xi = np.abs(
        normal_force, out=_output(out, normal_force, sliding_distance, severity, force_limit)
    )
    strong = None if force_limit is None else xi >= force_limit
    np.multiply(xi, severity, out=xi)
    xi *= np.abs(sliding_distance)
    if strong is not None:
        xi *= strong
    return xi


def abrasion_float(
    normal_force: float, sliding_distance: float, severity: float, force_limit: float | None = None
) -> float:
    """:func:`abrasion` of one contact on Python floats (the converged mode evaluates it
    some 10^5 times a solve, where NumPy's calls on scalars would dominate). The same
    operations in the same order; tests/refmodel/contact/test_law_forms.py holds the two
    together."""
    fn = abs(normal_force)
    if force_limit is not None and fn < force_limit:
        return 0.0
    return fn * severity * abs(sliding_distance)


@dataclass
class Clamped:
    """Increments allowed by the cap, and the new totals (all volume fractions)."""

    erosive: Array
    abrasive: Array
    total: Array
    limited: NDArray[np.bool_]  # the cap acted on this increment


def clamp(
    erosive: ArrayLike,
    abrasive: ArrayLike,
    so_far: ArrayLike,
    cap: ArrayLike,
    out: Clamped | None = None,
) -> Clamped:
    """Apply the cap to requested increments. ``cap`` may be ``inf`` (no limit).

    A request that fits is granted whole; one that does not is scaled so that the
    total equals the cap exactly, never more. ``out``: preallocated results (the
    requests may be the same arrays as ``out.erosive`` and ``out.abrasive``)."""
    e = np.asarray(erosive, dtype=float)
    a = np.asarray(abrasive, dtype=float)
    done = np.asarray(so_far, dtype=float)
    cap_arr = np.asarray(cap, dtype=float)
    shape = np.broadcast_shapes(e.shape, a.shape, done.shape, cap_arr.shape)
    if out is None:
        out = Clamped(np.empty(shape), np.empty(shape), np.empty(shape), np.empty(shape, bool))
    total = np.add(e, a, out=out.total)  # the request, for now
    room = np.subtract(cap_arr, done, out=np.empty(shape))
    np.maximum(room, 0.0, out=room)
    limited = np.greater(total, room, out=out.limited)
    if limited.any():
        scale = np.divide(room, total, out=room, where=limited)
        scale[~limited] = 1.0
        np.multiply(e, scale, out=out.erosive)
        np.multiply(a, scale, out=out.abrasive)
        granted = np.add(done, total, out=total)
        np.copyto(granted, np.maximum(cap_arr, done), where=limited)
    else:
        np.copyto(out.erosive, e)
        np.copyto(out.abrasive, a)
        np.add(done, total, out=total)
    return out


@dataclass
class BatchWear:
    """Result of :func:`wear_batch`: increments and clamped totals per contact."""

    xi_erosive: Array
    xi_abrasive: Array
    attrition: Array
    velocity_limited: NDArray[np.bool_]
    force_limited: NDArray[np.bool_]
    attrition_limited: NDArray[np.bool_]


#: Contacts per chunk of wear_batch: the temporaries of a chunk stay in cache.
BATCH_CHUNK = 32768


def attrition_cap(attrition_limit: ArrayLike | None) -> ArrayLike:
    """The cap on a particle's total loss: its attrition limit, and with or without
    one, never more than its whole volume (1)."""
    return 1.0 if attrition_limit is None else np.minimum(attrition_limit, 1.0)


def velocity_limited(u: ArrayLike, velocity_limit: ArrayLike | None) -> NDArray[np.bool_]:
    """True where useVelocityLimit kept an impact at |u| (m/s) from eroding."""
    if velocity_limit is None:
        return np.zeros(np.shape(u), dtype=bool)
    return np.asarray(np.abs(u) <= velocity_limit)


def force_limited(normal_force: ArrayLike, force_limit: ArrayLike | None) -> NDArray[np.bool_]:
    """True where useForceLimit kept a contact under |F_n| (N) from abrading."""
    if force_limit is None:
        return np.zeros(np.shape(normal_force), dtype=bool)
    return np.asarray(np.abs(normal_force) < force_limit)


def wear_contact(
    *,
    normal_force: float,
    sliding_distance: float,
    impact_speed: float,
    density: float,
    diameter: float,
    abrasive_severity: float,
    erosive_severity: float,
    attrition_so_far: float = 0.0,
    velocity_limit: float | None = None,
    force_limit: float | None = None,
    attrition_limit: float | None = None,
) -> BatchWear:
    """:func:`wear_batch` of one contact, as 0-d arrays: the same three laws on the same
    doubles, so the same bits, without broadcasting eleven inputs (a third of the cost;
    the HTTP API's one-contact call)."""
    out = Clamped(np.empty(()), np.empty(()), np.empty(()), np.empty((), dtype=bool))
    erosion(impact_speed, density, diameter, erosive_severity, velocity_limit, out=out.erosive)
    abrasion(normal_force, sliding_distance, abrasive_severity, force_limit, out=out.abrasive)
    clamp(out.erosive, out.abrasive, attrition_so_far, attrition_cap(attrition_limit), out=out)
    return BatchWear(
        xi_erosive=out.erosive,
        xi_abrasive=out.abrasive,
        attrition=out.total,
        velocity_limited=velocity_limited(impact_speed, velocity_limit),
        force_limited=force_limited(normal_force, force_limit),
        attrition_limited=out.limited,
    )


def wear_batch(
    *,
    normal_force: ArrayLike,
    sliding_distance: ArrayLike,
    impact_speed: ArrayLike,
    density: ArrayLike,
    diameter: ArrayLike,
    abrasive_severity: ArrayLike,
    erosive_severity: ArrayLike,
    attrition_so_far: ArrayLike = 0.0,
    velocity_limit: ArrayLike | None = None,
    force_limit: ArrayLike | None = None,
    attrition_limit: ArrayLike | None = None,
) -> BatchWear:
    """Wear of N independent contacts of one particle each: one impact at
    ``impact_speed`` plus sliding ``sliding_distance`` under ``normal_force``.

    A ``None`` limit means the matching ``use...Limit`` switch is off; the total never
    exceeds 1 (the whole particle) either way. Inputs broadcast against each other."""
    cap = attrition_cap(attrition_limit)
    named = {
        "fn": normal_force,
        "ds": sliding_distance,
        "u": impact_speed,
        "rho": density,
        "d": diameter,
        "a_a": abrasive_severity,
        "a_e": erosive_severity,
        "done": attrition_so_far,
        "cap": cap,
        "u0": velocity_limit,
        "fmin": force_limit,
    }
    given = {k: np.asarray(v, dtype=float) for k, v in named.items() if v is not None}
    shape = np.broadcast_shapes(*(v.shape for v in given.values()))
    flat = {k: np.broadcast_to(v, shape).reshape(-1) for k, v in given.items()}
    n = int(np.prod(shape))
    out = Clamped(np.empty(n), np.empty(n), np.empty(n), np.empty(n, dtype=bool))
    fn, ds, u, rho, d, a_a, a_e, done, cap_ = (
        flat[k] for k in ("fn", "ds", "u", "rho", "d", "a_a", "a_e", "done", "cap")
    )
    u0, fmin = flat.get("u0"), flat.get("fmin")
    for start in range(0, n, BATCH_CHUNK):
        sl = slice(start, start + BATCH_CHUNK)
        part = Clamped(out.erosive[sl], out.abrasive[sl], out.total[sl], out.limited[sl])
        erosion(u[sl], rho[sl], d[sl], a_e[sl], None if u0 is None else u0[sl], out=part.erosive)
        abrasion(fn[sl], ds[sl], a_a[sl], None if fmin is None else fmin[sl], out=part.abrasive)
        clamp(part.erosive, part.abrasive, done[sl], cap_[sl], out=part)
    slow, weak = velocity_limited(u, u0), force_limited(fn, fmin)
    return BatchWear(
        xi_erosive=out.erosive.reshape(shape),
        xi_abrasive=out.abrasive.reshape(shape),
        attrition=out.total.reshape(shape),
        velocity_limited=slow.reshape(shape),
        force_limited=weak.reshape(shape),
        attrition_limited=out.limited.reshape(shape),
    )
