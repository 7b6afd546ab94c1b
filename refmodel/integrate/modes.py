"""Integration modes: the ways the contact model is advanced in time, behind one interface
(refmodel.integrate.contract), and their registry.

``MODES`` maps each mode's name to it:

- ``standard``: velocity Verlet in the order of LIGGGHTS 3.8's ``fix nve/sphere`` and
  history model (the forces see half-step velocities and full-step positions), step for
  step, bit for bit (refmodel.integrate.stepper);
- ``synchronised``: the same step, but the tangential spring moves with the relative
  velocity of the half step taken at the half step's geometry (docs/model.md,
  "Integration modes");
- ``converged``: the continuous model the steps discretise, solved to a tolerance for
  two-body scenes (refmodel.integrate.converged).

A mode is handed to the stepper as an object; names are looked up here, once, where a
user gives one (the command line, a request). :func:`register` adds a mode (a user's
subclass) under its name.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import NDArray

from refmodel.case.model import Case
from refmodel.case.scene import Particles
from refmodel.contact.kinematics import Kinematics, ParticleColumns, dot
from refmodel.integrate import converged
from refmodel.integrate.contract import FixedStepMode, IntegrationMode
from refmodel.integrate.groups import Group
from refmodel.integrate.outcome import ContactOutcome, measure
from refmodel.integrate.runner import run_case

Array = NDArray[np.float64]


class SteppedMode(FixedStepMode):
    """A fixed-step mode whose outcome is the stepper's run of the case, measured."""

    def outcome(self, case: Case) -> ContactOutcome:
        return self.timed_outcome(case)[0]

    def timed_outcome(self, case: Case) -> tuple[ContactOutcome, float]:
        """The outcome, and the wall time (s) of the run itself (not of measuring it):
        measuring a contact's start and end needs every step's state (``trace``)."""
        start = time.perf_counter()
        result = run_case(case, mode=self, trace=True)
        return measure(result), time.perf_counter() - start


class Standard(SteppedMode):
    """LIGGGHTS' step: the spring moves with the velocity the forces see."""

    name = "standard"

    def half_step(self, particles: Particles, dt: float) -> ParticleColumns | None:
        return None


class Synchronised(SteppedMode):
    """The spring's increment at one time level, the half step (docs/model.md)."""

    name = "synchronised"

    def half_step(self, particles: Particles, dt: float) -> ParticleColumns | None:
        # the midpoint of the step's drift, v being the half-step velocity
        p = particles
        return ParticleColumns.of(p.x - (0.5 * dt) * p.v, p.v, p.omega, p.radius, p.mass)

    def slip_velocity(self, group: Group, half: ParticleColumns, kin: Kinematics) -> Array:
        slip = group.kinematics_at(half).vtr
        # the damping acts at the full step: the half step's vtr in the current tangent plane
        kin.vtr = slip - dot(slip, kin.en) * kin.en
        return slip


class Converged(IntegrationMode):
    """The continuous model solved by ``scipy.integrate.solve_ivp``
    (refmodel.integrate.converged): relative tolerance ``rtol``, absolute ``atol`` (None:
    rtol times a scale per state component), ``method`` a solve_ivp method."""

    name = "converged"
    fixed_step = False

    def __init__(
        self, rtol: float = 1e-12, atol: float | None = None, method: str = "DOP853"
    ) -> None:
        self.rtol, self.atol, self.method = rtol, atol, method

    def refusal(self, case: Case) -> str | None:
        return converged.refusal(case)

    def outcome(self, case: Case) -> ContactOutcome:
        return converged.converged(case, rtol=self.rtol, atol=self.atol, method=self.method)


#: what ``run`` uses unless told otherwise
STANDARD = Standard()
SYNCHRONISED = Synchronised()
MODES: dict[str, IntegrationMode] = {m.name: m for m in (STANDARD, SYNCHRONISED, Converged())}
#: the name of the default mode
DEFAULT = STANDARD.name


def register(mode: IntegrationMode) -> None:
    """Add ``mode`` under its name (a mode of that name is replaced)."""
    MODES[mode.name] = mode


def fixed_step_names() -> list[str]:
    """The names of the fixed-step modes, in registry order."""
    return [name for name, m in MODES.items() if m.fixed_step]


def mode(name: str) -> IntegrationMode:
    """The mode called ``name``; ValueError naming the modes there are."""
    try:
        return MODES[name]
    except KeyError:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, not {name!r}") from None


def fixed_step_mode(name: str) -> FixedStepMode:
    """The fixed-step mode called ``name``; ValueError if there is none."""
    found = MODES.get(name)
    if not isinstance(found, FixedStepMode):
        raise ValueError(f"mode must be one of {', '.join(fixed_step_names())}, not {name!r}")
    return found
