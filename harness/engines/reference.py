"""The reference model as an engine: refmodel, which runs every case the validator accepts."""

from __future__ import annotations

from dataclasses import dataclass

from refmodel.case.model import Case
from refmodel.study.accuracy import REFERENCE


@dataclass(frozen=True)
class ReferenceEngine:
    """refmodel: the model's equations, for every case the validator accepts."""

    name: str = REFERENCE
    summary: str = "the reference model (refmodel)"

    def not_runnable(self, case: Case) -> str | None:
        """None: every valid case is one the reference can compute."""
        return None
