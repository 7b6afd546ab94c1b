"""The cross-check of production DEM codes against the reference model (refmodel).

A case runs in a production engine (LIGGGHTS 3.8 stock or with the add-on
``history/attrition``, LAMMPS' ``pair_style granular``, or any program speaking the
exec protocol) and in refmodel, in the engine's dialect of the contact model, and the
two are compared sample by sample (docs/harness.md). The modules hold the parts:
``engines`` (the engines by name and how their programs are found), ``compare``,
``batch`` and ``report`` (``attrition check``), ``accuracy``, ``codes``, ``fuzz``,
``postprocess``, ``sweep_check`` and ``cli`` (the commands).

At the top level only what a reader outside the kit needs:

- :func:`engine_binary`: a production engine by name and its program, or None (said
  plainly) where it is not installed; an error with ``REQUIRE_LIGGGHTS=1``.
"""

from harness.engines.registry import engine_binary

__all__ = ["engine_binary"]
