"""Advancing a case in time, and what a run gives.

Bottom to top: ``neighbors`` and ``resolution`` (candidate contacts, run-time checks of
the time step), ``results`` (what a run holds), ``groups`` (the touching contacts of one
force evaluation), ``outcome`` (measuring a two-body run), ``contract`` (what an
integration mode provides), ``stepper`` (velocity Verlet in LIGGGHTS 3.8's order, handed
a mode as an object), ``runner`` (a scene run to its result: the loop, its samples and
refusals), ``converged`` (the continuous model solved to a tolerance),
``modes`` (the modes and their registry, above what they register), ``ensemble`` (many
small scenes as one vectorised run) and ``output`` (summary.json, timeseries.csv and
the plot)."""
