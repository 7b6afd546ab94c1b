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

These functions are the batch kernel: the time stepper, the HTTP API and the
benchmarks all call them on arrays of contacts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def erosion(
    u: ArrayLike,
    density: ArrayLike,
    diameter: ArrayLike,
    severity: ArrayLike,
    velocity_limit: ArrayLike | None = None,
) -> Array:
    """Erosive volume fraction of one impact at normal speed |u| (m/s).

    ``velocity_limit`` (m/s), when given, is u_0 of useVelocityLimit on: no erosion
    unless |u| > u_0."""
    u_abs = np.abs(np.asarray(u, dtype=float))
    xi = np.asarray(severity, dtype=float) * u_abs**2 * density * diameter
    if velocity_limit is not None:
        xi = np.where(u_abs > velocity_limit, xi, 0.0)
    return np.asarray(xi, dtype=float)


def abrasion(
    normal_force: ArrayLike,
    sliding_distance: ArrayLike,
    severity: ArrayLike,
    force_limit: ArrayLike | None = None,
) -> Array:
    """Abrasive volume fraction for normal force |F_n| (N) over sliding distance ds (m).

    ``force_limit`` (N), when given, is F_n,min of useForceLimit on: no abrasion
    while |F_n| < F_n,min."""
    fn_abs = np.abs(np.asarray(normal_force, dtype=float))
    xi = np.asarray(severity, dtype=float) * fn_abs * np.abs(sliding_distance)
    if force_limit is not None:
        xi = np.where(fn_abs < force_limit, 0.0, xi)
    return np.asarray(xi, dtype=float)


@dataclass
class Clamped:
    """Increments allowed by the cap, and the new totals (all volume fractions)."""

    erosive: Array
    abrasive: Array
    total: Array
    limited: NDArray[np.bool_]  # the cap acted on this increment


def clamp(erosive: ArrayLike, abrasive: ArrayLike, so_far: ArrayLike, cap: ArrayLike) -> Clamped:
    """Apply the cap to requested increments. ``cap`` may be ``inf`` (no limit).

    A request that fits is granted whole; one that does not is scaled so that the
    total equals the cap exactly, never more."""
    e = np.asarray(erosive, dtype=float)
    a = np.asarray(abrasive, dtype=float)
    done = np.asarray(so_far, dtype=float)
    cap_arr = np.asarray(cap, dtype=float)
    requested = e + a
    room = np.maximum(cap_arr - done, 0.0)
    limited = requested > room
    scale = np.ones(np.broadcast_shapes(requested.shape, room.shape))
    scale[limited] = (
        np.broadcast_to(room, scale.shape)[limited]
        / np.broadcast_to(requested, scale.shape)[limited]
    )
    total = np.where(limited, np.maximum(cap_arr, done), done + requested)
    return Clamped(erosive=e * scale, abrasive=a * scale, total=total, limited=limited)


@dataclass
class BatchWear:
    """Result of :func:`wear_batch`: increments and clamped totals per contact."""

    xi_erosive: Array
    xi_abrasive: Array
    attrition: Array
    velocity_limited: NDArray[np.bool_]
    force_limited: NDArray[np.bool_]
    attrition_limited: NDArray[np.bool_]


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
    exceeds 1 (the whole particle) either way."""
    xi_e = erosion(impact_speed, density, diameter, erosive_severity, velocity_limit)
    xi_a = abrasion(normal_force, sliding_distance, abrasive_severity, force_limit)
    u_abs = np.abs(np.asarray(impact_speed, dtype=float))
    fn_abs = np.abs(np.asarray(normal_force, dtype=float))
    velocity_limited = (
        np.zeros(xi_e.shape, dtype=bool) if velocity_limit is None else ~(u_abs > velocity_limit)
    )
    force_limited = (
        np.zeros(xi_a.shape, dtype=bool) if force_limit is None else fn_abs < force_limit
    )
    # with or without a limit, no particle loses more than its whole volume
    cap = 1.0 if attrition_limit is None else np.minimum(attrition_limit, 1.0)
    shape = np.broadcast_shapes(xi_e.shape, xi_a.shape, np.shape(attrition_so_far), np.shape(cap))
    clamped = clamp(
        np.broadcast_to(xi_e, shape), np.broadcast_to(xi_a, shape), attrition_so_far, cap
    )
    return BatchWear(
        xi_erosive=clamped.erosive,
        xi_abrasive=clamped.abrasive,
        attrition=clamped.total,
        velocity_limited=np.broadcast_to(velocity_limited, shape).copy(),
        force_limited=np.broadcast_to(force_limited, shape).copy(),
        attrition_limited=clamped.limited,
    )
