"""Run-time checks that the time step resolves the motion and the contacts, and that
the run's numbers stay finite.

LIGGGHTS integrates whatever time step it is given, and so does the stepper (for
parity). A step too large for a contact does not fail: it gives garbage without a
word. Measured on a 10 mm sphere hitting a wall at 1 m/s
(tests/refmodel/integrate/test_hard_cases.py):
two or more steps per Hertz contact time still dissipate, with the restitution off
by up to a third; one step per contact time gains 30 times the impact's energy; at
five contact times per step the sphere passes through the wall, and at twenty it
never touches it. This module records a warning (refmodel.integrate.run_warnings),
once per run (per member of an ensemble) and per kind, or refuses the run:

- ``contact_too_stiff``: ``omega dt > MAX_OMEGA_DT`` in some force evaluation, with
  ``omega^2 = k / m*`` and k the stiffer of the normal tangent stiffness (the normal
  model's ``tangent_factor`` times kn: ``1.5 kn`` for Hertz, ``kn`` for Hooke) and the
  tangential ``kt``. The explicit integrator is unstable from ``omega dt = 2``; at 1 a
  Hertz impact is resolved by about four steps, below which its outcome is off by more
  than 10 %.
- ``small_strain``: an overlap deeper than ``MAX_OVERLAP`` of the smaller radius: Hertz
  is a small-strain law, and at one radius a sphere's centre crosses a two-sided wall,
  which then pushes it out on the far side (a soft sphere at 100 m/s does this with a
  well-resolved time step: the material is too soft for the speed).
- a particle that would move more than its radius in one step, at the start (its
  initial velocity, before any step) or at any step: contacts can be skipped (the
  particle tunnels through a wall or another particle). The neighbour skin is no
  bound here: the list is checked after every drift and rebuilt when a particle has
  moved half the skin (LIGGGHTS' ``neigh_modify delay 0``, which the harness writes),
  so a step longer than the skin costs rebuilds, never a pair. The run is refused
  (:class:`UnresolvedRun`, naming the particle, the step, its speed and the largest
  time step that resolves it) unless it allows it (``allow_unresolved``: parity
  checks of such scenes), when it is the ``tunnelling`` warning.
- a velocity that is not finite at any step, and any state or wear value that is not
  finite at an output or at the end (:meth:`ResolutionCheck.finite`): refused naming
  the quantity.

Each recorded warning is also a Python :class:`UnresolvedContactWarning` (a
RuntimeWarning), once per kind and run, for library users; the record is what travels
with the numbers (docs/model.md, "Warnings"). The values are unchanged: the run stays
LIGGGHTS'.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import NDArray

from refmodel.integrate.run_warnings import RunWarning, UnresolvedRun

Array = NDArray[np.float64]
Index = NDArray[np.intp]

#: Largest omega dt of a contact that does not warn (velocity Verlet is unstable from 2).
MAX_OMEGA_DT = 1.0
#: Deepest overlap, as a fraction of the smaller radius, that does not warn.
MAX_OVERLAP = 0.25

#: the kinds of warning, rows of ResolutionCheck.warned
CONTACT, OVERLAP, MOTION = range(3)
CODES = ("contact_too_stiff", "small_strain", "tunnelling")
#: where a time step too long for the motion is set (a start too fast names the velocity)
TIMESTEP_FIELD = ("simulation", "timestep")


class UnresolvedContactWarning(RuntimeWarning):
    """The time step is too large for a contact or for a particle's motion."""


class ResolutionCheck:
    """Records (or refuses) the unresolved steps of a run (see the module docstring).

    ``dt``: the time step (s); ``tangent_factor``: the normal model's dF/d(delta) over
    kn; ``label(k)``: where particle k comes from, for the messages (an ensemble's names
    the member); ``ids``: the particles' ids (N,); ``member``: each particle's member
    (N,), zeros for one scene; ``origin(k)``: the case field of particle k
    (``("particles", 0)``), for a refusal at the start; ``local_label(k)``: as
    ``label`` within its member, for the records; ``allow_unresolved``: record
    tunnelling instead of refusing it; ``ensemble``: the particles are an ensemble's
    members (a refusal names the member)."""

    def __init__(
        self,
        dt: float,
        tangent_factor: float,
        label: Callable[[int], str],
        ids: NDArray[np.int64],
        member: Index,
        origin: Callable[[int], tuple[str | int, ...]],
        local_label: Callable[[int], str] | None = None,
        allow_unresolved: bool = False,
        ensemble: bool = False,
    ) -> None:
        self.dt = dt
        self.ensemble = ensemble  # a refusal names the member
        self.dt_sq = dt * dt
        self.omega_dt_sq_limit = MAX_OMEGA_DT * MAX_OMEGA_DT
        self.tangent = tangent_factor
        self.label = label
        self.local_label = local_label or label
        self.ids, self.member, self.origin = ids, member, origin
        self.allow_unresolved = allow_unresolved
        n_members = int(member.max()) + 1 if len(member) else 1
        self.warned = np.zeros((len(CODES), n_members), dtype=bool)
        self.done = [False] * len(CODES)  # every member warned of the kind
        self.records: list[list[RunWarning]] = [[] for _ in range(n_members)]
        self._radius_of: Array | None = None  # the radii the bound below is for
        self._below = np.zeros(0)

    def warnings(self, member: int = 0) -> list[RunWarning]:
        """The warnings recorded for ``member`` (0: a scene run alone), in order."""
        return list(self.records[member])

    def _note(
        self,
        kind: int,
        step: int,
        particles: Index,
        values: Array,
        message: Callable[[int, float, Callable[[int], str]], str],
    ) -> None:
        """Record a ``kind`` warning for each member not yet warned of it, at its worst
        offender among ``particles`` (``values`` larger is worse); ``message(k, value,
        label)`` words it."""
        m = self.member[particles]
        fresh = ~self.warned[kind, m]
        if not np.count_nonzero(fresh):
            return
        particles, values, m = particles[fresh], values[fresh], m[fresh]
        order = np.lexsort((-values, m))
        _, first = np.unique(m[order], return_index=True)
        first_of_run = not self.warned[kind].any()
        for n, pick in enumerate(order[first]):
            k, member = int(particles[pick]), int(m[pick])
            text = message(k, float(values[pick]), self.local_label)
            self.records[member].append(RunWarning(CODES[kind], int(self.ids[k]), step, text))
            if first_of_run and n == 0:  # Python's warning once per kind and run
                warnings.warn(
                    message(k, float(values[pick]), self.label),
                    UnresolvedContactWarning,
                    stacklevel=5,
                )
            self.warned[kind, member] = True
        self.done[kind] = bool(self.warned[kind].all())

    def contacts(
        self,
        step: int,
        i: Index,
        kn: Array,
        kt: Array,
        meff: Array,
        deltan: Array,
        r_small: Array,
    ) -> None:
        """Contacts of particles ``i`` in a force evaluation of ``step``: normal and
        tangential stiffness ``kn``, ``kt`` (N/m), effective mass ``meff`` (kg), overlap
        ``deltan`` (m) and ``r_small`` (m), the smaller radius of the two particles (the
        particle's own for a wall), against which the overlap is measured."""
        if not len(i) or (self.done[CONTACT] and self.done[OVERLAP]):
            return
        dt = self.dt
        if not self.done[CONTACT]:
            omega_dt_sq = np.maximum(self.tangent * kn, kt) / meff * self.dt_sq
            stiff = omega_dt_sq > self.omega_dt_sq_limit
            if np.count_nonzero(stiff):  # max() > limit

                def too_stiff(k: int, value: float, label: Callable[[int], str]) -> str:
                    omega_dt = math.sqrt(value)
                    return (
                        f"step {step}: a contact of {label(k)} is too stiff for "
                        f"simulation.timestep {dt:g} s (omega dt = {omega_dt:.3g}, more "
                        f"than {MAX_OMEGA_DT:g}): its forces and energy are not resolved; "
                        f"use a timestep below {dt * MAX_OMEGA_DT / omega_dt:.3g} s"
                    )

                self._note(CONTACT, step, i[stiff], omega_dt_sq[stiff], too_stiff)
        if not self.done[OVERLAP]:
            strain = deltan / r_small
            deep = strain > MAX_OVERLAP
            if np.count_nonzero(deep):

                def overlap(k: int, value: float, label: Callable[[int], str]) -> str:
                    return (
                        f"step {step}: a contact of {label(k)} overlaps by {value:.3g} of "
                        f"the smaller radius (more than {MAX_OVERLAP:g}): beyond the "
                        "small-strain contact law, and from 1 a sphere passes through a "
                        "wall; the material is too soft for the speed or the load"
                    )

                self._note(OVERLAP, step, i[deep], strain[deep], overlap)

    def _bounds(self, radius: Array) -> None:
        """(r / dt)^2 per particle, a little less: below it no particle can be found
        moving its radius."""
        if radius is not self._radius_of:
            self._radius_of = radius
            self._below = radius * radius / self.dt_sq * (1.0 - 1e-9)

    def start(self, v: Array, radius: Array) -> None:
        """The initial velocities ``v`` (N, 3) m/s, before any step: a particle already
        too fast is refused naming its velocity field."""
        self.motion(0, v, radius)

    def motion(self, step: int, v: Array, radius: Array) -> None:
        """Particle velocities ``v`` (N, 3) m/s used for this step's drift; ``radius`` m."""
        self._bounds(radius)
        v_sq = np.einsum("ij,ij->i", v, v)  # inf past 1e154 m/s (einsum does not warn)
        ok = v_sq <= self._below  # False for NaN too
        if np.count_nonzero(ok) == len(ok):  # all(): count_nonzero is the cheaper
            return
        bad = np.flatnonzero(~ok)
        # |v| without overflow: scaled by the largest component (> 0 here); NaN for a
        # velocity with a NaN or an infinite component
        top = np.abs(v[bad]).max(axis=1)
        scaled = v[bad] / top[:, None]
        speed = top * np.sqrt(np.einsum("ij,ij->i", scaled, scaled))
        lost = bad[~np.isfinite(speed)]
        if len(lost):
            k = int(lost[0])
            where = "its initial velocity" if step == 0 else f"its velocity at step {step}"
            raise self._refusal(k, step, "velocity", f"{self.label(k)}: {where} is not finite")
        bound = radius[bad]
        ratio = speed * self.dt / bound
        over = ratio > 1.0
        if not np.count_nonzero(over):
            return
        bad, ratio, speed, bound = bad[over], ratio[over], speed[over], bound[over]
        if not self.allow_unresolved:
            w = int(np.argmax(ratio))
            k = int(bad[w])
            when = "its initial velocity" if step == 0 else f"at step {step} its velocity"
            raise self._refusal(
                k,
                step,
                "motion",
                f"{self.label(k)}: {when} of {speed[w]:.6g} m/s moves it {ratio[w]:.3g} times "
                f"its radius {bound[w]:.3g} m in one step of {self.dt:g} s: contacts would "
                f"be skipped (tunnelling). The largest simulation.timestep that resolves it "
                f"is {bound[w] / speed[w]:.3g} s",
            )
        if self.done[MOTION]:
            return
        dt = self.dt
        lookup = dict(zip(bad.tolist(), zip(speed, bound, strict=True), strict=True))

        def tunnels(k: int, value: float, label: Callable[[int], str]) -> str:
            s, b = lookup[k]
            return (
                f"step {step}: {label(k)} moves {value:.3g} times its radius in one step "
                f"of {dt:g} s at {s:.3g} m/s: contacts can be skipped (tunnelling); a "
                f"simulation.timestep of at most {b / s:.3g} s resolves it"
            )

        self._note(MOTION, step, bad, ratio, tunnels)

    def _refusal(
        self,
        k: int,
        step: int,
        quantity: str,
        message: str,
        loc: tuple[str | int, ...] | None = None,
    ) -> UnresolvedRun:
        """The refusal of particle k at ``step``: at step 0 its velocity field is to
        blame, later the time step (unless ``loc`` says otherwise)."""
        if loc is None:
            loc = (*self.origin(k), "velocity") if step == 0 else TIMESTEP_FIELD
        member = int(self.member[k]) if self.ensemble else None
        return UnresolvedRun(message, loc, quantity, int(self.ids[k]), step, member)

    def finite(self, step: int, values: Mapping[str, Array]) -> None:
        """Refuse the run if a value of ``values`` (name -> per-particle array, (N,) or
        (N, 3)) is not finite, naming the quantity and the particle."""
        for name, value in values.items():
            if np.isfinite(value).all():
                continue
            rows = ~np.isfinite(value)
            k = int(np.flatnonzero(rows if rows.ndim == 1 else rows.any(axis=1))[0])
            raise self._refusal(
                k,
                step,
                name,
                f"{self.label(k)}: {name} is not finite at step {step}; the time step is "
                "probably too large for the contacts",
                TIMESTEP_FIELD,
            )
