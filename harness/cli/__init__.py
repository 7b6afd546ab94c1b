"""The harness's commands of ``attrition``, a module each: ``check`` (a production engine
against the reference, sample by sample), ``accuracy`` (the time-step sweep, in any
engine), ``codes`` (how LAMMPS and LIGGGHTS differ, switch by switch), ``fuzz`` (random
scenes against the reference) and ``postprocess`` (wear from a code's contact records);
attrition/cli.py joins them with the other packages' commands."""

from __future__ import annotations

from harness.cli.accuracy import accuracy_command
from harness.cli.check import check_command
from harness.cli.codes import codes_command
from harness.cli.fuzz import fuzz_command
from harness.cli.postprocess import postprocess_command
from refmodel.console import Commands

app = Commands()
# in this order in the help
app.command("check")(check_command)
app.command("accuracy")(accuracy_command)
app.command("codes")(codes_command)
app.command("fuzz")(fuzz_command)
app.command("postprocess")(postprocess_command)
