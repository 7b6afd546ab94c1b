"""The high-accuracy ("converged") mode: the continuous model that the fixed-step code
discretises, solved to a tolerance for a two-body scene. Units: SI.

A two-body scene is one or two particles in which only one pair of bodies (particle
and plane wall, or particle and particle) ever touches; other walls may exist if they
are never touched. Contacts of that pair may repeat (a ball bouncing under gravity).
Free flight between contacts is exact; each contact is integrated with
``scipy.integrate.solve_ivp`` between events (its end, stick/slip switches, F_n's
sign, F_n,min, a cap), and the wear is granted by the stepper's accounting.

Bottom to top: ``refusal`` (the cases it does not solve), ``flight`` (the bodies that
may touch, and free flight), ``ode`` (one contact's right-hand side and event
quantities on Python floats, and the history model and the mass and size change in
the limit dt -> 0 they implement), ``record`` (the first contact's record, the run's
wear, the outcome), ``events`` (what solve_ivp watches in a contact), ``contact`` (one
contact, segment by segment, with its wear) and ``solve`` (the run: :func:`converged`,
:func:`converged_bodies`). Each module's docstring holds its part of the derivation.
"""

from refmodel.integrate.converged.flight import Candidate, Flight
from refmodel.integrate.converged.ode import ContactODE
from refmodel.integrate.converged.refusal import UnsupportedCase, refusal
from refmodel.integrate.converged.solve import METHODS, converged, converged_bodies

__all__ = [
    "METHODS",
    "Candidate",
    "ContactODE",
    "Flight",
    "UnsupportedCase",
    "converged",
    "converged_bodies",
    "refusal",
]
