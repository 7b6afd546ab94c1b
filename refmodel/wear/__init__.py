"""Wear: the laws of ``tangential history/attrition`` (``laws``: erosion, abrasion and the
limits on them, also the batch kernel of ``POST /v1/wear``) and the per-particle
accounting (``accounting``: what a particle may still lose, its totals, its coating,
mass and size as attrition takes them)."""
