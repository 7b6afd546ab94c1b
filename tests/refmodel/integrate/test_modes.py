"""Integration modes behind one interface (refmodel.integrate.modes)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import approx, run_named, variant

from refmodel.case.scene import Particles
from refmodel.contact.kinematics import ParticleColumns
from refmodel.integrate import modes
from refmodel.integrate.converged import UnsupportedCase
from refmodel.integrate.runner import run_case


@pytest.mark.parametrize("name", sorted(modes.MODES))
def test_every_mode_measures_a_damped_impact(name: str) -> None:
    """The damped Hertz impact of normal_pw through each mode's ``outcome``: the
    restitution asked for (0.7 for the sphere-wall pair), to the mode's accuracy (the
    fixed steps at the case's t_c/2000, the converged mode to its tolerance)."""
    mode = modes.mode(name)
    out, wall = mode.timed_outcome(variant("normal_pw"))
    assert wall > 0.0
    # measured: 1.3e-5 at the fixed steps, 2.7e-12 converged (rtol 1e-12)
    assert out.restitution == approx(0.7, rel=5e-5 if mode.fixed_step else 1e-11)
    assert math.isfinite(out.contact_duration) and out.max_overlap > 0.0


def test_the_registry_answers_by_name_and_kind() -> None:
    assert modes.fixed_step_names() == ["standard", "synchronised"]
    assert modes.mode("converged").fixed_step is False
    with pytest.raises(
        ValueError, match="mode must be one of standard, synchronised, converged, not 'leapfrog'"
    ):
        modes.mode("leapfrog")
    with pytest.raises(
        ValueError, match="mode must be one of standard, synchronised, not 'converged'"
    ):
        modes.fixed_step_mode("converged")


def test_the_converged_mode_refuses_what_it_cannot_solve() -> None:
    converged = modes.mode("converged")
    assert converged.refusal(variant("normal_pw")) is None
    reason = converged.refusal(variant("newtons_cradle"))
    assert reason is not None and reason.startswith("particles: ")
    with pytest.raises(UnsupportedCase, match="newtons_cradle: particles: "):
        converged.outcome(variant("newtons_cradle"))
    no_history = variant(
        "oblique_pw_45", **{"contact.tangential": "no_history", "contact.settings": {}}
    )
    assert "contact.tangential" in (converged.refusal(no_history) or "")


class Relabelled(modes.Standard):
    """A user's mode: the standard step under another name, counting the stepper's calls."""

    name = "relabelled"

    def __init__(self) -> None:
        self.half_steps = 0

    def half_step(self, particles: Particles, dt: float) -> ParticleColumns | None:
        self.half_steps += 1
        return super().half_step(particles, dt)


def test_a_registered_mode_runs_in_the_stepper() -> None:
    modes.register(Relabelled())
    try:
        mode = modes.fixed_step_mode("relabelled")
        assert isinstance(mode, Relabelled)
        mine = run_case(variant("oblique_pw_45"), mode=mode)
        standard = run_named("oblique_pw_45")  # the bundled case, run once for the session
        # the stepper asked the object it was handed, once every step
        assert mode.half_steps == mine.scene.steps
        assert np.array_equal(mine.samples.v, standard.samples.v)
        assert np.array_equal(mine.attrition, standard.attrition)
    finally:
        del modes.MODES["relabelled"]
