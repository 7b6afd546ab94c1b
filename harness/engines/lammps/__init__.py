"""The LAMMPS engine: Debian's ``lammps`` (29 Sep 2021, update 2) with ``pair_style
granular`` and ``fix wall/gran granular``, checked against the reference in its lammps
dialect (docs/harness.md, "LAMMPS").

- :mod:`.script`: the input writer (data file and input script of a validated case),
  and what LAMMPS cannot express (:func:`.script.unsupported`);
- :mod:`.coefficients`: the coefficients of a case's contacts in LAMMPS' keywords, and
  what LAMMPS' input cannot express of a case (:func:`.coefficients.lammps_unsupported`);
- :mod:`.contacts`: LAMMPS' contacts of every step (a binary dump of every atom and the
  wall fixes' contacts) as the records harness.engines.postprocess turns into wear;
- :mod:`.engine`: finding ``lmp``, running it, reading its dumps, and the engine object
  that ``attrition check --engine lammps`` uses (the wear post-processed where it can be).
"""
