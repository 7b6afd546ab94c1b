"""Assemblies of many bodies: conservation laws, no energy gain, bounded and monotone
attrition, determinism, erosion once per contact across neighbour-list rebuilds, and
the neighbour-list code against the every-pair code. Expectations come from physics
(momentum, energy, the trajectory itself), never from the model's stored output."""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
import pytest
from conftest import (
    FEW_BODIES,
    approx,
    free_flight_contact,
    mechanical_energy,
    run_named,
    variant,
)
from numpy.typing import NDArray

from refmodel import analytic
from refmodel.case.fields import sphere_mass
from refmodel.case.files import parse_case
from refmodel.integrate.results import Result
from refmodel.integrate.runner import run_case

SETTINGS = "contact.settings."

# Assembly runs shared by several tests (once per test process): the changes only
# sample more often, or shorten a long run.
SCENES: dict[str, dict[str, Any]] = {
    "bed_settling": {"simulation.duration": 0.05, "simulation.output_every": 50},
    "colliding_cloud": {"simulation.output_every": 20},
    "stream_on_layer": {"simulation.output_every": 50},
}


@functools.cache
def _scene(name: str) -> Result:
    if name not in SCENES:
        return run_named(name)
    return run_case(variant(name, **SCENES[name]))


# -- 1. linear momentum: the [[expect]] entries of colliding_cloud and newtons_cradle

# -- 2. no energy gain -------------------------------------------------------------------


@pytest.mark.parametrize(
    "name", ["bed_settling", "colliding_cloud", "stream_on_layer", "newtons_cradle"]
)
def test_no_energy_gain_in_dissipative_assemblies(name: str) -> None:
    result = _scene(name)
    energies = np.array([mechanical_energy(result, n) for n in range(len(result.samples.step))])
    e0 = energies[0]
    assert len(energies) > 10
    assert np.all(energies <= e0 + 1e-9 * abs(e0)), (energies.max() - e0) / abs(e0)
    assert energies[-1] < e0  # and the contacts did dissipate


# -- 3. attrition monotone and bounded ---------------------------------------------------


@pytest.mark.parametrize("name", ["stream_on_layer", "bed_settling"])
def test_attrition_is_monotone_and_bounded_for_every_particle(name: str) -> None:
    result = _scene(name)
    a = np.asarray(result.samples.attrition)  # (samples, particles)
    assert np.all(np.diff(a, axis=0) >= 0.0)
    assert np.all(a >= 0.0) and np.all(a <= 1.0)  # no particle loses more than itself
    assert np.count_nonzero(a[-1]) > result.scene.particles.n // 2  # most did wear
    # the split adds up to the total (outputAttritionSeparate on)
    np.testing.assert_allclose(result.erosive + result.abrasive, result.attrition, rtol=1e-9)
    assert np.any(result.erosive > 0.0) and np.any(result.abrasive > 0.0)


@pytest.mark.rule("R6")
def test_attrition_limit_in_an_assembly_caps_every_particle_exactly() -> None:
    limit = 2.0e-6
    case = variant(
        "stream_on_layer",
        **{
            SETTINGS + "useAttritionLimit": "on",
            "materials.1.attritionLimit": limit,
            "materials.2.attritionLimit": limit / 2,
            "simulation.duration": 0.01,  # the stream hits the layer after 3 ms
        },
    )
    result = run_case(case)
    p = result.scene.particles
    cap = np.where(p.type == 0, limit, limit / 2)
    a = np.asarray(result.samples.attrition)
    assert np.all(np.diff(a, axis=0) >= 0.0)
    assert np.all(a <= cap)
    reached = result.attrition == cap
    for t in (0, 1):  # some particles of each type reach their type's limit exactly
        assert np.any(reached[p.type == t])


# -- 4. determinism ----------------------------------------------------------------------


def test_same_case_twice_gives_bit_identical_samples() -> None:
    case = variant("stream_on_layer", **{"simulation.duration": 0.01})
    first, second = run_case(case), run_case(case)
    assert len(first.impacts) > 0 and first.neighbor_builds > 1
    for name in ("x", "v", "omega", "attrition"):
        a, b = getattr(first.samples, name), getattr(second.samples, name)
        assert len(a) == len(b)
        assert all(np.array_equal(u, w) for u, w in zip(a, b, strict=True)), name
    assert np.array_equal(first.impacts.u, second.impacts.u)


# -- 5. a contact that opens and closes again erodes again --------------------------------


def _bouncing_ball() -> dict[str, Any]:
    """A 10 mm sphere thrown down at 0.2 m/s onto a floor from just above it, e = 0.9;
    it bounces five times in 0.15 s."""
    diameter = 0.01
    return {
        "name": "bouncing_ball",
        "simulation": {
            "timestep": 1.5e-5,
            "duration": 0.15,
            "gravity": [0.0, 0.0, -9.81],
            "output_every": 1,
        },
        "materials": {"1": {"youngsModulus": 5.0e6, "poissonsRatio": 0.45}},
        "interactions": {
            "1-1": {
                "coefficientRestitution": 0.9,
                "coefficientFriction": 0.3,
                "abrasiveWearSeverity": 0.0,
                "erosiveWearSeverity": 1.0e-7,
            }
        },
        "particles": [
            {
                "type": 1,
                "diameter": diameter,
                "density": 2500.0,
                "position": [0.0, 0.0, diameter / 2 + 1.0e-4],
                "velocity": [0.0, 0.0, -0.2],
            }
        ],
        "walls": [{"type": 1, "plane": "zplane", "offset": 0.0}],
    }


@pytest.mark.rule("R1")
@pytest.mark.parametrize("neighbors", ["auto", "list"])
def test_each_bounce_of_a_ball_erodes_once(neighbors: str) -> None:
    """Each bounce is a new contact and erodes once, with u the speed the model sees:
    at the first, the fall from the initial state (free flight, step 33); at each, the
    half-step velocity of its first step, v_z of the last step in flight less the half
    kick of gravity, g dt / 2."""
    case = parse_case(_bouncing_ball())
    result = run_case(case, neighbors=neighbors)
    s = result.samples
    assert s.step == list(range(result.scene.steps + 1))  # every step recorded
    vz = np.array([v[0, 2] for v in s.v])
    z = np.array([x[0, 2] for x in s.x])
    r = result.scene.particles.radius[0]
    assert z[-1] > r  # the run ends in flight, not inside a contact
    bounces = int(np.count_nonzero((vz[:-1] < 0.0) & (vz[1:] > 0.0)))
    assert bounces == 5
    impacts = result.impacts
    assert len(impacts) == bounces
    assert np.all(impacts.i == 0) and np.all(impacts.j == -1) and np.all(impacts.wall == 0)
    first = free_flight_contact(case)
    assert impacts.step[0] == first.step == 33
    dt, g = case.simulation.timestep, 9.81
    assert np.all(z[impacts.step - 1] > r)  # the step before was still in flight
    approach = -vz[impacts.step - 1] + 0.5 * g * dt
    assert approach[0] == approx(first.u, rel=1e-12)
    np.testing.assert_allclose(impacts.u, approach, rtol=1e-12, atol=0.0)
    assert np.all(np.diff(impacts.u) < 0.0)  # each bounce slower than the last
    expected = [analytic.erosion_normal_impact(1.0e-7, u, 2500.0, 0.01) for u in approach]
    np.testing.assert_allclose(impacts.xi_i, expected, rtol=1e-12, atol=0.0)
    assert result.erosive[0] == approx(math.fsum(expected), rel=1e-12)


# -- 6. a contact that persists across rebuilds erodes once -------------------------------


@pytest.mark.rule("R1")
@pytest.mark.parametrize("neighbors", ["auto", "list"])
def test_a_rolling_contact_across_many_rebuilds_erodes_once(neighbors: str) -> None:
    # still sliding at 0.03 s (the slip lasts 2 v0 / (7 mu g) = 0.049 s)
    erodes = {"interactions.1-1.erosiveWearSeverity": 1.0e-7, "simulation.duration": 0.03}
    tiny = run_case(
        variant("slide_to_roll", **erodes, **{"simulation.skin": 1.0e-7}), neighbors=neighbors
    )
    s, r = tiny.samples, tiny.scene.particles.radius[0]
    assert tiny.neighbor_builds > 20
    assert all(x[0, 2] < r for x in s.x)  # in contact with the floor throughout
    assert len(tiny.impacts) == 1
    default = run_case(variant("slide_to_roll", **erodes), neighbors=neighbors)
    assert default.neighbor_builds < tiny.neighbor_builds
    np.testing.assert_allclose(tiny.attrition, default.attrition, rtol=1e-12, atol=0.0)
    assert tiny.attrition[0] > 0.0


@pytest.mark.rule("R1")
@pytest.mark.parametrize("neighbors", ["auto", "list"])
def test_a_pressed_pair_across_many_rebuilds_erodes_once(neighbors: str) -> None:
    erodes = {"interactions.1-1.erosiveWearSeverity": 1.0e-7}
    tiny = run_case(
        variant("pressed_sliding_pair", **erodes, **{"simulation.skin": 1.0e-7}),
        neighbors=neighbors,
    )
    assert tiny.neighbor_builds > 20
    r = tiny.scene.particles.radius
    # the pair touches in every sample
    assert all(np.linalg.norm(x[0] - x[1]) < r[0] + r[1] for x in tiny.samples.x)
    assert np.count_nonzero(tiny.impacts.j >= 0) == 1
    assert np.count_nonzero(tiny.impacts.wall >= 0) == 1  # the lower sphere on the floor
    default = run_case(variant("pressed_sliding_pair", **erodes), neighbors=neighbors)
    np.testing.assert_allclose(tiny.attrition, default.attrition, rtol=1e-12, atol=0.0)


# -- 7. the neighbour-list code agrees with the every-pair code ---------------------------


def _agree(reference: list[NDArray[np.float64]], other: list[NDArray[np.float64]]) -> bool:
    a, b = np.asarray(reference), np.asarray(other)
    scale = float(np.max(np.abs(a))) if a.size else 0.0
    return a.shape == b.shape and bool(np.max(np.abs(a - b), initial=0.0) <= 1e-12 * scale)


#: The sliding cases touch from the first step on and run 6000 steps; their first 2000
#: go through every code path (the impact cases need their 3000 steps in full).
MAX_STEPS = 3000
SLIDING_STEPS = 2000


@pytest.mark.parametrize("name", FEW_BODIES)
def test_neighbor_list_agrees_with_every_pair_on_few_bodies(name: str) -> None:
    """The every-pair run against neighbour-list runs with the default skin and with a
    small one that rebuilds the list nearly every step. (No pair of these scenes parts
    and touches again, so the skin does not change the physics; see docs/model.md,
    "Contact history".)"""
    sim = variant(name).simulation
    steps = sim.steps if sim.steps <= MAX_STEPS else SLIDING_STEPS
    short = {"simulation.duration": steps * sim.timestep}
    every_pair = run_case(variant(name, **short), neighbors="all")
    listed = run_case(variant(name, **short), neighbors="list")
    rebuilt = run_case(variant(name, **short, **{"simulation.skin": 1.0e-6}), neighbors="list")
    assert rebuilt.neighbor_builds > 20  # the small skin forced rebuilds
    for other in (listed, rebuilt):
        for q in ("x", "v", "omega", "attrition"):
            assert _agree(getattr(every_pair.samples, q), getattr(other.samples, q)), q
        assert np.array_equal(every_pair.impacts.step, other.impacts.step)


def test_few_body_cases_are_bundled() -> None:
    assert len(FEW_BODIES) >= 10


# -- 8. Newton's cradle ------------------------------------------------------------------


def test_newtons_cradle_passes_the_momentum_down_the_line() -> None:
    result = _scene("newtons_cradle")
    case = result.scene.case
    x0 = np.array([b.position for b in case.bodies])
    striker, last = int(np.argmin(x0[:, 0])), int(np.argmax(x0[:, 0]))
    m = np.array([sphere_mass(b.diameter, b.density) for b in case.bodies])
    v_striker = np.array(case.bodies[striker].velocity)
    p0 = m[striker] * np.linalg.norm(v_striker)
    v = result.scene.particles.v
    assert m[last] * v[last, 0] > 0.8 * p0
    assert np.linalg.norm(v[striker]) < 0.1 * np.linalg.norm(v_striker)
    # every neighbouring pair of the line touched once and eroded once
    pair = result.impacts.j >= 0
    assert np.count_nonzero(pair) == 5
    order = np.argsort(x0[:, 0])
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    touched = {
        tuple(sorted((int(rank[i]), int(rank[j]))))
        for i, j in zip(result.impacts.i[pair], result.impacts.j[pair], strict=True)
    }
    assert touched == {(k, k + 1) for k in range(5)}
