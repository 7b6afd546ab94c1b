"""Dialects of the contact model (refmodel.contact.dialect): the lammps dialect against
LAMMPS itself, each switch against a closed-form property of its variant, and the damping
fit's inverse. The liggghts dialect is today's model bit for bit: the rest of the suite
(and tests/baseline/hashes.py) holds it; here only that it resolves to the same code."""

from __future__ import annotations

import copy
import math
import subprocess
import warnings
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from harness.engines.lammps.coefficients import coefficients, lammps_unsupported
from refmodel.case.errors import CaseError
from refmodel.case.files import parse_case, with_changes
from refmodel.case.model import Case
from refmodel.case.pipeline import compile_pipeline
from refmodel.case.scene import build_scene
from refmodel.contact import dialect as dialects
from refmodel.contact import hertz, hertz_lammps, history, kinematics, lammps_damping, registry
from refmodel.contact.dialect import LAMMPS, LIGGGHTS, Dialect
from refmodel.contact.kinematics import ParticleColumns
from refmodel.contact.properties import beta_from_restitution
from refmodel.integrate.converged import UnsupportedCase, converged
from refmodel.integrate.ensemble import ensemble_key, run_alone, run_members
from refmodel.integrate.runner import run_case
from refmodel.integrate.stepper import Stepper

Array = np.ndarray

# -- cases ---------------------------------------------------------------------------------


def _base(name: str, dialect: str = "lammps", e: float = 0.5) -> dict[str, Any]:
    return {
        "name": name,
        "simulation": {"timestep": 5e-7, "duration": 1.5e-3, "output_every": 50},
        "contact": {
            "normal": "hertz",
            "tangential": "history/attrition",
            "dialect": dialect,
            "settings": {"outputAttritionSeparate": "on"},
        },
        "materials": {
            "1": {"youngsModulus": 5e6, "poissonsRatio": 0.45},
            "2": {"youngsModulus": 5e7, "poissonsRatio": 0.3},
        },
        "interactions": {
            "1-1": {
                "coefficientRestitution": e,
                "coefficientFriction": 0.3,
                "abrasiveWearSeverity": 1e-3,
                "erosiveWearSeverity": 1e-7,
            },
            "1-2": {
                "coefficientRestitution": 0.7,
                "coefficientFriction": 0.4,
                "abrasiveWearSeverity": 2e-3,
                "erosiveWearSeverity": 2e-7,
            },
            "2-2": {
                "coefficientRestitution": 0.9,
                "coefficientFriction": 0.3,
                "abrasiveWearSeverity": 0.0,
                "erosiveWearSeverity": 0.0,
            },
        },
    }


def pair_data(dialect: str = "lammps", e: float = 0.5, oblique: bool = True) -> dict[str, Any]:
    """Two spheres of other sizes and densities: off-centre, spinning, out of plane
    (the normal turns during the contact); slides, then sticks. Or head-on."""
    data = _base("dialect_pp", dialect, e)
    spin = oblique
    data["particles"] = [
        {
            "type": 1,
            "diameter": 0.01,
            "density": 2500.0,
            "position": [-0.00505, 0.0, 0.0],
            "velocity": [1.7320508075688772, 1.0 if oblique else 0.0, 0.0],
            "omega": [0.0, 0.0, 30.0 if spin else 0.0],
        },
        {
            "type": 1,
            "diameter": 0.008,
            "density": 2000.0,
            "position": [0.00455, 0.0005 if oblique else 0.0, 0.0],
            "velocity": [0.0, 0.0, 0.2 if oblique else 0.0],
            "omega": [5.0 if spin else 0.0, 0.0, 0.0],
        },
    ]
    return data


def wall_data(dialect: str = "lammps", oblique: bool = True, mu: float = 0.4) -> dict[str, Any]:
    """A spinning sphere hits a plane wall at about 45 degrees under gravity; or head-on."""
    data = _base("dialect_pw", dialect)
    data["interactions"]["1-2"]["coefficientFriction"] = mu
    data["simulation"]["gravity"] = [0.0, 0.0, -9.81]
    data["particles"] = [
        {
            "type": 1,
            "diameter": 0.01,
            "density": 2500.0,
            "position": [0.0, 0.0, 0.0051],
            "velocity": [1.4142135623730951 if oblique else 0.0, 0.3 if oblique else 0.0, -1.5],
            "omega": [0.0, -40.0 if oblique else 0.0, 0.0],
        }
    ]
    data["walls"] = [{"type": 2, "plane": "zplane", "offset": 0.0}]
    return data


def case_of(data: dict[str, Any]) -> Case:
    return parse_case(copy.deepcopy(data), data["name"])


def in_dialect(case: Case, d: Dialect) -> Case:
    return with_changes(case, contact={"dialect": dialects.register_dialect(d)})


def _scaled_gap(a: Array, b: Array) -> float:
    """max |a - b| over the largest |b| of each component (1 where b is 0 throughout)."""
    scale = np.max(np.abs(b), axis=tuple(range(b.ndim - 1)))
    return float(np.max(np.abs(a - b) / np.where(scale > 0, scale, 1.0)))


# -- the dialects and the registry ---------------------------------------------------------


def test_every_switch_has_its_variants_in_the_registry() -> None:
    assert list(LIGGGHTS.switches()) == list(registry.SWITCHES)
    for d in (LIGGGHTS, LAMMPS):
        for switch, value in d.switches().items():
            assert value in registry.SWITCHES[switch]
    theirs = LAMMPS.switches()
    assert all(theirs[s] != v for s, v in LIGGGHTS.switches().items())  # all differ
    with pytest.raises(registry.UnknownModel, match="no coulomb_cap 'both'; the values are"):
        LIGGGHTS.but(coulomb_cap="both")
    with pytest.raises(registry.UnknownModel, match="no dialect switch 'lever'"):
        LIGGGHTS.but(lever="radius")
    one = LIGGGHTS.but(coulomb_cap="total")
    assert one.name == "liggghts+coulomb_cap=total"
    assert one.differences(LIGGGHTS) == {"coulomb_cap": "total"}
    assert LAMMPS.name == "lammps" and dialects.dialect("lammps") is LAMMPS


def test_the_liggghts_dialect_resolves_to_the_models_themselves() -> None:
    """Bit-identity by construction: the default dialect runs the very functions it ran."""
    for normal in registry.NORMAL:
        for tangential in registry.TANGENTIAL:
            m = dialects.mechanics(LIGGGHTS, normal, tangential)
            assert m.normal is registry.NORMAL[normal]
            assert m.tangential is registry.TANGENTIAL[tangential]
            assert m.geometry.pair is kinematics.pair_kinematics
            assert m.geometry.wall is kinematics.wall_kinematics
            assert not m.clear_pairs_apart


def test_a_case_names_its_dialect_or_is_refused() -> None:
    case = case_of(pair_data("liggghts"))
    assert case.contact.dialect == "liggghts"
    del_dialect = pair_data()
    del del_dialect["contact"]["dialect"]
    assert case_of(del_dialect).contact.dialect == "liggghts"  # the default
    with pytest.raises(CaseError, match=r"contact\.dialect: no dialect 'yade'; the dialects are"):
        case_of({**pair_data(), "contact": {**pair_data()["contact"], "dialect": "yade"}})
    heated = pair_data()
    heated["contact"]["settings"]["heating_tangential_history"] = "on"
    with pytest.raises(CaseError, match=r"contact\.settings\.heating_tangential_history: .*"):
        case_of(heated)
    with pytest.raises(UnsupportedCase, match=r"contact\.dialect: the converged mode"):
        converged(case_of(pair_data()))


# -- head-on: the switches do not matter ---------------------------------------------------


@pytest.mark.parametrize("make", [pair_data, wall_data])
def test_head_on_impacts_agree_in_both_dialects(make: Any) -> None:
    """Without tangential motion only the damping's arithmetic differs (p(C) = sqrt(5)
    |beta| to 5e-16, LAMMPS' order of operations): a few ulps."""
    runs = [
        run_case(case_of(make(d, oblique=False)), trace=True).trajectory for d in dialects.DIALECTS
    ]
    a, b = runs
    assert a is not None and b is not None
    for name in ("x", "v"):
        gap = _scaled_gap(getattr(b, name), getattr(a, name))
        assert gap < 2e-15, (name, gap)
    assert not np.any(a.omega) and not np.any(b.omega)


# -- each switch, against a closed form ----------------------------------------------------


def _random_pair_state(rng: np.random.Generator, n: int = 64) -> ParticleColumns:
    """n touching pairs (2 n particles) in random positions and motion."""
    r = rng.uniform(0.002, 0.006, (2, n))
    direction = rng.normal(size=(3, n))
    direction /= np.linalg.norm(direction, axis=0)
    overlap = rng.uniform(0.0, 0.05, n) * r.min(axis=0)
    x = np.concatenate([np.zeros((3, n)), direction * (r.sum(axis=0) - overlap)], axis=1)
    return ParticleColumns(
        x,
        rng.normal(size=(3, 2 * n)),
        rng.normal(scale=100.0, size=(3, 2 * n)),
        r.ravel(),
        rng.uniform(1e-6, 1e-5, 2 * n),
    )


def test_the_slip_arm_changes_vtr_by_half_the_overlap_times_the_spins() -> None:
    """vtr = vt - (c_i w_i + c_j w_j) x n; c = R (LAMMPS) or R - delta/2: the two differ
    by -(delta/2)(w_i + w_j) x n, and the torque arms stay R - delta/2."""
    rng = np.random.default_rng(7)
    cols = _random_pair_state(rng)
    n = cols.x.shape[1] // 2
    pi, pj = np.arange(n), np.arange(n, 2 * n)
    ligg = kinematics.LIGGGHTS.pair_contacts(pi, pj, cols)
    geometry = dialects.mechanics(LIGGGHTS.but(slip_arm="radius"), "hertz", "history").geometry
    lamm = geometry.pair_contacts(pi, pj, cols)
    expected = -0.5 * ligg.deltan * np.cross((cols.omega[:, pi] + cols.omega[:, pj]).T, ligg.en.T).T
    scale = np.max(np.abs(ligg.vtr))
    assert np.max(np.abs((lamm.vtr - ligg.vtr) - expected)) < 1e-13 * scale
    assert np.array_equal(lamm.cri, ligg.cri) and np.array_equal(lamm.crj, ligg.crj)
    assert np.array_equal(lamm.en, ligg.en) and np.array_equal(lamm.vn, ligg.vn)


def _lockstep(cases: list[Case]) -> list[Stepper]:
    steppers = []
    for case in cases:
        s = Stepper(build_scene(case), compile_pipeline(case))
        s.setup()
        steppers.append(s)
    return steppers


def test_the_wall_torque_arm_scales_the_torque_by_r_over_r_minus_half_the_overlap() -> None:
    """One evaluation, a sphere pressed into a wall, sliding and spinning: the same
    force, and torques R / (R - delta/2) apart. Over a mostly sliding impact (mu 0.1) the
    spin gained differs by a force-weighted mean of that ratio: more, but by less than
    R / (R - dmax/2)."""
    pressed = wall_data("liggghts", mu=0.1)
    delta = 2e-4
    pressed["particles"][0].update(position=[0.0, 0.0, 0.005 - delta], omega=[5.0, -40.0, 3.0])
    arms = (LIGGGHTS, LIGGGHTS.but(wall_torque_arm="radius"))
    contact, radius = _lockstep([in_dialect(case_of(pressed), d) for d in arms])
    assert np.array_equal(contact.f, radius.f) and np.any(contact.torque)
    r = 0.005
    assert np.allclose(radius.torque, contact.torque * (r / (r - 0.5 * delta)), rtol=1e-15, atol=0)
    impact = case_of(wall_data("liggghts", mu=0.1))
    runs = [run_case(in_dialect(impact, d), trace=True) for d in arms]
    trajectory = runs[0].trajectory
    assert trajectory is not None
    deepest = float(np.max(r - trajectory.x[:, 0, 2]))
    w0 = impact.bodies[0].omega[1]
    gained = [float(run.scene.particles.omega[0, 1]) - w0 for run in runs]
    assert 1.0 < gained[1] / gained[0] < r / (r - 0.5 * deepest)


def _random_contacts(rng: np.random.Generator, n: int = 200) -> dict[str, Array]:
    en = rng.normal(size=(3, n))
    en /= np.linalg.norm(en, axis=0)
    return {
        "shear": rng.normal(scale=1e-5, size=(3, n)),
        "vtr": rng.normal(size=(3, n)),
        "en": en,
        "fn": rng.normal(scale=4.0, size=n),
        "kt": rng.uniform(1e3, 1e5, n),
        "gammat": rng.uniform(0.0, 0.5, n),
        "mu": rng.uniform(0.0, 0.6, n),
    }


def test_the_total_cap_bounds_the_whole_force_and_resets_the_spring_to_carry_it() -> None:
    rng = np.random.default_rng(11)
    c = _random_contacts(rng)
    shear = c["shear"].copy()
    ft = history.total_cap(shear, c["vtr"], c["fn"], c["kt"], c["gammat"], c["mu"], True)
    bound = c["mu"] * np.abs(c["fn"])
    free = -c["kt"] * c["shear"] - c["gammat"] * c["vtr"]
    free_mag = np.linalg.norm(free, axis=0)
    sliding = free_mag > bound
    assert 20 < np.count_nonzero(sliding) < len(bound) - 10
    mag = np.linalg.norm(ft, axis=0)
    assert np.allclose(mag[sliding], bound[sliding], rtol=1e-14, atol=0.0)
    # along the uncapped force, and the reset shear gives the capped force next time
    assert np.allclose(ft[:, sliding] * free_mag[sliding], free[:, sliding] * bound[sliding])
    again = -c["kt"] * shear - c["gammat"] * c["vtr"]
    assert np.allclose(again[:, sliding], ft[:, sliding], rtol=1e-12, atol=1e-15 * bound.max())
    assert np.array_equal(ft[:, ~sliding], free[:, ~sliding])
    assert np.array_equal(shear[:, ~sliding], c["shear"][:, ~sliding])


def _pair_forces(case: Case) -> tuple[Array, Array]:
    """|Ft| and mu |Fn| on particle 0 at every step in contact (no gravity, one contact)."""
    s = _lockstep([case])[0]
    mu = float(s.scene.tables.friction[0, 0])
    ft_mag, bound = [], []
    p = s.scene.particles
    for _ in range(s.scene.steps):
        s.advance()
        if not np.any(s.f):
            continue
        en = (p.x[0] - p.x[1]) / np.linalg.norm(p.x[0] - p.x[1])
        fn = float(s.f[0] @ en)
        ft_mag.append(float(np.linalg.norm(s.f[0] - fn * en)))
        bound.append(mu * abs(fn))
    return np.array(ft_mag), np.array(bound)


def test_the_total_cap_never_lets_the_force_exceed_mu_fn_and_the_elastic_one_does() -> None:
    """LIGGGHTS adds the damping while sticking, over the cap; LAMMPS caps it too: on a
    contact that slides, then sticks, |Ft| <= mu |Fn| every step, = where it slides."""
    base = case_of(pair_data("liggghts"))
    elastic_ft, elastic_bound = _pair_forces(base)
    total_ft, total_bound = _pair_forces(in_dialect(base, LIGGGHTS.but(coulomb_cap="total")))
    assert np.max(elastic_ft / elastic_bound) > 1.0 + 1e-3
    ratio = total_ft / total_bound
    assert np.max(ratio) < 1.0 + 1e-12
    assert np.count_nonzero(ratio > 1.0 - 1e-12) > 20  # the sliding steps: on the cap


def test_the_rotating_update_keeps_the_shear_length_and_the_projecting_one_does_not() -> None:
    rng = np.random.default_rng(5)
    c = _random_contacts(rng)
    slip = rng.normal(size=c["vtr"].shape)
    dt = 1e-6
    fscrit = c["mu"] * np.abs(c["fn"])
    fscrit[:10] = 1e30  # |s.n| kt far below 1e-10 mu |Fn|: LAMMPS leaves the shear as is
    rotated = c["shear"].copy()
    history.rotate_increment(rotated, slip, c["en"], c["kt"], fscrit, dt)
    old = rotated - slip * dt  # the rotated shear before the increment
    sn = np.einsum("kc,kc->c", old, c["en"])
    length, before = np.linalg.norm(old, axis=0), np.linalg.norm(c["shear"], axis=0)
    assert np.allclose(old[:, :10], c["shear"][:, :10], rtol=1e-12, atol=0.0)
    assert np.max(np.abs(sn[10:]) / before[10:]) < 1e-10
    assert np.allclose(length[10:], before[10:], rtol=1e-12, atol=0.0)
    projected = c["shear"].copy()
    history.increment_project(projected, slip, c["en"], c["kt"], fscrit, dt)
    moved = c["shear"] + slip * dt
    normal = np.einsum("kc,kc->c", moved, c["en"])
    expect_sq = np.einsum("kc,kc->c", moved, moved) - normal * normal
    assert np.allclose(np.einsum("kc,kc->c", projected, projected), expect_sq, rtol=1e-10)


def test_a_pair_that_stops_touching_keeps_its_shear_until_a_rebuild_or_loses_it_at_once() -> None:
    cases = [
        in_dialect(case_of(pair_data("liggghts")), d)
        for d in (LIGGGHTS, LIGGGHTS.but(pair_history="apart"))
    ]
    kept, lost = _lockstep(cases)
    touched = False
    for _ in range(kept.scene.steps):
        kept.advance()
        lost.advance()
        shear = kept.pairs.history["shear"]
        if np.any(kept.f):
            touched = True
        elif touched:  # the first step apart
            assert np.any(shear) and not np.any(lost.pairs.history["shear"])
            break
    else:
        pytest.fail("the pair never separated")


def test_the_wall_contact_tests_of_both_codes_are_one() -> None:
    """LAMMPS tests d^2 <= R^2, LIGGGHTS d - R <= 0: the same in binary64 (d > R means
    d >= nextafter(R), whose square rounds above R's), so no switch: every double near R."""
    rng = np.random.default_rng(2)
    radius = rng.uniform(1e-6, 1.0, 20000) * np.exp(rng.uniform(-5.0, 5.0, 20000))
    d = radius.copy()
    for toward in (np.inf, -np.inf):
        for _ in range(3):
            d = np.nextafter(d, toward)
            assert np.array_equal(d * d <= radius * radius, kinematics.wall_touching(d - radius))
        d = radius.copy()


# -- the damping: LAMMPS' fit and its inverse ----------------------------------------------


#: LAMMPS' fit p(C) (pair_granular.cpp:990-991), as written in its source
TSUJI_COEFFS = ("1.2728", "-4.2783", "11.087", "-22.348", "27.467", "-18.022", "4.8218")
TSUJI = np.polynomial.Polynomial([float(k) for k in TSUJI_COEFFS])
#: p decreases up to its only real critical point, C = 1.11859
P_EDGE = float(max(r.real for r in TSUJI.deriv().roots() if r.imag == 0.0))


def _exact_p(c: float) -> Fraction:
    x = Fraction(c)
    return sum((Fraction(k) * x**n for n, k in enumerate(TSUJI_COEFFS)), Fraction(0))


def test_the_fit_is_evaluated_as_lammps_writes_it() -> None:
    """Both evaluations are the polynomial to rounding (exact rationals as the yardstick),
    and they are not the same function: pow and powint round differently."""
    rng = np.random.default_rng(3)
    cs = rng.uniform(-0.2, 1.0006, 2000)
    differ = 0
    for c in map(float, cs):
        exact = _exact_p(c)
        for f in (lammps_damping.tsuji_alpha_pair, lammps_damping.tsuji_alpha_wall):
            assert abs(Fraction(f(c)) - exact) < Fraction(2, 10**14)
        differ += lammps_damping.tsuji_alpha_pair(c) != lammps_damping.tsuji_alpha_wall(c)
    assert differ > 100


def test_the_solved_coefficient_gives_lighgghts_damping_to_the_last_bits() -> None:
    es = np.concatenate([np.linspace(0.05, 0.9995, 400), [0.2, 0.99959, 0.9996]])
    cs = []
    for e in es:
        beta = float(beta_from_restitution(np.float64(e)))
        c = lammps_damping.tsuji_coefficient(beta)
        target = math.sqrt(5.0) * abs(beta)
        assert abs(lammps_damping.tsuji_alpha_pair(c) - target) <= 1e-15, e
        c_wall = lammps_damping.tsuji_coefficient(beta, wall=True)
        assert abs(lammps_damping.tsuji_alpha_wall(c_wall) - target) <= 1e-15, e
        assert abs(c_wall - c) <= 1e-13  # an ulp or a few apart
        # the root of p(C) - sqrt(5) |beta| where p decreases, by NumPy's companion matrix
        # (independent of the bisection): 7.7e-14 apart at most (measured, e = 0.973)
        (root,) = [r.real for r in (TSUJI - target).roots() if r.imag == 0.0 and r.real < P_EDGE]
        assert abs(c - root) <= 3e-13, e
        cs.append(c)
    order = np.argsort(es)
    assert np.all(np.diff(np.array(cs)[order]) > 0)  # C(e) increases with e
    c_of = dict(zip(es.tolist(), cs, strict=True))
    assert c_of[0.05] < 0.0 < c_of[0.2]  # e below 0.1136: C < 0
    assert c_of[0.9995] < 1.0 < c_of[0.9996]  # e within 4e-4 of 1: C > 1


def test_an_elastic_contact_is_damping_velocity_zero() -> None:
    assert lammps_damping.damping_keyword(0.0) == ("velocity", 0.0)
    assert lammps_damping.tsuji_alpha(0.0) == 0.0 == lammps_damping.tsuji_alpha(0.0, wall=True)
    with pytest.raises(ValueError, match="e = 1 is damping velocity 0"):
        lammps_damping.tsuji_coefficient(0.0)


def test_lammps_hertz_is_liggghts_hertz_to_rounding() -> None:
    """Two writings of one law: LAMMPS' hertz with tsuji's alpha = p(C) and LIGGGHTS'."""
    rng = np.random.default_rng(9)
    n = 500
    y, nu_g = rng.uniform(1e6, 1e9, n), rng.uniform(0.3, 0.45, n)
    g = y / (4.0 * (2.0 - nu_g) * (1.0 + nu_g)) * (1.0 - nu_g**2)
    e = rng.uniform(0.05, 0.999, n)
    beta = beta_from_restitution(e)
    deltan, vn = rng.uniform(1e-7, 1e-4, n), rng.normal(size=n)
    reff, meff = rng.uniform(1e-3, 1e-2, n), rng.uniform(1e-6, 1e-3, n)
    ligg = hertz.hertz(deltan, vn, reff, meff, y, g, beta)
    lamm = hertz_lammps.MODEL.force(
        deltan, vn, reff, meff, youngs_eff=y, shear_eff=g, beta_eff=beta
    )
    for name in ("kn", "kt"):
        assert np.allclose(getattr(lamm, name), getattr(ligg, name), rtol=2e-15, atol=0.0), name
    # alpha = p(C) is sqrt(5)|beta| to 5e-16 absolute: relative 5e-16 / alpha
    rel = 4e-15 + 5e-16 / (math.sqrt(5.0) * np.abs(beta))
    for name in ("gamman", "gammat"):
        assert np.all(np.abs(getattr(lamm, name) / getattr(ligg, name) - 1.0) < rel), name
    scale = np.abs(ligg.kn * deltan) + np.abs(ligg.gamman * vn)
    assert np.all(np.abs(lamm.fn - ligg.fn) / scale < rel)


# -- ensembles and what LAMMPS cannot express ----------------------------------------------


def test_ensembles_keep_dialects_apart_and_run_the_lammps_one_as_alone() -> None:
    members = [case_of(pair_data()), case_of(wall_data())]
    ligg = in_dialect(members[0], LIGGGHTS)
    assert ensemble_key(members[0]) != ensemble_key(ligg)
    short = [with_changes(m, simulation={"duration": 3e-4}) for m in members]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        together = run_members(short)
        for got, case in zip(together, short, strict=True):
            alone = run_alone(case)
            assert np.array_equal(got.v, alone.v) and np.array_equal(got.omega, alone.omega)
            assert np.array_equal(got.attrition, alone.attrition)


def test_what_lammps_cannot_express_is_named() -> None:
    assert lammps_unsupported(case_of(pair_data())) is None
    hooke = pair_data()
    hooke["contact"]["normal"] = "hooke"
    hooke["globals"] = {"characteristicVelocity": 2.0}
    reason = lammps_unsupported(case_of(hooke))
    assert reason is not None and reason.startswith("contact.normal: hooke's stiffness")
    assert "type 1 differ" in reason
    hooke["particles"][1].update(diameter=0.01, density=2500.0, position=[0.00505, 0.0005, 0.0])
    assert lammps_unsupported(case_of(hooke)) is None
    heavy = pair_data()
    heavy["contact"]["settings"].update(changeParticleMass="on", useAttritionLimit="on")
    heavy["materials"]["1"]["attritionLimit"] = 0.5
    reason = lammps_unsupported(case_of(heavy))
    assert reason is not None and reason.startswith("contact.settings.changeParticleMass")
    heated = pair_data("liggghts")
    heated["contact"]["settings"]["heating_tangential_history"] = "on"
    reason = lammps_unsupported(case_of(heated))
    assert reason is not None and "heating_tangential_history" in reason


# -- LAMMPS itself ---------------------------------------------------------------------------


# ``lammps``: the fixture of tests/conftest.py, the binary the harness runs
# (harness.engines.lammps.engine.find_lammps: $LAMMPS, else lmp on PATH)


#: the columns of the dump, after id
COLUMNS = "x y z vx vy vz omegax omegay omegaz fx fy fz tqx tqy tqz"


def _lammps_inputs(case: Case, folder: Path) -> None:
    """data.txt and in.case for ``case``: numbers as ``repr`` of validated floats, names
    from fixed tables; one particle type on the walls (the cases here)."""
    scene = build_scene(case)
    p, w = scene.particles, scene.walls

    def nums(values: Any) -> str:
        return " ".join(repr(float(v)) for v in np.ravel(values))

    data = ["LAMMPS data", "", f"{p.n} atoms", f"{case.n_types} atom types", ""]
    data += [f"-1.0 1.0 {a}lo {a}hi" for a in "xyz"] + ["", "Atoms # sphere", ""]
    for k in range(p.n):
        data.append(
            f"{k + 1} {int(p.type[k]) + 1} {nums([2.0 * p.radius[k], p.density[k]])} {nums(p.x[k])}"
        )
    data += ["", "Velocities", ""]
    data += [f"{k + 1} {nums(p.v[k])} {nums(p.omega[k])}" for k in range(p.n)]
    (folder / "data.txt").write_text("\n".join(data) + "\n")
    script = [
        "units si",
        "atom_style sphere",
        "atom_modify map array",
        "boundary f f f",
        "newton off",
        "comm_modify vel yes",
        "read_data data.txt",
        "neighbor 0.001 bin",
        "neigh_modify delay 0",
        "pair_style granular",
    ]
    for i in range(case.n_types):
        for j in range(i, case.n_types):
            words = " ".join(coefficients(case, scene, i, j).words())
            script.append(f"pair_coeff {i + 1} {j + 1} {words}")
    script += [f"timestep {scene.dt!r}", "fix integrate all nve/sphere"]
    (ptype,) = set(p.type.tolist()) if len(w.axis) else (0,)
    for k in range(len(w.axis)):
        words = " ".join(coefficients(case, scene, ptype, int(w.type[k]), wall=True).words())
        plane = ("xplane", "yplane", "zplane")[int(w.axis[k])]
        script.append(
            f"fix wall{k} all wall/gran granular {words} {plane} {nums(w.offset[k])} NULL"
        )
    g = scene.gravity
    if np.any(g):
        script.append(f"fix gravity all gravity {nums(np.linalg.norm(g))} vector {nums(g)}")
    script += [
        f"dump d all custom 1 dump.txt id {COLUMNS}",
        "dump_modify d format float %.17g sort id",
        f"run {scene.steps}",  # one run: fix wall/gran converts C at every run's init
    ]
    (folder / "in.case").write_text("\n".join(script) + "\n")


def _run_lammps(lmp: str, case: Case, folder: Path) -> tuple[Array, Array]:
    """Every step's (step,) and (S, N, 15) columns of LAMMPS' run of ``case``."""
    folder.mkdir()
    _lammps_inputs(case, folder)
    done = subprocess.run(
        [lmp, "-in", "in.case", "-log", "none", "-screen", "none"],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    lines = (folder / "dump.txt").read_text().splitlines()
    n = len(case.bodies)
    steps, rows = [], []
    for k, line in enumerate(lines):
        if line == "ITEM: TIMESTEP":
            steps.append(int(lines[k + 1]))
        elif line.startswith("ITEM: ATOMS"):
            rows.append([[float(v) for v in lines[k + 1 + a].split()[1:]] for a in range(n)])
    return np.array(steps), np.array(rows)


def _lammps_cases() -> dict[str, Case]:
    hooke = wall_data()
    hooke["name"] = "dialect_hooke_pw"
    hooke["contact"]["normal"] = "hooke"
    hooke["globals"] = {"characteristicVelocity": 2.0}
    slip = pair_data()
    slip["name"] = "dialect_no_history_pp"
    slip["contact"]["tangential"] = "no_history"
    slip["contact"]["settings"] = {}
    return {
        "pair": case_of(pair_data()),
        "wall": case_of(wall_data()),
        "hooke_wall": case_of(hooke),
        "no_history_pair": case_of(slip),
    }


@pytest.mark.parametrize("which", ["pair", "wall", "hooke_wall", "no_history_pair"])
def test_the_lammps_dialect_is_lammps(lammps: str, which: str, tmp_path: Path) -> None:
    """LAMMPS' run of an oblique impact, step by step, against the reference's lammps
    dialect: positions, velocities and spins to 1e-9 of their largest (they are equal to
    the last bit on this machine), and the liggghts dialect far from it."""
    case = _lammps_cases()[which]
    steps, cols = _run_lammps(lammps, case, tmp_path / which)
    ref = run_case(case, trace=True).trajectory
    assert ref is not None and np.array_equal(steps, ref.step)
    gaps = {
        name: _scaled_gap(cols[:, :, k : k + 3], getattr(ref, name))
        for name, k in (("x", 0), ("v", 3), ("omega", 6))
    }
    assert max(gaps.values()) <= 1e-9, gaps
    other = run_case(in_dialect(case, LIGGGHTS), trace=True).trajectory
    assert other is not None
    assert _scaled_gap(cols[:, :, 3:6], other.v) > 1e-4  # the dialect is what makes it agree


@pytest.mark.parametrize("e", [0.05, 0.9999, 1.0])
def test_lammps_takes_a_negative_c_a_c_above_1_and_damping_velocity_0(
    lammps: str, e: float, tmp_path: Path
) -> None:
    """e = 0.05 needs C < 0, e = 0.9999 C > 1, e = 1 is ``damping velocity 0``: LAMMPS
    runs each, and the lammps dialect equals it."""
    data = pair_data(e=e)
    case = case_of(data)
    words = coefficients(case, build_scene(case), 0, 0).words()
    c, model = float(words[2]), words[4]
    assert (model, c < 0.0, c > 1.0) == {
        0.05: ("tsuji", True, False),
        0.9999: ("tsuji", False, True),
        1.0: ("velocity", False, False),
    }[e]
    _, cols = _run_lammps(lammps, case, tmp_path / "run")
    ref = run_case(case, trace=True).trajectory
    assert ref is not None
    gaps = [
        _scaled_gap(cols[:, :, k : k + 3], getattr(ref, n)) for n, k in (("v", 3), ("omega", 6))
    ]
    assert max(gaps) <= 1e-9, gaps
