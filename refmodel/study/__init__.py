"""Studies of the model: closed forms of a case (``closed_forms``), expected values
(``expect``), time-step advice (``advisor``), sweeps over a case's parameters
(the package ``sweep``) and the accuracy study against the
converged mode (``accuracy``, ``accuracy_report``)."""
