"""The ``attrition`` command line: one entry point for the commands of refmodel, harness
and service (:mod:`attrition.cli`)."""
