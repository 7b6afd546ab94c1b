"""Run-time checks that the time step resolves the motion and the contacts.

LIGGGHTS integrates whatever time step it is given, and so does the stepper (for
parity). A step too large for a contact does not fail: it gives garbage without a
word. Measured on a 10 mm sphere hitting a wall at 1 m/s
(tests/refmodel/integrate/test_hard_cases.py):
two or more steps per Hertz contact time still dissipate, with the restitution off
by up to a third; one step per contact time gains 30 times the impact's energy; at
five contact times per step the sphere passes through the wall, and at twenty it
never touches it. This module warns, once per run and per kind, when either happens:

- a contact too stiff for the step: ``omega dt > MAX_OMEGA_DT`` in some force
  evaluation, with ``omega^2 = k / m*`` and k the stiffer of the normal tangent
  stiffness (the normal model's ``tangent_factor`` times kn: ``1.5 kn`` for Hertz,
  ``kn`` for Hooke) and the tangential ``kt``. The
  explicit integrator is unstable from ``omega dt = 2``; at 1 a Hertz impact is
  resolved by about four steps, below which its outcome is off by more than 10 %.
- a particle that moves more than its radius in one step: contacts can be skipped
  (the particle tunnels through a wall or another particle).
- an overlap deeper than ``MAX_OVERLAP`` of the smaller radius: Hertz is a
  small-strain law, and at one radius a sphere's centre crosses a two-sided wall,
  which then pushes it out on the far side (a soft sphere at 100 m/s does this with
  a well-resolved time step: the material is too soft for the speed).

The warning is a :class:`UnresolvedContactWarning` (a RuntimeWarning); see
docs/model.md, "Time step". The values are unchanged: the run stays LIGGGHTS'.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Index = NDArray[np.intp]

#: Largest omega dt of a contact that does not warn (velocity Verlet is unstable from 2).
MAX_OMEGA_DT = 1.0
#: Deepest overlap, as a fraction of the smaller radius, that does not warn.
MAX_OVERLAP = 0.25


class UnresolvedContactWarning(RuntimeWarning):
    """The time step is too large for a contact or for a particle's motion."""


class ResolutionCheck:
    """Warns once per run for each kind of unresolved step (see the module docstring)."""

    def __init__(self, dt: float, tangent_factor: float, label: Callable[[int], str]) -> None:
        """``dt``: the time step (s); ``tangent_factor``: the normal model's dF/d(delta)
        over kn; ``label(k)``: where particle k comes from, for the messages."""
        self.dt = dt
        self.dt_sq = dt * dt
        self.omega_dt_sq_limit = MAX_OMEGA_DT * MAX_OMEGA_DT
        self.tangent = tangent_factor
        self.label = label  # where particle k comes from, for the message
        self.warned_contact = False
        self.warned_motion = False
        self.warned_overlap = False
        self._radius_of: Array | None = None  # the radii the bound below is for
        self._below = np.zeros(0)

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
        if not len(i) or (self.warned_contact and self.warned_overlap):
            return
        if not self.warned_contact:
            omega_dt_sq = np.maximum(self.tangent * kn, kt) / meff * self.dt_sq
            if np.count_nonzero(omega_dt_sq > self.omega_dt_sq_limit):  # max() > limit
                self.warned_contact = True
                k = int(np.argmax(omega_dt_sq))
                omega_dt = float(np.sqrt(omega_dt_sq[k]))
                advice = self.dt * MAX_OMEGA_DT / omega_dt
                warnings.warn(
                    f"step {step}: a contact of {self.label(int(i[k]))} is too stiff for "
                    f"simulation.timestep {self.dt:g} s (omega dt = {omega_dt:.3g}, more "
                    f"than {MAX_OMEGA_DT:g}): its forces and energy are not resolved; use a "
                    f"timestep below {advice:.3g} s",
                    UnresolvedContactWarning,
                    stacklevel=4,
                )
        if not self.warned_overlap:
            strain = deltan / r_small
            if np.count_nonzero(strain > MAX_OVERLAP):
                self.warned_overlap = True
                k = int(np.argmax(strain))
                warnings.warn(
                    f"step {step}: a contact of {self.label(int(i[k]))} overlaps by "
                    f"{float(strain[k]):.3g} of the smaller radius (more than "
                    f"{MAX_OVERLAP:g}): beyond the small-strain contact law, and from 1 a "
                    "sphere passes through a wall; the material is too soft for the speed "
                    "or the load",
                    UnresolvedContactWarning,
                    stacklevel=4,
                )

    def motion(self, step: int, v: Array, radius: Array) -> None:
        """Particle velocities ``v`` (N, 3) m/s used for this step's drift; ``radius`` m."""
        if self.warned_motion:
            return
        v_sq = np.einsum("ij,ij->i", v, v)
        if radius is not self._radius_of:
            # (r / dt)^2, a little less: below it no particle can be found moving its radius
            self._radius_of, self._below = radius, radius * radius / self.dt_sq * (1.0 - 1e-9)
        if not np.count_nonzero(v_sq > self._below):
            return
        ratio_sq = v_sq * self.dt_sq / (radius * radius)
        if np.count_nonzero(ratio_sq > 1.0):
            self.warned_motion = True
            k = int(np.argmax(ratio_sq))
            warnings.warn(
                f"step {step}: {self.label(k)} moves {float(np.sqrt(ratio_sq[k])):.3g} of its "
                f"radius in one step of {self.dt:g} s: contacts can be skipped (tunnelling); "
                f"use a smaller simulation.timestep",
                UnresolvedContactWarning,
                stacklevel=4,
            )
