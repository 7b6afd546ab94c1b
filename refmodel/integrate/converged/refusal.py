"""Which cases the converged mode does not solve, as far as the case itself tells.

Refused before solving (:func:`refusal`): more than two particles, a dialect other than
liggghts, a tangential model without a continuous limit here (``no_history``).
heating_tangential_history is accepted: it changes nothing the outcome reports. What
only solving finds (two bodies touching at once, a second pair touching, a third body
touched during a contact, erosion that shrinks a particle out of touch without end) is
raised as the same :class:`UnsupportedCase` where it is found
(refmodel.integrate.converged.solve and .contact).
"""

from __future__ import annotations

from refmodel.case.errors import CaseError
from refmodel.case.model import Case
from refmodel.contact import registry
from refmodel.contact.dialect import LIGGGHTS


class UnsupportedCase(CaseError):
    """A case the converged mode does not solve; the message names the setting and why."""


def refusal(case: Case) -> str | None:
    """Why the converged mode does not solve ``case`` (the field and the reason), or None
    when it may (a third body touched during the run is found only by solving)."""
    n = len(case.bodies)
    if n > 2:
        return f"particles: the converged mode solves two-body scenes, this case has {n} particles"
    if case.contact.dialect_switches != LIGGGHTS:
        return (
            f"contact.dialect: the converged mode implements the continuous limit of the "
            f"liggghts dialect, not of '{case.contact.dialect}'"
        )
    model = case.contact.tangential_model
    if not model.continuous:
        solved = [name for name, m in registry.TANGENTIAL.items() if m.continuous]
        return (
            f"contact.tangential: the converged mode implements the continuous limit of "
            f"{' and '.join(repr(m) for m in solved)}, not of '{model.name}'"
        )
    return None


def check_supported(case: Case) -> None:
    """Raise UnsupportedCase where :func:`refusal` gives a reason."""
    reason = refusal(case)
    if reason is not None:
        raise UnsupportedCase(f"{case.name}: {reason}")
