"""LIGGGHTS 3.8 as an engine: its own bounds (``limits``), the input writer (``script``)
and the engines ``liggghts`` and ``liggghts-attrition`` (``engine``); the C++ add-on
that gives Debian's LIGGGHTS ``history/attrition`` is in ``addon/``."""
