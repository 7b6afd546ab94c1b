"""The ``attrition`` command line: run cases, list them, explain their pipeline, advise
on their time step, sweep them over their parameters, cross-check them against
LIGGGHTS, sweep their time step, compare LAMMPS with LIGGGHTS, and serve the HTTP API."""

from __future__ import annotations

import harness.cli
import refmodel.cli
import service.cli
from refmodel.console import Commands

# Commands: every help rendered as written (paragraphs, brackets), as in the packages' apps
app = Commands(add_completion=False, no_args_is_help=True, help=__doc__)
# each package owns its commands; added without a name, they stay top-level commands
# (attrition run, attrition check, attrition serve ...), in this order in the help
for commands in (refmodel.cli.app, harness.cli.app, service.cli.app):
    app.add_typer(commands)


def main() -> None:
    """Entry point of the ``attrition`` console script."""
    app()
