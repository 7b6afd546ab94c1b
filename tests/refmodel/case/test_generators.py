"""Particle blocks: the generators are deterministic, a random packing has no overlap
and keeps to its box, diameters, types and velocities, a lattice has the sites its box
holds, and a bad block is refused with a message naming the field and the reason."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from refmodel.case.bodies import Particle, ParticleBlock
from refmodel.case.errors import CaseError
from refmodel.case.files import parse_case

Array = NDArray[np.float64]

RANDOM: dict[str, Any] = {
    "kind": "random",
    "lo": [0.0, 0.0, 0.0],
    "hi": [0.03, 0.03, 0.03],
    "count": 2000,
    "diameter_range": [0.0015, 0.002],
    "density": 2500.0,
    "types": {"1": 0.3, "2": 0.7},
    "seed": 5,
    "velocity": [0.1, -0.2, 0.3],
    "velocity_spread": 0.05,
}

LATTICE: dict[str, Any] = {
    "kind": "lattice",
    "lo": [0.0, 0.0, 0.0],
    "hi": [0.0105, 0.0083, 0.0061],
    "spacing": 0.0025,
    "diameter": 0.002,
    "density": 2500.0,
    "type": 1,
}

# A scene around one block; materials 1 and 2 so that RANDOM's types exist.
SCENE: dict[str, Any] = {
    "name": "blocks",
    "simulation": {"timestep": 1.0e-5, "duration": 1.0e-4},
    "materials": {
        "1": {"youngsModulus": 5.0e6, "poissonsRatio": 0.45},
        "2": {"youngsModulus": 2.0e7, "poissonsRatio": 0.3},
    },
    "interactions": {
        pair: {
            "coefficientRestitution": 0.5,
            "coefficientFriction": 0.5,
            "abrasiveWearSeverity": 1.0e-3,
            "erosiveWearSeverity": 1.0e-7,
        }
        for pair in ("1-1", "1-2", "2-2")
    },
    "particle_blocks": [LATTICE],
}


def _block(base: dict[str, Any], **changes: Any) -> ParticleBlock:
    return ParticleBlock.model_validate(_with(base, **changes))


def _arrays(particles: list[Particle]) -> dict[str, NDArray[Any]]:
    return {
        "position": np.array([p.position for p in particles]),
        "diameter": np.array([p.diameter for p in particles]),
        "type": np.array([p.type for p in particles]),
        "velocity": np.array([p.velocity for p in particles]),
    }


# -- determinism -------------------------------------------------------------------------


@pytest.mark.parametrize("base", [RANDOM, LATTICE], ids=["random", "lattice"])
def test_same_block_gives_the_same_particles(base: dict[str, Any]) -> None:
    first = _arrays(_block(base).particles())
    second = _arrays(_block(base).particles())
    for name in first:
        assert np.array_equal(first[name], second[name]), name


def test_another_seed_gives_other_positions() -> None:
    a = _arrays(_block(RANDOM, count=50, seed=1).particles())["position"]
    b = _arrays(_block(RANDOM, count=50, seed=2).particles())["position"]
    assert a.shape == b.shape
    assert not np.allclose(a, b)


# -- random packing ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def packing() -> dict[str, NDArray[Any]]:
    return _arrays(_block(RANDOM).particles())


def test_random_packing_has_the_count(packing: dict[str, NDArray[Any]]) -> None:
    assert len(packing["diameter"]) == RANDOM["count"]


def test_random_packing_has_no_overlap(packing: dict[str, NDArray[Any]]) -> None:
    x, r = packing["position"], 0.5 * packing["diameter"]
    pairs = cKDTree(x).query_pairs(2.0 * float(r.max()), output_type="ndarray")
    assert len(pairs) > 100  # the packing is dense enough for the check to bite
    a, b = pairs[:, 0], pairs[:, 1]
    gap = np.linalg.norm(x[a] - x[b], axis=1) - r[a] - r[b]
    assert gap.min() >= 0.0


def test_random_packing_stays_in_its_box(packing: dict[str, NDArray[Any]]) -> None:
    x, r = packing["position"], 0.5 * packing["diameter"][:, None]
    assert np.all(x - r >= np.array(RANDOM["lo"]))
    assert np.all(x + r <= np.array(RANDOM["hi"]))


def test_random_packing_diameters_in_range(packing: dict[str, NDArray[Any]]) -> None:
    d = packing["diameter"]
    smallest, largest = RANDOM["diameter_range"]
    assert np.all((d >= smallest) & (d <= largest))
    assert len(np.unique(d)) > 1000  # drawn, not one value


def test_random_packing_type_fractions(packing: dict[str, NDArray[Any]]) -> None:
    types, n = packing["type"], len(packing["type"])
    assert set(np.unique(types)) == {1, 2}
    for key, fraction in RANDOM["types"].items():
        count = np.count_nonzero(types == int(key))
        sigma = math.sqrt(n * fraction * (1.0 - fraction))
        assert abs(count - n * fraction) <= 3.0 * sigma, (key, count)


def test_random_packing_velocities_within_the_spread(packing: dict[str, NDArray[Any]]) -> None:
    v = packing["velocity"]
    deviation = v - np.array(RANDOM["velocity"])
    spread = RANDOM["velocity_spread"]
    assert np.all(np.abs(deviation) <= spread)
    assert np.all(deviation.std(axis=0) > 0.4 * spread)  # spread on every axis


def test_no_spread_gives_the_block_velocity() -> None:
    v = _arrays(_block(RANDOM, count=20, velocity_spread=0.0).particles())["velocity"]
    assert np.all(v == np.array(RANDOM["velocity"]))


# -- lattice -----------------------------------------------------------------------------


def _sites_per_axis(lo: list[float], hi: list[float], spacing: float, d: float) -> list[int]:
    """Centres from lo + d/2 to hi - d/2 in steps of spacing."""
    return [math.floor((h - low - d) / spacing) + 1 for low, h in zip(lo, hi, strict=True)]


def test_lattice_has_the_sites_its_box_holds() -> None:
    particles = _arrays(_block(LATTICE).particles())
    per_axis = _sites_per_axis(
        LATTICE["lo"], LATTICE["hi"], LATTICE["spacing"], LATTICE["diameter"]
    )
    assert per_axis == [4, 3, 2]  # the box is not at a rounding edge
    assert len(particles["diameter"]) == math.prod(per_axis)
    x, r = particles["position"], 0.5 * particles["diameter"][:, None]
    assert np.all(x - r >= np.array(LATTICE["lo"]) - 1e-15)
    assert np.all(x + r <= np.array(LATTICE["hi"]) + 1e-15)
    assert np.all(particles["diameter"] == LATTICE["diameter"])
    assert np.all(particles["type"] == 1)


def test_lattice_neighbours_are_spacing_apart() -> None:
    x = _arrays(_block(LATTICE).particles())["position"]
    distance, _ = cKDTree(x).query(x, k=2)
    np.testing.assert_allclose(distance[:, 1], LATTICE["spacing"], rtol=1e-12)
    # every site has a neighbour along each axis where the box holds more than one
    steps = {
        tuple(np.round((x[b] - x[a]) / LATTICE["spacing"]).astype(int))
        for a, b in cKDTree(x).query_pairs(1.01 * LATTICE["spacing"])
    }
    assert {tuple(abs(c) for c in s) for s in steps} == {(1, 0, 0), (0, 1, 0), (0, 0, 1)}


def test_lattice_count_takes_the_first_sites() -> None:
    full = _arrays(_block(LATTICE).particles())["position"]
    first = _arrays(_block(LATTICE, count=5).particles())["position"]
    assert np.array_equal(first, full[:5])


def test_bodies_are_explicit_particles_then_blocks() -> None:
    data = copy.deepcopy(SCENE)
    explicit = [
        {"type": 2, "diameter": 0.001, "density": 1000.0, "position": [1.0, 1.0, 1.0]},
        {"type": 1, "diameter": 0.001, "density": 1000.0, "position": [2.0, 2.0, 2.0]},
    ]
    second = {**copy.deepcopy(RANDOM), "count": 7, "lo": [0.1, 0.1, 0.1], "hi": [0.13, 0.13, 0.13]}
    data["particles"] = explicit
    data["particle_blocks"] = [LATTICE, second]
    case = parse_case(data)
    lattice = _block(LATTICE).particles()
    random = _block(second).particles()
    bodies = case.bodies
    assert len(bodies) == 2 + len(lattice) + len(random)
    assert [b.position for b in bodies[:2]] == [tuple(p["position"]) for p in explicit]
    assert [b.position for b in bodies[2 : 2 + len(lattice)]] == [p.position for p in lattice]
    assert [b.position for b in bodies[2 + len(lattice) :]] == [p.position for p in random]
    assert case.label(1) == "particles[1]"
    assert case.label(2) == "particle_blocks[0] (its particle 0)"
    assert case.label(2 + len(lattice) + 3) == "particle_blocks[1] (its particle 3)"


# -- errors ------------------------------------------------------------------------------


def _with(base: dict[str, Any], **changes: Any) -> dict[str, Any]:
    """A block: ``base`` with ``changes``, a value None deleting the key."""
    data = {**copy.deepcopy(base), **changes}
    return {k: v for k, v in data.items() if v is not None}


def _error(block: dict[str, Any] | None = None, **scene_changes: Any) -> str:
    """The message of the CaseError for SCENE with its block replaced by ``block`` and
    its top-level keys changed, without the source prefix."""
    data = copy.deepcopy(SCENE)
    if block is not None:
        data["particle_blocks"] = [block]
    data.update(scene_changes)
    with pytest.raises(CaseError) as err:
        parse_case(data, "scene.toml")
    message = str(err.value)
    assert message.startswith("scene.toml: ")
    return message.removeprefix("scene.toml: ")


def test_scene_around_the_blocks_is_valid() -> None:
    assert len(parse_case(copy.deepcopy(SCENE)).bodies) == 24


def test_random_block_without_count() -> None:
    message = _error(_with(RANDOM, count=None))
    assert message.startswith("particle_blocks[0]")
    assert "needs count" in message


def test_count_larger_than_the_box_holds() -> None:
    message = _error(_with(RANDOM, count=100_000))
    assert message.startswith("particle_blocks[0]")
    assert "count 100000" in message and "does not fit" in message


def test_lattice_count_larger_than_the_sites() -> None:
    message = _error(_with(LATTICE, count=25))
    assert message.startswith("particle_blocks[0]")
    assert "count 25" in message and "24 lattice sites" in message


def test_both_diameter_and_diameter_range() -> None:
    message = _error(_with(LATTICE, diameter_range=[0.001, 0.002]))
    assert message.startswith("particle_blocks[0]")
    assert "exactly one of diameter and diameter_range" in message


def test_neither_type_nor_types() -> None:
    message = _error(_with(LATTICE, type=None))
    assert message.startswith("particle_blocks[0]")
    assert "exactly one of type and types" in message


def test_types_fractions_not_adding_up_to_one() -> None:
    message = _error(_with(LATTICE, type=None, types={"1": 0.5, "2": 0.4}))
    assert message.startswith("particle_blocks[0]")
    assert "types" in message and "add up to 1" in message


def test_spacing_below_the_diameter() -> None:
    message = _error(_with(LATTICE, spacing=0.001))
    assert message.startswith("particle_blocks[0]")
    assert "spacing 0.001 m is below the largest diameter 0.002 m" in message


def test_hi_not_above_lo() -> None:
    message = _error(_with(LATTICE, hi=[0.0105, 0.0, 0.0061]))
    assert message.startswith("particle_blocks[0]")
    assert "hi must exceed lo" in message


def test_ids_on_explicit_particles_with_blocks() -> None:
    particle = {
        "id": 1,
        "type": 1,
        "diameter": 0.001,
        "density": 1000.0,
        "position": [1.0, 1.0, 1.0],
    }
    message = _error(particles=[particle])
    assert message.startswith("particles")
    assert "ids cannot be given together with particle_blocks" in message


def test_generated_particle_overlapping_an_explicit_one() -> None:
    site = _block(LATTICE).particles()[3].position
    particle = {"type": 1, "diameter": 0.002, "density": 1000.0, "position": list(site)}
    message = _error(particles=[particle])
    # located at the block, naming its sphere
    assert message.startswith("particle_blocks[0]: its particle 3: overlaps particles[0] by ")


def test_block_type_without_material() -> None:
    message = _error(_with(LATTICE, type=3))
    assert message == "particle_blocks[0].type: its particle 0: type 3 has no [materials] entry"
    message = _error(_with(LATTICE, type=None, types={"1": 0.5, "3": 0.5}))
    assert message.startswith("particle_blocks[0]: its particle ")
    assert message.endswith(": type 3 has no [materials] entry")
