"""Sweeps: a case and axes; the members are the case with the axes' values applied
(docs/sweeps.md).

Bottom to top: ``errors`` (SweepError), ``values`` (how an axis's values are given),
``paths`` (a path into a case's fields), ``frame`` (the impact frame and its helpers
``impact.speed``, ``impact.angle``, ``impact.spin``) and ``expect`` (a sweep file's
``[[expect]]``); ``spec`` (:class:`Sweep`, its axes and members); ``chunks`` (shards and
running members in chunks) and ``files`` (sweep files, ``--vary``, finding a case or a
sweep by name). What a sweep writes into its folder: ``table`` (sweep.csv's columns and
rows) and ``folder`` (its files' names, reading them back), ``plots`` (the PNGs),
``run`` (a sweep run into its folder, with sweep.json) and ``merge`` (shards joined).
"""
