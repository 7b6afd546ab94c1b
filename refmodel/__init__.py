"""Reference implementation of the DEM contact model ``tangential history/attrition``.

Pure NumPy, reproducing LIGGGHTS 3.8's formulas and order of operations. The data
flow is: case file (refmodel.case) -> arrays (refmodel.case.scene) -> active stages
(refmodel.case.pipeline) -> velocity Verlet (refmodel.integrate.stepper) -> outputs
(refmodel.integrate.output); docs/architecture.md draws the wings.

What a notebook or a script needs is here, at the top::

    from pathlib import Path

    import refmodel

    case = refmodel.load_case(refmodel.find_case("oblique_pw_45"))
    result = refmodel.run_case(case)  # LIGGGHTS' step
    traced = refmodel.run_case(case, mode=refmodel.SYNCHRONISED, trace=True)
    outcome = refmodel.measure(traced)  # restitution, contact time, wear ...
    exact = refmodel.converged(case)  # the continuous model, to 1e-12
    sweep = refmodel.make_sweep(case, [refmodel.parse_vary("impact.angle=0,30,60")])
    sweep.validate()
    refmodel.run_sweep(sweep, Path(out) / "angles")  # sweep.csv, sweep.json, plots
    xi = refmodel.erosion(2.0, 2500.0, 1e-3, 1e-9)  # one impact: alpha_e u^2 rho d

and the modules of closed forms: ``refmodel.analytic`` (formulas of the physics alone)
and ``refmodel.closed_forms`` (those formulas evaluated for a case).
"""

from refmodel import analytic
from refmodel.case.errors import CaseError
from refmodel.case.files import bundled_cases, load_case, parse_case, with_changes
from refmodel.case.model import Case
from refmodel.contact import dialect, lammps_damping
from refmodel.contact.properties import beta_from_restitution
from refmodel.identity import REFERENCE, __version__
from refmodel.integrate.contract import IntegrationMode
from refmodel.integrate.converged import UnsupportedCase, converged
from refmodel.integrate.ensemble import run_members
from refmodel.integrate.modes import (
    MODES,
    STANDARD,
    SYNCHRONISED,
    Converged,
    fixed_step_mode,
    mode,
)
from refmodel.integrate.outcome import ContactOutcome, measure
from refmodel.integrate.output import summary, write_outputs
from refmodel.integrate.results import Result
from refmodel.integrate.runner import run_case
from refmodel.study import accuracy, advisor, closed_forms
from refmodel.study.sweep.chunks import run_chunks
from refmodel.study.sweep.errors import SweepError
from refmodel.study.sweep.files import SWEEPS_DIR, find_case, load_sweep_file, parse_vary
from refmodel.study.sweep.run import run_sweep
from refmodel.study.sweep.spec import AxisSpec, Sweep, make_sweep
from refmodel.study.sweep.values import Values
from refmodel.wear.laws import abrasion, erosion, wear_contact

__all__ = [
    "AxisSpec",
    "Case",
    "CaseError",
    "ContactOutcome",
    "Converged",
    "IntegrationMode",
    "MODES",
    "REFERENCE",
    "Result",
    "STANDARD",
    "SWEEPS_DIR",
    "SYNCHRONISED",
    "Sweep",
    "SweepError",
    "UnsupportedCase",
    "Values",
    "__version__",
    "abrasion",
    "accuracy",
    "advisor",
    "analytic",
    "beta_from_restitution",
    "bundled_cases",
    "closed_forms",
    "converged",
    "dialect",
    "erosion",
    "find_case",
    "fixed_step_mode",
    "lammps_damping",
    "load_case",
    "load_sweep_file",
    "make_sweep",
    "measure",
    "mode",
    "parse_case",
    "parse_vary",
    "run_case",
    "run_chunks",
    "run_members",
    "run_sweep",
    "summary",
    "wear_contact",
    "with_changes",
    "write_outputs",
]
