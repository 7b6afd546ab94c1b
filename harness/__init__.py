"""The cross-check of production DEM codes against the reference model (refmodel).

A case runs in a production engine (LIGGGHTS 3.8 stock or with the add-on
``history/attrition``, LAMMPS' ``pair_style granular``, or any program speaking the
exec protocol) and in refmodel, in the engine's dialect of the contact model, and the
two are compared sample by sample (docs/harness.md). The wings (docs/architecture.md):
``engines`` (the engines, how their programs are run, what their runs give),
``check`` (``attrition check``: a case, ensembles, sweeps, reports), ``codes`` (how two
codes differ), ``fuzz`` (random scenes) and ``cli`` (the commands).

At the top level, what a notebook or a script outside the kit needs:

- :func:`engine_binary`: a production engine by name and its program, or None (said
  plainly) where it is not installed; an error with ``REQUIRE_LIGGGHTS=1``;
  :func:`production_engine`: the engine called so;
- :func:`check_case`, :func:`check_ensemble`: a case, or many small ones in one engine
  process (:func:`place` lays them out), against the reference; :func:`mechanics_case`,
  :func:`tolerance`, :data:`ASSEMBLY_HORIZON`: what the comparison compares and how close;
- :func:`dumped_column`: a quantity of one frame of an engine's run;
- :func:`liggghts_runner`: a LIGGGHTS engine as a runner of ``refmodel.accuracy.sweep``;
- ``codes``: how two codes differ, switch by switch (``attrition codes``).
"""

from harness.check.accuracy import liggghts_runner
from harness.check.compare import ASSEMBLY_HORIZON, check_case, mechanics_case, tolerance
from harness.check.ensemble import check_ensemble, place
from harness.codes import runs as codes
from harness.engines.dumps import dumped_column
from harness.engines.registry import engine_binary, production_engine

__all__ = [
    "ASSEMBLY_HORIZON",
    "check_case",
    "check_ensemble",
    "codes",
    "dumped_column",
    "engine_binary",
    "liggghts_runner",
    "mechanics_case",
    "place",
    "production_engine",
    "tolerance",
]
