"""The case: what a scene is, validated (the case format of cases/README.md), and what
the run of it will hold.

Bottom to top: ``fields`` (field types and bounds), ``errors``, ``schema`` (each field's
documentation), ``generate`` (particle generators), ``tables`` (the tables of a case
file: simulation, contact, materials, interactions, globals) and ``bodies`` (its
particles, particle blocks and walls), ``expectations`` (the ``[[expect]]``
vocabulary), ``model`` (:class:`Case` and the checks across its tables), ``files``
(reading and changing cases) and ``writer`` (writing one as TOML), ``outputs`` (which
outputs a case has), ``materials`` (its property tables), ``scene`` (its arrays),
``pipeline`` (the stages it calls for) and ``schema_doc`` (the field tables of
cases/README.md). It imports only refmodel.contact, whose registry validates the model
names.
"""
