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
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from refmodel.case.scene import Scene
from refmodel.contact import kinematics
from refmodel.integrate.converged.flight import Candidate, Flight
from refmodel.integrate.converged.ode import STICK, ContactODE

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
        *,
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


@dataclass(frozen=True)
class Watch:
    """The events of one contact. solve_ivp is given them in the order of
    :meth:`active`, and where two terminal events fire at one time the first wins."""

    #: the overlap back to 0 (terminal)
    end: Event
    #: v_n = 0, where the overlap is largest (not terminal)
    turn: Event
    #: k_t|s| - mu|F_n| rising through 0: stick to slip
    slide: Event
    #: vtr.e - dc/dt falling through 0: slip to stick
    stick: Event
    #: watched in either mode: end, turn, then F_n's sign, F_n,min, the cap, the others
    common: list[Event]

    @property
    def all(self) -> list[Event]:
        return self.common + [self.slide, self.stick]

    def active(self, mode: int) -> list[Event]:
        """The events watched in ``mode`` (STICK or SLIP)."""
        return self.common + [self.slide if mode == STICK else self.stick]


def watch(
    scene: Scene, flight: Flight, ode: ContactODE, cand: Candidate, others: list[Candidate]
) -> Watch:
    """The events of the contact of ``cand`` that just began in state ``flight``;
    ``others``: the other candidates, whose touch is refused."""

    def q(k: int) -> Callable[[float, Array], float]:
        return lambda tt, yy: ode.quantity(yy, k)

    end = Event("end", q(1), -1.0)
    slide = Event("slide", q(4), 1.0)
    stick = Event("stick", q(5), -1.0)
    turn = Event("turn", q(2), 1.0, terminal=False)
    common = [end, turn]
    if ode.gn1 != 0.0:
        common += [Event("fn_down", q(3), -1.0), Event("fn_up", q(3), 1.0)]
    fmin = ode.force_limit
    if fmin is not None and ode.a_a > 0.0:

        def fgap(tt: float, yy: Array) -> float:
            return abs(ode.quantity(yy, 3)) - fmin

        common += [Event("fmin_down", fgap, -1.0), Event("fmin_up", fgap, 1.0)]
    if ode.changes:  # mass and size stop changing at a cap: a kink in the motion
        common.append(Event("cap", lambda tt, yy: ode.cap_gap(yy), 1.0))
    for c in others:
        common.append(Event("other", gap_fun(scene, flight, ode, c, cand), -1.0))
    out = Watch(end=end, turn=turn, slide=slide, stick=stick, common=common)
    for ev in out.all:  # the contact just began: these quantities start at their zero
        ev.t0, ev.past = 0.0, ev is not turn and ev.name != "other"
    return out
