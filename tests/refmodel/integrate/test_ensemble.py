"""Ensembles (refmodel.integrate.ensemble): each member of a vectorised run equals the same case
run alone, to the last bit, whatever the other members are."""

from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Any

import numpy as np
import pytest
from conftest import variant

from refmodel.case.errors import CaseError
from refmodel.case.model import Case
from refmodel.integrate.ensemble import MemberResult, combine, ensemble_key, run_alone, run_members
from refmodel.integrate.modes import SYNCHRONISED

#: the bases of the random members: sphere-wall and two-sphere, with and without
#: every wear stage, size and mass change, heating and a coating species
BASES = (
    "oblique_pp_30",
    "oblique_pw_45",
    "chung_ooi_4_alumina_oblique",
    "species_mass_size",
    "heating_sliding",
    "headon_pp_damped",
)


def _bits(value: Any) -> bytes:
    return np.asarray(value, dtype=float).tobytes()


def assert_same(got: MemberResult, alone: MemberResult) -> None:
    """Every array and every outcome field equal bit for bit (signed zeros and nans too)."""
    for f in dataclasses.fields(MemberResult):
        a, b = getattr(got, f.name), getattr(alone, f.name)
        if f.name == "outcome":
            assert (a is None) == (b is None)
            if a is not None:
                for g in dataclasses.fields(a):
                    assert _bits(getattr(a, g.name)) == _bits(getattr(b, g.name)), g.name
        elif f.name in ("no_contact", "warnings"):
            assert a == b
        else:
            assert _bits(a) == _bits(b), f.name


def _random_member(rng: np.random.Generator, n: int) -> Case:
    """A bundled one- or two-body case, its impact speed, direction, the first
    particle's size and the materials' stiffness drawn at random, 600 steps or fewer."""
    name = BASES[n % len(BASES)]
    base = variant(name)
    changes: dict[str, Any] = {}
    p0 = base.bodies[0]
    speed = rng.uniform(0.3, 2.0) * max(math.hypot(*p0.velocity), 0.1)
    turn = rng.uniform(-0.6, 0.6)
    v = np.asarray(p0.velocity, dtype=float)
    c, s = math.cos(turn), math.sin(turn)
    v = np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])
    v = v / max(float(np.linalg.norm(v)), 1e-300) * speed if np.any(v) else v
    changes["particles[0].velocity"] = [float(x) for x in v]
    changes["particles[0].diameter"] = p0.diameter * rng.uniform(0.9, 1.0)
    for t, m in base.materials.items():
        changes[f"materials.{t}.youngsModulus"] = m.youngs_modulus * rng.uniform(0.5, 2.0)
    dt = base.simulation.timestep
    changes["simulation.duration"] = dt * min(base.simulation.steps, 600)
    return variant(name, **changes)


@pytest.mark.parametrize("seed", [1, 2])
def test_random_members_equal_their_runs_alone(seed: int) -> None:
    rng = np.random.default_rng(seed)
    members = [_random_member(rng, n) for n in range(12)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the resolution warnings of random scenes
        together = run_members(members)
        alone = [run_alone(c) for c in members]
    assert sum(r.outcome is not None for r in alone) >= 4  # many members do collide
    for got, expected in zip(together, alone, strict=True):
        assert_same(got, expected)


def test_members_in_the_same_place_never_meet() -> None:
    """Two members whose spheres overlap in space run as if each were alone; and the
    members of one ensemble differ in material (their own atom types)."""
    a = variant("headon_pp_elastic")
    b = variant("headon_pp_elastic", **{"particles[0].velocity": [0.5, 0.0, 0.0]})
    y = a.material(1).youngs_modulus
    stiff = variant("headon_pp_elastic", **{"materials.1.youngsModulus": 4.0 * y})
    assert ensemble_key(a) == ensemble_key(b) == ensemble_key(stiff)
    ens = combine([a, b, stiff])
    assert ens.scene.tables.youngs_eff.shape == (2, 2)  # two material sets, a type each
    together = run_members([a, b, stiff])
    for got, case in zip(together, [a, b, stiff], strict=True):
        assert_same(got, run_alone(case))
    # each member saw its own material: Hertz's contact time goes as Y*^(-2/5)
    t_a, t_stiff = (r.outcome.contact_duration for r in together[::2] if r.outcome)
    assert t_stiff / t_a == pytest.approx(4.0**-0.4, rel=1e-2)


def test_members_with_other_time_steps_run_apart() -> None:
    a = variant("normal_pw", **{"simulation.duration": 3e-4})
    b = variant("normal_pw", **{"simulation.duration": 3e-4, "simulation.timestep": 2e-7})
    assert ensemble_key(a) != ensemble_key(b)
    together = run_members([b, a])
    for got, case in zip(together, [b, a], strict=True):
        assert_same(got, run_alone(case))


def test_an_ensemble_member_has_one_or_two_particles() -> None:
    cradle = variant("newtons_cradle")
    with pytest.raises(ValueError, match="one or two particles, not"):
        combine([cradle])
    with pytest.raises(CaseError):
        variant("normal_pw", **{"particles[0].diameter": -1.0})


def test_members_equal_their_runs_alone_in_the_synchronised_mode() -> None:
    rng = np.random.default_rng(3)
    members = [_random_member(rng, n) for n in (0, 1, 3, 4)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        together = run_members(members, mode=SYNCHRONISED)
        alone = [run_alone(c, mode=SYNCHRONISED) for c in members]
    for got, expected in zip(together, alone, strict=True):
        assert_same(got, expected)
