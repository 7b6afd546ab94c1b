"""What ``solve_ivp`` watches while it integrates a contact, and the early window's
change of variable. Times are tau, s since the contact start; sigma = tau^(1/4).

The events: the contact's end (overlap back to 0), the stick/slip transitions of the
history model, sign changes of F_n (|F_n| has a kink there), |F_n| = F_n,min under
useForceLimit (the abrasion integrand jumps there), a body's cap (mass and size stop
changing), the gap of every other candidate (a third body touched); all terminal but
one at v_n = 0, which finds the largest overlap.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from refmodel.case.scene import Scene
from refmodel.contact import kinematics
from refmodel.integrate.converged.flight import Candidate, Flight
from refmodel.integrate.converged.ode import ContactODE

Array = NDArray[np.float64]


class Event:
    """An event function ``fun(tau, y)`` for solve_ivp, terminal or not; at t0 it may be
    told it is already past its zero, so a zero it starts on (it just fired, or the
    contact just began) does not fire again."""

    def __init__(
        self,
        name: str,
        fun: Callable[[float, Array], float],
        direction: float,
        terminal: bool = True,
    ) -> None:
        self.name = name
        self.fun = fun
        self.direction = direction
        self.terminal = terminal
        self.t0 = math.nan
        self.past = False

    def __call__(self, t: float, y: Array) -> float:
        if self.past and t == self.t0:
            return self.direction if self.direction != 0.0 else 1.0
        return self.fun(t, y)


def in_sigma(ode: ContactODE) -> Callable[[float, Array], list[float]]:
    """The right-hand side in sigma, tau = sigma^4: dy/dsigma = 4 sigma^3 dy/dtau."""

    def fun(sig: float, yy: Array) -> list[float]:
        j = 4.0 * sig * sig * sig
        return [j * v for v in ode.eval(yy)[0]]

    return fun


class SigmaEvent:
    """An event of a segment run in sigma; at the segment's start it is evaluated at
    exactly its start time (sigma^4 may round differently)."""

    def __init__(self, event: Event, sigma0: float, tau0: float) -> None:
        self.event, self.sigma0, self.tau0 = event, sigma0, tau0
        self.terminal, self.direction = event.terminal, event.direction

    def __call__(self, sig: float, yy: Array) -> float:
        return self.event(self.tau0 if sig == self.sigma0 else sig**4, yy)


def gap_fun(
    scene: Scene, flight: Flight, ode: ContactODE, c: Candidate, cand: Candidate
) -> Callable[[float, Array], float]:
    """The gap (m) of candidate ``c`` at time tau since the contact start and contact
    state y; a particle not in the contact flies freely from its state in ``flight``."""
    p, w = scene.particles, scene.walls

    def position(k: int, tt: float, yy: Array) -> Array:
        if k == cand.i:
            return ode.origin_i + yy[0:3]
        if not cand.is_wall and k == cand.j:
            return ode.origin_j + yy[9:12]
        return flight.position(k, tt)

    def gap(tt: float, yy: Array) -> float:
        xi = position(c.i, tt, yy)
        if c.is_wall:
            axis = int(w.axis[c.wall])
            return float(kinematics.wall_gap(xi[axis], w.offset[c.wall], p.radius[c.i]))
        d = xi - position(c.j, tt, yy)
        return float(np.sqrt(d @ d) - (p.radius[c.i] + p.radius[c.j]))

    return gap
