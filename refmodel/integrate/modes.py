"""Integration modes: the ways the contact model is advanced in time, behind one interface.

``MODES`` maps each mode's name to it:

- ``standard``: velocity Verlet in the order of LIGGGHTS 3.8's ``fix nve/sphere`` and
  history model (the forces see half-step velocities and full-step positions), step for
  step, bit for bit (refmodel.integrate);
- ``synchronised``: the same step, but the tangential spring moves with the relative
  velocity of the half step taken at the half step's geometry (docs/model.md,
  "Integration modes");
- ``converged``: the continuous model the steps discretise, solved to a tolerance for
  two-body scenes (refmodel.converged).

The contract a mode fulfils is in :class:`IntegrationMode`'s docstring; :func:`register`
adds a mode (a user's subclass) under its name.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from numpy.typing import NDArray

from refmodel.contact.kinematics import Kinematics, ParticleColumns, dot

if TYPE_CHECKING:
    from refmodel.case.model import Case
    from refmodel.case.scene import Particles
    from refmodel.integrate.outcome import ContactOutcome
    from refmodel.integrate.stepper import Group

Array = NDArray[np.float64]


class IntegrationMode(ABC):
    """One way to advance a case in time. The contract, for implementers (as
    scipy.integrate's ``OdeSolver`` documents its own):

    1. ``name``: the key in ``MODES``, as users type it (``attrition run --integrator``,
       ``attrition accuracy --modes``).
    2. ``fixed_step``: True if the mode advances by ``simulation.timestep`` (so a sweep of
       the time step applies to it); False if it solves to a tolerance and ignores the step.
    3. :meth:`refusal`: None if the mode can solve the case, else the reason, naming the
       field or setting that stops it.
    4. :meth:`outcome`: the measured quantities of a one- or two-particle case at the end
       of its run (:class:`refmodel.outcome.ContactOutcome`); raises ``CaseError``
       (UnsupportedCase) for a case it refuses. :meth:`timed_outcome` adds the wall time.

    A fixed-step mode (:class:`FixedStepMode`) is run by the stepper of refmodel.integrate,
    which asks it two things each force evaluation that updates history:

    5. :meth:`FixedStepMode.half_step`: the particles' state at which the springs' slip
       velocity is taken, or None to take it at the force evaluation's own state;
    6. :meth:`FixedStepMode.slip_velocity`: that velocity (3, C) m/s for a chunk of
       contacts, given the half-step state; it may also set the velocity the damping sees
       (``kin.vtr``).
    """

    name: ClassVar[str]
    fixed_step: ClassVar[bool]

    def refusal(self, case: Case) -> str | None:
        """Why this mode cannot solve ``case``, or None."""
        return None

    @abstractmethod
    def outcome(self, case: Case) -> ContactOutcome:
        """The outcome of the one- or two-particle ``case`` at the end of its run."""

    def timed_outcome(self, case: Case) -> tuple[ContactOutcome, float]:
        """:meth:`outcome` and the wall time (s) it took."""
        start = time.perf_counter()
        out = self.outcome(case)
        return out, time.perf_counter() - start


class FixedStepMode(IntegrationMode):
    """A velocity-Verlet step at ``simulation.timestep`` (refmodel.integrate)."""

    fixed_step = True

    @abstractmethod
    def half_step(self, particles: Particles, dt: float) -> ParticleColumns | None:
        """Item 5 of the contract."""

    def slip_velocity(self, group: Group, half: ParticleColumns, kin: Kinematics) -> Array:
        """Item 6 of the contract; asked only where :meth:`half_step` gave a state, so a
        mode that takes none keeps this default, the force evaluation's own ``vtr``."""
        return kin.vtr

    def outcome(self, case: Case) -> ContactOutcome:
        return self.timed_outcome(case)[0]

    def timed_outcome(self, case: Case) -> tuple[ContactOutcome, float]:
        """The outcome, and the wall time (s) of the run itself (not of measuring it):
        measuring a contact's start and end needs every step's state (``trace``)."""
        from refmodel.integrate.outcome import measure
        from refmodel.integrate.stepper import run_case

        start = time.perf_counter()
        result = run_case(case, mode=self.name, trace=True)
        return measure(result), time.perf_counter() - start


class Standard(FixedStepMode):
    """LIGGGHTS' step: the spring moves with the velocity the forces see."""

    name = "standard"

    def half_step(self, particles: Particles, dt: float) -> ParticleColumns | None:
        return None


class Synchronised(FixedStepMode):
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
    """The continuous model solved by ``scipy.integrate.solve_ivp`` (refmodel.converged):
    relative tolerance ``rtol``, absolute ``atol`` (None: rtol times a scale per state
    component), ``method`` a solve_ivp method."""

    name = "converged"
    fixed_step = False

    def __init__(
        self, rtol: float = 1e-12, atol: float | None = None, method: str = "DOP853"
    ) -> None:
        self.rtol, self.atol, self.method = rtol, atol, method

    def refusal(self, case: Case) -> str | None:
        from refmodel.integrate.converged import refusal

        return refusal(case)

    def outcome(self, case: Case) -> ContactOutcome:
        from refmodel.integrate.converged import converged

        return converged(case, rtol=self.rtol, atol=self.atol, method=self.method)


MODES: dict[str, IntegrationMode] = {m.name: m for m in (Standard(), Synchronised(), Converged())}
#: what ``run`` uses unless told otherwise
DEFAULT = "standard"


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
