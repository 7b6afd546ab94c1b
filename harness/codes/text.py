"""The report's numbers as text: measured values, differences, relative differences
(of LIGGGHTS' value, in per cent) and round-off; and the codes' names in tables."""

from __future__ import annotations

import math

from harness.codes.runs import LAMMPS_ENGINE, LIGGGHTS_ATTRITION, Comparison

#: the codes' names in tables
CODE_LABELS = {LIGGGHTS_ATTRITION: "LIGGGHTS", LAMMPS_ENGINE: "LAMMPS"}


def value_text(v: float) -> str:
    """A measured value: 6 significant digits; "–" where there is none."""
    return "–" if not math.isfinite(v) else f"{v:.6g}"


def diff_text(v: float) -> str:
    """An absolute difference: 3 significant digits, signed; 0 as "0"."""
    if not math.isfinite(v):
        return "–"
    return "0" if v == 0.0 else f"{v:+.3g}"


def percent_text(v: float) -> str:
    """A relative difference in per cent, signed; "–" where it has no meaning (the
    LIGGGHTS value is 0 and the difference is not, or neither run has the outcome)."""
    if not math.isfinite(v):
        return "–"
    return "0" if v == 0.0 else f"{100.0 * v:+.3g} %"


#: a difference at round-off level (Comparison.negligible), in tables
ROUND_OFF_TEXT = "≈0"


def relative_cells(c: Comparison, differences: dict[str, float]) -> dict[str, str]:
    """Each outcome's difference relative to LIGGGHTS as text; round-off as ≈0."""
    rel = c.relative(differences)
    return {
        q: ROUND_OFF_TEXT if c.negligible(q, d) else percent_text(rel[q])
        for q, d in differences.items()
    }
