"""Reference implementation of the DEM contact model ``tangential history/attrition``.

Pure NumPy, reproducing LIGGGHTS 3.8's formulas and order of operations. The data
flow is: case file (:mod:`refmodel.case`) -> arrays (:mod:`refmodel.scene`) ->
active stages (:mod:`refmodel.pipeline`) -> velocity Verlet
(:mod:`refmodel.integrate`) -> outputs (:mod:`refmodel.output`).
"""

__version__ = "0.1.0"
