"""``attrition fuzz``: random scenes in a production engine against the reference:
drawing them (``draw``), shrinking a disagreement (``shrink``) and the run (``run``)."""
