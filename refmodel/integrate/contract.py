"""The contract of an integration mode: what every way of advancing a case in time
provides (:class:`IntegrationMode`), and what the stepper asks of a fixed-step one
(:class:`FixedStepMode`). The modes themselves and their registry are in
refmodel.integrate.modes, above the stepper that runs them."""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from refmodel.case.model import Case
from refmodel.case.scene import Particles
from refmodel.contact.kinematics import Kinematics, ParticleColumns
from refmodel.integrate.groups import Group
from refmodel.integrate.outcome import ContactOutcome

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
       of its run (:class:`refmodel.integrate.outcome.ContactOutcome`); raises
       ``CaseError`` (UnsupportedCase) for a case it refuses. :meth:`timed_outcome` adds
       the wall time.

    A fixed-step mode (:class:`FixedStepMode`) is run by the stepper of
    refmodel.integrate.stepper, which asks it two things each force evaluation that
    updates history:

    5. :meth:`FixedStepMode.half_step`: the particles' state at which the springs' slip
       velocity is taken, or None to take it at the force evaluation's own state;
    6. :meth:`FixedStepMode.slip_velocity`: that velocity (3, C) m/s for a chunk of
       contacts, given the half-step state; it may also set the velocity the damping sees
       (``kin.vtr``).

    refmodel.integrate.modes.SteppedMode gives a fixed-step mode items 2 and 4 (its
    outcome is the stepper's run, measured); a new one subclasses it.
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
    """A velocity-Verlet step at ``simulation.timestep`` (refmodel.integrate.stepper)."""

    fixed_step = True

    @abstractmethod
    def half_step(self, particles: Particles, dt: float) -> ParticleColumns | None:
        """Item 5 of the contract."""

    def slip_velocity(self, group: Group, half: ParticleColumns, kin: Kinematics) -> Array:
        """Item 6 of the contract; asked only where :meth:`half_step` gave a state, so a
        mode that takes none keeps this default, the force evaluation's own ``vtr``."""
        return kin.vtr
