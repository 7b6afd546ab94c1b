"""The small-scene benchmark's cases (bench/small_step.py): every bundled one- or
two-body case, with every wear stage on."""

from __future__ import annotations

from bench.small_step import small_cases
from refmodel.case.files import bundled_cases, load_case
from refmodel.case.pipeline import compile_pipeline

EVERY = ("erosion", "abrasion", "attrition_limit", "mass_change", "size_change", "heating")


def test_every_small_case_runs_every_wear_stage() -> None:
    cases = small_cases()
    small = [c.name for c in map(load_case, bundled_cases()) if len(c.bodies) <= 2]
    assert [c.name for c in cases] == small
    for case in cases:
        pipe = compile_pipeline(case)
        assert all(pipe.active(stage) for stage in EVERY), (case.name, pipe.effects)
        s = case.contact.settings
        assert s.on("use_velocity_limit") and s.on("use_force_limit")
        assert s.on("output_attrition_separate")
