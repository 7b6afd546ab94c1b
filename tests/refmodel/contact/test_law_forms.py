"""The converged mode's float forms of the laws equal the stepper's array forms.

The converged mode (refmodel.converged) evaluates one contact on Python floats some 10^5
times a solve. Where a law's home module keeps a float form for it beside the array form
(kinematics, abrasion, the radius under changeParticleSize) or the mode builds a law from
the model's declared scaling (the normal coefficients at unit overlap, scaled by the
overlap, R* and m*), these tests hold the two to each other on random states, to 1e-14
relative, and the declared exponents to the laws themselves by finite differences.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import approx, variant

from refmodel.case.scene import build_scene
from refmodel.contact import kinematics, registry
from refmodel.contact.kinematics import ParticleColumns
from refmodel.wear.accounting import follow_attrition, radius_change
from refmodel.wear.laws import abrasion, abrasion_float

RNG_SEED = 20261217
STATES = 200


def _random_pair(rng: np.random.Generator) -> tuple[ParticleColumns, float]:
    """Two touching spheres in random motion: columns (3, 2) and the sum of radii (m)."""
    r = rng.uniform(1e-3, 1e-2, 2)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    overlap = rng.uniform(1e-8, 1e-2) * r.min()
    x = np.stack([np.zeros(3), direction * (r.sum() - overlap)])
    v = rng.normal(scale=2.0, size=(2, 3))
    w = rng.normal(scale=300.0, size=(2, 3))
    return ParticleColumns.of(x, v, w, r, rng.uniform(1e-6, 1e-3, 2)), float(r.sum())


def _close(a: object, b: object, scale: float, rel: float = 1e-14) -> bool:
    return bool(np.max(np.abs(np.asarray(a) - np.asarray(b))) <= rel * scale)


def test_float_contact_velocity_is_the_pair_kinematics() -> None:
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(STATES):
        cols, _ = _random_pair(rng)
        i, j = np.array([1]), np.array([0])
        kin = kinematics.pair_contacts(i, j, cols)
        en = kin.en[:, 0]
        v_rel = cols.v[:, 1] - cols.v[:, 0]
        w_lever = kin.cri[0] * cols.omega[:, 1] + kin.crj[0] * cols.omega[:, 0]
        scale = float(np.abs(v_rel).max() + np.abs(w_lever).max())
        out = kinematics.contact_velocity_floats(*en.tolist(), *v_rel.tolist(), *w_lever.tolist())
        assert _close(out[0], kin.vn[0], scale)
        assert _close(out[4:], kin.vtr[:, 0], scale)
        vn, vtr = kinematics.contact_point_velocity(en, v_rel, w_lever)
        assert _close(vn, kin.vn[0], scale) and _close(vtr, kin.vtr[:, 0], scale)


def test_float_contact_velocity_is_the_wall_kinematics() -> None:
    rng = np.random.default_rng(RNG_SEED + 1)
    for _ in range(STATES):
        r = rng.uniform(1e-3, 1e-2, 1)
        side = rng.choice([-1.0, 1.0])
        x = np.array([[0.3, -0.2, side * r[0] * (1 - rng.uniform(1e-8, 1e-2))]])
        cols = ParticleColumns.of(
            x, rng.normal(size=(1, 3)), rng.normal(scale=300.0, size=(1, 3)), r, np.ones(1)
        )
        wall_v = np.array([[rng.normal()], [0.0], [0.0]])
        kin = kinematics.wall_contacts(np.array([0]), np.array([2]), np.zeros(1), wall_v, cols)
        en = kin.en[:, 0]
        v_rel = cols.v[:, 0] - wall_v[:, 0]
        w_lever = kin.cri[0] * cols.omega[:, 0]
        scale = float(np.abs(v_rel).max() + np.abs(w_lever).max())
        out = kinematics.contact_velocity_floats(*en.tolist(), *v_rel.tolist(), *w_lever.tolist())
        assert _close(out[0], kin.vn[0], scale) and _close(out[4:], kin.vtr[:, 0], scale)


def test_float_abrasion_is_the_kernel() -> None:
    rng = np.random.default_rng(RNG_SEED + 2)
    fn, ds = rng.normal(scale=5.0, size=STATES), rng.uniform(0.0, 1e-3, STATES)
    sev, fmin = rng.uniform(0.0, 1e-2, STATES), rng.uniform(0.0, 5.0, STATES)
    for limit in (None, fmin):
        want = abrasion(fn, ds, sev, limit)
        got = [
            abrasion_float(
                float(fn[k]),
                float(ds[k]),
                float(sev[k]),
                None if limit is None else float(limit[k]),
            )
            for k in range(STATES)
        ]
        assert np.array_equal(got, want)  # the same operations in the same order
    assert abrasion_float(2.0, 1e-3, 1e-2, 2.0) > 0.0 == abrasion_float(1.9, 1e-3, 1e-2, 2.0)


def test_float_radius_change_is_the_size_law() -> None:
    """radius_change against follow_attrition's r0 cbrt(1 - a), and its rate against a
    central difference of that law."""
    rng = np.random.default_rng(RNG_SEED + 3)
    case = variant("species_mass_size")
    for _ in range(STATES):
        scene = build_scene(case)
        p = scene.particles
        a_from, a_to = np.sort(rng.uniform(0.0, 0.9, 2))
        follow_attrition(p, np.full(p.n, a_from), False, True)
        r_from = float(p.radius[0])
        follow_attrition(p, np.full(p.n, a_to), False, True)
        r_to = float(p.radius[0])
        r0 = float(p.radius0[0])
        change, rate = radius_change(r0, a_from, a_to, (1.0 - a_from) ** (1.0 / 3.0))
        assert change == pytest.approx(r_to - r_from, rel=1e-9, abs=1e-14 * r0)
        h = 1e-6
        slope = r0 * (np.cbrt(1.0 - a_to - h) - np.cbrt(1.0 - a_to + h)) / (2 * h)
        assert rate == approx(slope, rel=1e-7)


@pytest.mark.parametrize("name", sorted(registry.NORMAL))
def test_declared_scaling_is_the_normal_law(name: str) -> None:
    """The converged mode takes a normal model's coefficients at unit overlap and scales
    them by ``scale`` and ``size_scale``; that equals the law at the overlap, R* and m*
    (1e-14), and the declared exponents are the law's logarithmic slopes."""
    model = registry.normal_model(name)
    rng = np.random.default_rng(RNG_SEED + 4)
    one, zero = np.ones(1), np.zeros(1)

    def law(delta: float, reff: float, meff: float) -> np.ndarray:
        c = {
            "youngs_eff": one * 7e7,
            "shear_eff": one * 3e7,
            "beta_eff": one * -0.3,
            "restitution_log": one * math.log(0.6),
            "characteristic_velocity": 1.0,
        }
        keep = {k: c[k] for k in (*model.pair_coefficients, *model.global_coefficients)}
        f = model.force(one * delta, zero, one * reff, one * meff, **keep)
        return np.array([f.kn[0], f.kt[0], f.gamman[0], f.gammat[0]])

    for _ in range(50):
        delta, reff = rng.uniform(1e-9, 1e-3), rng.uniform(1e-3, 1e-2)
        meff = rng.uniform(1e-5, 1e-2)
        q_r, q_m = rng.uniform(0.7, 1.0, 2)
        at_one = law(1.0, reff, meff)
        sk, sg = model.scale(delta)
        kf, gf = model.size_scale(q_r, q_m)
        scaled = at_one * np.array([sk * kf, sk * kf, sg * gf, sg * gf])
        want = law(delta, reff * q_r, meff * q_m)
        assert np.allclose(scaled, want, rtol=1e-14, atol=0.0)
        sc, h = model.scaling, 1e-5
        for arg, exps in (
            (0, (sc.k_overlap, sc.g_overlap)),
            (1, (sc.k_reff, sc.g_reff)),
            (2, (sc.k_meff, sc.g_meff)),
        ):
            base = [delta, reff, meff]
            up, down = list(base), list(base)
            up[arg] *= 1 + h
            down[arg] *= 1 - h
            slope = (np.log(law(*up)) - np.log(law(*down))) / (math.log1p(h) - math.log1p(-h))
            assert np.allclose(slope, [exps[0], exps[0], exps[1], exps[1]], atol=1e-6)


@pytest.mark.parametrize("name", sorted(registry.NORMAL))
def test_tangent_factor_is_the_elastic_slope(name: str) -> None:
    """tangent_factor = dF/d(delta) / kn of the undamped law (the time-step check's)."""
    model = registry.normal_model(name)
    one, zero = np.ones(1), np.zeros(1)
    c = {
        "youngs_eff": one * 7e7,
        "shear_eff": one * 3e7,
        "beta_eff": zero,
        "restitution_log": zero,
        "characteristic_velocity": 1.0,
    }
    keep = {k: c[k] for k in (*model.pair_coefficients, *model.global_coefficients)}

    def force(delta: float) -> tuple[float, float]:
        f = model.force(one * delta, zero, one * 4e-3, one * 2e-4, **keep)
        return float(f.fn[0]), float(f.kn[0])

    delta, h = 2e-5, 1e-9
    slope = (force(delta + h)[0] - force(delta - h)[0]) / (2 * h)
    assert slope / force(delta)[1] == approx(model.tangent_factor, rel=1e-6)


@pytest.mark.parametrize("case_name", ["oblique_pp_30", "hooke_pw"])
def test_converged_right_hand_side_is_the_stepper_contact(case_name: str) -> None:
    """The converged mode's contact at a random state: its overlap, normal speed, F_n and
    contact-point velocity equal the stepper's kinematics and normal law (1e-12; the
    overlap is formed from displacements there, without cancellation)."""
    from refmodel.integrate.converged import Candidate, ContactODE, Flight

    case = variant(case_name)
    rng = np.random.default_rng(RNG_SEED + 5)
    for _ in range(50):
        scene = build_scene(case)
        p = scene.particles
        pair = p.n == 2
        cand = Candidate(0, 1) if pair else Candidate(0, wall=0)
        flight = Flight(scene)
        if pair:
            direction = rng.normal(size=3)
            direction /= np.linalg.norm(direction)
            flight.x[1] = flight.x[0] + direction * (p.radius.sum() * (1 - rng.uniform(1e-6, 1e-2)))
        else:
            w = scene.walls
            flight.x[0, w.axis[0]] = w.offset[0] + p.radius[0] * (1 - rng.uniform(1e-6, 1e-2))
        flight.v[:] = rng.normal(scale=2.0, size=flight.v.shape)
        flight.w[:] = rng.normal(scale=300.0, size=flight.w.shape)
        ode = ContactODE(scene, cand, abrasion=True, use_force_limit=False)
        y = ode.state(flight, cand)
        _, delta, vn, fn, _, _, _ = ode.eval(y)
        cols = ParticleColumns.of(flight.x, flight.v, flight.w, p.radius, p.mass)
        if pair:
            kin = kinematics.pair_contacts(np.array([0]), np.array([1]), cols)
        else:
            w = scene.walls
            kin = kinematics.wall_contacts(
                np.array([0]), w.axis[:1], w.offset[:1], w.velocity[:1].T.copy(), cols
            )
        model, t = case.contact.normal_model, scene.tables
        tj = int(p.type[1]) if pair else int(scene.walls.type[0])
        coeff = {k: getattr(t, k)[p.type[:1], tj] for k in model.pair_coefficients}
        coeff.update({k: getattr(t, k) for k in model.global_coefficients})
        want = model.force(kin.deltan, kin.vn, kin.reff, kin.meff, **coeff)
        speed = float(np.abs(flight.v).max() + np.abs(flight.w).max() * p.radius.max())
        assert delta == approx(kin.deltan[0], rel=1e-9)
        assert _close(vn, kin.vn[0], speed, 1e-12)
        assert fn == approx(float(want.fn[0]), rel=1e-9)
        assert _close(ode.vtr(y), kin.vtr[:, 0], speed, 1e-12)
