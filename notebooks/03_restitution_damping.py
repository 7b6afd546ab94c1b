# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: attrition-kit
#     language: python
#     name: attrition-kit
# ---

# %% [markdown]
# # Restitution and damping
#
# ## Learning goals
#
# After this notebook you can
#
# - say how LIGGGHTS turns the `coefficientRestitution` e of a type pair into a damping
#   coefficient, for the Hooke and for the Hertz normal model;
# - measure the restitution a run gives over a grid of e and impact speeds, with the
#   kit's ensembles, and tell the model's answer from the time step's error;
# - explain why Hertz with LIGGGHTS' damping gives back exactly the e that was set, at
#   every speed, by turning its equation into a linear oscillator;
# - find the attractive (tensile) force at the end of a damped contact, tell where the
#   force ends from where the overlap ends, and say what clamping it would do to the
#   rebound (LIGGGHTS' `limitForce`);
# - compare LIGGGHTS' damping with LAMMPS' `damping tsuji`, and know which coefficient
#   to write in LAMMPS for a given e.
#
# ## The idea
#
# A linear spring with a dashpot, m* δ̈ + γ δ̇ + k δ = 0, started at δ = 0 with the
# approach speed v, is a damped half oscillation. With ω₀ = √(k/m*) and the damping
# ratio ζ = γ / (2√(m* k)) it leaves at δ = 0 after half a damped period
# π / (ω₀ √(1-ζ²)), at the speed e v with
#
# e = exp(-π ζ / √(1 - ζ²)),
#
# whatever v is. LIGGGHTS inverts this: from e it computes β = ln e / √(ln² e + π²)
# (negative for e < 1), which is -ζ, and
#
# - Hooke: γ_n = √(4 m* k_n ln² e / (ln² e + π²)) = 2 |β| √(m* k_n): a linear
#   spring-dashpot with ζ = |β|, so the e it gives is the e set;
# - Hertz: γ_n = -2 √(5/6) β √(S_n m*) with S_n = 2 Y* √(R* δ), the tangent stiffness
#   dF/dδ of the Hertz force F = 4/3 Y* √R* δ^(3/2). The damping grows as δ^(1/4) and the
#   contact is not a linear oscillator. The factor √(5/6) is the puzzle: is the e of a
#   Hertz impact the e set, only close to it, or speed dependent?
#
# We measure, then explain.

# %%
import math
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from harness import check_ensemble, engine_binary
from refmodel import (
    analytic,
    beta_from_restitution,
    closed_forms,
    converged,
    find_case,
    lammps_damping,
    load_case,
    make_sweep,
    parse_vary,
    run_case,
    run_chunks,
    with_changes,
)


def bundled(name):
    """A bundled case by name."""
    return load_case(find_case(name))


# %% [markdown]
# ## Two impacts on a wall
#
# Two bundled cases: a 5 mm alumina sphere hitting a much stiffer plane at 3.9 m/s
# with Hertz (Chung & Ooi's test 3), and a soft 10 mm sphere on a wall at 2 m/s with
# Hooke, whose stiffness comes from `characteristicVelocity`. In both the sphere-wall
# pair is `interactions."1-2"`.

# %%
hertz_case = bundled("chung_ooi_3_alumina_e")
hooke_case = bundled("hooke_pw")


def wall_contact(case):
    """m* (kg), R* (m), Y* (Pa) and the approach speed (m/s) of the sphere on the wall:
    the first contact its free flight reaches (refmodel.closed_forms.first_touch)."""
    touch = closed_forms.first_touch(case)
    return touch.m_eff, touch.r_eff, touch.y_eff, touch.speed


m_hz, r_hz, y_hz, v_hz = wall_contact(hertz_case)
m_hk, r_hk, y_hk, v_hk = wall_contact(hooke_case)
kn_hooke = float(
    analytic.hooke_stiffness(m_hk, r_hk, y_hk, hooke_case.globals.characteristic_velocity)
)
tc_hertz = analytic.hertz_contact_time(m_hz, r_hz, y_hz, v_hz)  # elastic, at 3.9 m/s
tc_hooke = analytic.hooke_contact_time(m_hk, kn_hooke)  # undamped, any speed
dt_hertz = 4e-8  # twice the bundled case's step: coarser shows more, and runs faster
print(f"Hertz: elastic contact time {tc_hertz:.3e} s, time step t_c/{tc_hertz / dt_hertz:.0f}")
print(f"Hooke: k_n = {kn_hooke:.4g} N/m, undamped contact time {tc_hooke:.3e} s")

# %% [markdown]
# ## The e you set and the e you get
#
# A sweep makes the members: e from 0.1 to 1 (ten values) times a few impact speeds
# (`impact.speed`, the sphere's speed towards the wall). The reference runs them as one
# ensemble a time step, side by side in one vectorised run, and measures each member's
# first contact (`refmodel.integrate.outcome`: the restitution is -v_n(after) / v_n(before) of the
# free flight on either side). Members of an ensemble share their time step and
# duration, so the duration must cover the slowest, most damped member; e = 0.1 lasts
# about 1.5 times the elastic contact.

# %%
E_GRID = "linspace:0.1:1:10"


def restitution_grid(case, speeds, timestep, duration, dialect=None):
    """Run case over the e grid times ``speeds`` (m/s) as ensembles: e set and e measured,
    arrays (len(e), len(speeds)), and the contact times (s) of the members."""
    changes = {"simulation": {"timestep": timestep, "duration": duration, "output_every": 10**6}}
    if dialect is not None:
        changes["contact"] = {"dialect": dialect}
    sweep = make_sweep(
        with_changes(case, **changes),
        [
            parse_vary(f"interactions.1-2.coefficientRestitution={E_GRID}"),
            parse_vary("impact.speed=" + ",".join(str(v) for v in speeds)),
        ],
    )
    rows = []
    for members, results in run_chunks(sweep):
        for member, result in zip(members, results, strict=True):
            o = result.outcome
            rows.append((member.values[0], o.restitution, o.contact_duration))
    shape = (-1, len(speeds))
    out = np.array(rows)
    return out[:, 0].reshape(shape), out[:, 1].reshape(shape), out[:, 2].reshape(shape)


hertz_speeds = [0.5, 1.5, 3.9, 10.0]
hooke_speeds = [float(v) for v in np.linspace(1.0, 3.0, 9)]
dt_hooke = tc_hooke / 200  # the bundled case steps at t_c / 2000; coarser shows more
e_set, e_hertz, t_hertz = restitution_grid(hertz_case, hertz_speeds, dt_hertz, 2e-5)
e_set_k, e_hooke, t_hooke = restitution_grid(hooke_case, hooke_speeds, dt_hooke, 1.8e-3)

fig, (ax_e, ax_d) = plt.subplots(1, 2, figsize=(11, 4))
ax_e.plot([0, 1], [0, 1], "k--", lw=0.8, label="e measured = e set")
ax_e.plot(e_set[:, 2], e_hertz[:, 2], "o", label="Hertz, 3.9 m/s")
ax_e.plot(e_set_k[:, 4], e_hooke[:, 4], "x", ms=8, label="Hooke, 2 m/s")
ax_e.set(xlabel="e set (coefficientRestitution)", ylabel="e measured", title="e set and got")
ax_e.legend()
for k, v in enumerate(hertz_speeds):
    ax_d.plot(e_set[:, k], e_hertz[:, k] - e_set[:, k], "o-", ms=4, label=f"Hertz, {v} m/s")
for k in (0, 4, 8):  # three of Hooke's nine speeds
    ax_d.plot(
        e_set_k[:, k], e_hooke[:, k] - e_set_k[:, k], "x:", label=f"Hooke, {hooke_speeds[k]} m/s"
    )
ax_d.axhline(0.0, c="k", lw=0.5)
ax_d.set(xlabel="e set", ylabel="e measured - e set", title="the difference")
ax_d.legend(fontsize=8, ncol=2)
plt.show()
print(
    f"largest |e measured - e set|: Hertz {np.abs(e_hertz - e_set).max():.1e}, "
    f"Hooke {np.abs(e_hooke - e_set_k).max():.1e}"
)

# %% [markdown]
# On the left the points sit on the diagonal. On the right the differences are small:
# about 1e-3 for Hertz (150 steps a contact), up to 2e-3 for Hooke (200 steps), of both
# signs, and with no trend in the speed over a factor of twenty for Hertz. So Hertz with
# LIGGGHTS' damping gives the e that was set, as Hooke does, and does so at every speed.
# What is left looks like the time step's error: irregular, because it depends on where
# the contact's start and end fall between two steps.
#
# Two checks of that reading: the converged mode (`refmodel.converged`, the same model
# without a time step, solved to a relative tolerance of 1e-12), and halving the step.


# %%
def converged_grid(case, speeds, duration):
    """The converged mode's e on the same grid, arrays (len(e), len(speeds))."""
    sweep = make_sweep(
        with_changes(case, simulation={"duration": duration}),
        [
            parse_vary(f"interactions.1-2.coefficientRestitution={E_GRID}"),
            parse_vary("impact.speed=" + ",".join(str(v) for v in speeds)),
        ],
    )
    out = [converged(member_case).restitution for _, member_case in sweep.cases()]
    return np.array(out).reshape(-1, len(speeds))


converged_hertz = converged_grid(hertz_case, [hertz_speeds[0], hertz_speeds[-1]], 2e-5)
converged_hooke = converged_grid(hooke_case, [2.0], 1.8e-3)
print(
    "converged, Hertz at 0.5 and 10 m/s: largest |e - e set| =",
    f"{np.abs(converged_hertz - e_set[:, :2]).max():.1e}",
)
print(
    f"converged, Hooke: largest |e - e set| = {np.abs(converged_hooke - e_set_k[:, :1]).max():.1e}"
)

# %% [markdown]
# ## Why Hertz gives exactly e
#
# The Hertz contact with LIGGGHTS' damping is
#
# m* δ̈ + c δ^(1/4) δ̇ + k δ^(3/2) = 0,  k = 4/3 Y* √R*,  c = 2 √(5/6) |β| √(2 Y* √R* m*).
#
# Measure time with a clock that runs as δ^(1/4), ds = δ^(1/4) dt, and take y = δ^(5/4)
# as the coordinate. Then δ̇ = (4/5) dy/ds, and the equation becomes
#
# m* y'' + c y' + (5/4) k y = 0  (' = d/ds):
#
# a linear spring-dashpot, whose damping ratio c / √(5 m* k) works out to exactly |β|;
# that is what the √(5/6) is for. y is zero when δ is, and the velocity δ̇ is 4/5 of y'
# at every instant, so the ratio of the speeds at the end and at the start is the
# linear oscillator's: e, for every speed, size and material. (Tsuji's δ^(1/4) law of
# damping has this property; LIGGGHTS' coefficient makes it restitute e itself.)
#
# The force follows too: F = -m* δ̈ = -(4/5) m* δ^(1/4) y''. It vanishes where the
# linear oscillator's force does, at the same phase of the contact, and near the end it
# falls to zero as δ^(1/4).

# %% [markdown]
# ## The time step's error
#
# Halving the step twice, on the same grids: the largest error over each grid against
# the time step over the shortest contact time of the grid.

# %%
levels = [1, 2, 4]
hertz_errors, hooke_errors = [np.abs(e_hertz - e_set)], [np.abs(e_hooke - e_set_k)]
for n in levels[1:]:
    _, e_run, _ = restitution_grid(hertz_case, hertz_speeds, dt_hertz / n, 2e-5)
    hertz_errors.append(np.abs(e_run - e_set))
    _, e_run, _ = restitution_grid(hooke_case, hooke_speeds, dt_hooke / n, 1.8e-3)
    hooke_errors.append(np.abs(e_run - e_set_k))
hertz_max = np.array([err.max() for err in hertz_errors])
hooke_max = np.array([err.max() for err in hooke_errors])
# dt over the contact time of each member, largest over the grid
ratio_hertz = np.array([dt_hertz / n / t_hertz.min() for n in levels])
ratio_hooke = np.array([dt_hooke / n / t_hooke.min() for n in levels])

fig, ax = plt.subplots(figsize=(5.5, 3.8))
ax.loglog(ratio_hertz, hertz_max, "o-", label="Hertz: largest |e - e set|")
ax.loglog(ratio_hooke, hooke_max, "x-", ms=8, label="Hooke: largest |e - e set|")
grid = np.geomspace(min(ratio_hertz.min(), ratio_hooke.min()), ratio_hooke.max(), 10)
ax.loglog(grid, grid, "k--", lw=0.8, label="dt / t_c (slope 1)")
ax.set(xlabel="time step / contact time", ylabel="error of e")
ax.legend(fontsize=8)
plt.show()
slopes = {
    name: np.polyfit(np.log(ratio), np.log(largest), 1)[0]
    for name, ratio, largest in (
        ("Hertz", ratio_hertz, hertz_max),
        ("Hooke", ratio_hooke, hooke_max),
    )
}
print(
    "error ratio per halving: Hertz",
    np.round(hertz_max[:-1] / hertz_max[1:], 2),
    "Hooke",
    np.round(hooke_max[:-1] / hooke_max[1:], 2),
)
print("fitted order:", {name: round(float(v), 2) for name, v in slopes.items()})

# %% [markdown]
# First order: each halving of the step about halves the error, and the error stays
# below dt/t_c. Velocity Verlet is of second order for smooth forces, but these are
# not smooth where a contact starts and ends: Hooke's damping force jumps from 0 to
# γ_n v at the first step in contact (and from -γ_n e v back to 0 at the last), Hertz's
# grows as δ^(1/4), whose derivatives are unbounded there. The fraction of a step
# during which the contact really acted is missed or added, an error of the order of
# one step's impulse; it depends on where the contact starts within its step, hence the
# scatter.

# %% [markdown]
# ## The tensile force at the end of a damped contact
#
# The normal force is F = k_n δ - γ_n v_n with v_n < 0 approaching: on the way out, the
# dashpot pulls the particles together while the spring still pushes them apart. Near
# the end the spring has little left and the pull wins: F < 0, an attractive force, in
# both models. LIGGGHTS keeps it (`limitForce off`, its default; `normal_model_hertz.h`
# sets F = 0 where F < 0 only with `limitForce on`), and so does the kit, which models
# the default.
#
# Two spheres head-on (the bundled `headon_pp_damped`, e = 0.5, at a relative speed of
# 2.5 m/s), run with every step sampled (`contact_series=True` keeps each particle's
# normal force and overlap); beside it the same pair elastic, and the same pair with
# Hooke (its stiffness from `characteristicVelocity` = 2.5 m/s).

# %%
pair_case = bundled("headon_pp_damped")
# every step sampled, 500 steps a contact (the bundled case takes 2000)
sample_all = {"output_every": 1, "timestep": 2e-6, "duration": 1.3e-3}
pair_runs = {
    "Hertz, e = 1": with_changes(
        pair_case,
        interactions={"1-1": {"coefficientRestitution": 1.0}},
        simulation=sample_all,
    ),
    "Hertz, e = 0.5": with_changes(pair_case, simulation=sample_all),
    "Hooke, e = 0.5": with_changes(
        pair_case,
        contact={"normal": "hooke"},
        globals={"characteristicVelocity": 2.5},
        simulation=sample_all,
    ),
}


def crossing(t, y, k):
    """The time where y, linear between samples k-1 and k, crosses 0."""
    return t[k - 1] + (t[k] - t[k - 1]) * y[k - 1] / (y[k - 1] - y[k])


def pulse(case):
    """The contact of the pair sampled every step: a dict of time since the touch (s),
    force on the first particle (N, positive repulsive), overlap (m), relative normal velocity
    (m/s, positive approaching), the touch-to-end time, the time the force crosses 0
    and the approach speed there."""
    result = run_case(case, contact_series=True)
    t = np.array(result.samples.step) * result.scene.dt
    force = np.array(result.samples.normal_force)[:, 0]
    overlap = np.array(result.samples.overlap)[:, 0]
    v = np.array(result.samples.v)
    closing = v[:, 0, 0] - v[:, 1, 0]  # the first particle is on the left
    inside = np.flatnonzero(overlap > 0)
    first, last = inside[0], inside[-1]
    # the overlap's sample just outside each end is 0 (no contact): use the distance
    gap = np.linalg.norm(
        np.array(result.samples.x)[:, 0] - np.array(result.samples.x)[:, 1], axis=1
    ) - np.array(result.samples.radius).sum(axis=1)
    t0, t1 = crossing(t, gap, first), crossing(t, gap, last + 1)
    out = {
        "t": t - t0,
        "F": force,
        "overlap": overlap,
        "closing": closing,
        "in": inside,
        "duration": t1 - t0,
        "v0": closing[first - 1],
        "F_last": force[last],
    }
    negative = inside[force[inside] < 0]
    if negative.size:
        k = negative[0]
        out["t_zero"] = crossing(t, force, k) - t0
        out["v_zero"] = -np.interp(out["t_zero"] + t0, t, closing)  # receding
        out["v_end"] = -closing[last + 1]
    return out


pulses = {name: pulse(case) for name, case in pair_runs.items()}
elastic = pulses["Hertz, e = 1"]

fig, (ax_t, ax_d) = plt.subplots(1, 2, figsize=(11, 4))
for name, p in pulses.items():
    k = np.r_[p["in"][0] - 1, p["in"], p["in"][-1] + 1]
    ax_t.plot(p["t"][k] / elastic["duration"], p["F"][k], label=name)
    ax_d.plot(p["overlap"][p["in"]] * 1e3, p["F"][p["in"]], label=name)
    if "t_zero" in p:
        ax_t.plot(p["t_zero"] / elastic["duration"], 0.0, "k|", ms=12)
ax_t.axhline(0.0, c="k", lw=0.5)
ax_t.set(
    xlabel="time since touch / elastic contact time",
    ylabel="normal force (N)",
    title="force against time (|: force zero)",
)
ax_t.legend()
ax_d.axhline(0.0, c="k", lw=0.5)
ax_d.set(xlabel="overlap (mm)", ylabel="normal force (N)", title="force against overlap")
ax_d.legend()
plt.show()

# %% [markdown]
# The elastic pulse loads and unloads along one curve and ends with the force and the
# overlap zero together. The damped ones are loops: more force on the way in, less on
# the way out, the loop's area the energy lost. Both damped curves cross zero before
# the overlap does, and the last part of each contact pulls. The ends differ: Hertz's
# pull fades to zero with δ^(1/4), while Hooke's is -γ_n e v at the last instant and
# drops to zero with the contact (it also jumps to γ_n v at the first instant).
#
# Where the force ends and where the contact ends, and the speeds:

# %%
zeta = analytic.hooke_damping_ratio(0.5)


def clipped_restitution(e):
    """The closing speed at force zero over the approach speed, for LIGGGHTS' damping
    (Hooke, and Hertz through the mapping above): exp(-2 ζ acos ζ / √(1 - ζ²)),
    ζ = |β|; with limitForce on, this is the rebound."""
    z = analytic.hooke_damping_ratio(e)
    return math.exp(-2.0 * z * math.acos(z) / math.sqrt(1.0 - z * z))


for name, p in pulses.items():
    if "t_zero" not in p:
        print(f"{name}: no tensile force; contact {p['duration'] * 1e3:.4f} ms")
        continue
    print(
        f"{name}: force zero at {p['t_zero'] / p['duration']:.4f} of the contact, "
        f"speed there {p['v_zero'] / p['v0']:.5f} v, at the end {p['v_end'] / p['v0']:.5f} v"
    )
print(
    f"closed form: speed at force zero {clipped_restitution(0.5):.5f} v; "
    f"Hooke's force zero at 2 acos(ζ)/π = {2 * math.acos(zeta) / math.pi:.4f} of the contact"
)

# %% [markdown]
# At the force's zero the particles still part at 0.550 v; the tensile stretch that
# follows slows them to 0.5 v. In the linear oscillator the force, -m* δ̈, is zero where
# ω_d t = 2 acos ζ (ω_d the damped frequency), at 2 acos(ζ)/π of the contact, and the
# speed there is exp(-2 ζ acos ζ / √(1-ζ²)) v; for Hertz the mapping puts the zero at
# the same phase of the linear oscillator's clock s, so the speed there is the same
# fraction of v, though the time (here in t) is not.
#
# What clamping does to the rebound: with `limitForce on`, LIGGGHTS sets F = 0 where
# it would pull. From the force's zero on, nothing acts, so the particles recede at the
# speed they had there; the spring force (k δ, or k δ^(3/2)) then falls faster than the
# damping force (γ_n |v_n|, or c δ^(1/4) |v_n|), so the force stays clamped to the end,
# and the rebound is the clipped e
# above, larger than the e set: 0.902 for 0.9, 0.550 for 0.5, 0.397 for 0.3. The kit
# follows LIGGGHTS' default and keeps the pull, so its e is the e set.

# %%
for e in (0.9, 0.5, 0.3, 0.1):
    print(f"e set {e}: rebound with limitForce on {clipped_restitution(e):.5f}")

# %% [markdown]
# ## LAMMPS' tsuji damping
#
# LAMMPS' `pair_style granular` damps Hertz with `damping tsuji C`:
# γ_n = α √(m* k_n), k_n = 4/3 Y* √(R* δ), with α = p(C) a polynomial fit of sixth degree
# (`refmodel.contact.lammps_damping`). LIGGGHTS' γ_n is the same law with α = √5 |β|
# (write S_n = 3/2 k_n in its formula). In the mapping above, ζ = α / √5; so any α
# restitutes exp(-π ζ / √(1-ζ²)) with ζ = α/√5, exactly.
#
# The kit's lammps dialect (`contact.dialect = "lammps"`) writes the C whose p(C) is
# √5 |β| (`tsuji_coefficient`, solved for the pair style's and the wall's evaluation
# of p): e = 0.5 needs C = 0.367, not 0.5. Run on the Hertz grid, it gives the same e.

# %%
_, e_lammps, _ = restitution_grid(hertz_case, hertz_speeds, dt_hertz, 2e-5, dialect="lammps")
print(
    f"lammps dialect against liggghts: largest |difference of e| "
    f"{np.abs(e_lammps - e_hertz).max():.1e}"
)

e_fine = np.linspace(0.12, 0.99, 60)
betas = [float(b) for b in beta_from_restitution(e_fine)]
c_written = np.array([lammps_damping.tsuji_coefficient(b, wall=True) for b in betas])


def tsuji_restitution(c):
    """The e a Hertz impact gets from LAMMPS' damping tsuji C (a wall's p), exactly."""
    z = lammps_damping.tsuji_alpha_wall(c) / lammps_damping.SQRT_FIVE
    return math.exp(-math.pi * z / math.sqrt(1.0 - z * z))


e_if_c_is_e = np.array([tsuji_restitution(c) for c in e_fine])

fig, ax = plt.subplots(figsize=(5.5, 4))
ax.plot(e_fine, c_written, label="C the kit writes for e")
ax.plot(e_fine, e_if_c_is_e, label="e got with C = e")
ax.plot([0, 1], [0, 1], "k--", lw=0.8, label="diagonal")
ax.set(xlabel="e wanted (orange: the C written)", ylabel="C, or e got")
ax.legend()
plt.show()
print(
    f"C = 0.5 gives e = {tsuji_restitution(0.5):.4f}; "
    f"α for e = 0.5: p(0.5) = {lammps_damping.tsuji_alpha_wall(0.5):.4f}, "
    f"√5|β| = {lammps_damping.tsuji_target(betas[np.argmin(abs(e_fine - 0.5))]):.4f}"
)

# %% [markdown]
# LAMMPS' documentation (`doc/src/pair_granular.rst` of the version the kit models)
# reads C as the restitution e. Read so, `damping tsuji 0.5` damps less than LIGGGHTS'
# e = 0.5: α = p(0.5) = 0.341 against √5 |β| = 0.477, √2 less to 4 % at every e, and the
# impact rebounds at 0.62. LAMMPS' maintainers have discussed a factor √2 in this fit
# against Tsuji's own data (lammps/lammps pull request 5113). The kit never writes e as
# C: it writes the C that makes LAMMPS' contact LIGGGHTS'.

# %% [markdown]
# ## LIGGGHTS beside the reference
#
# The same grid of e, for the head-on pair, in one LIGGGHTS process (`harness.check.ensemble`
# places the members apart in space) and in the reference: each member's final state is
# compared (to 1e-9 of its scale), and LIGGGHTS' restitution is read from its final
# velocities.

# %%
addon, liggghts = engine_binary("liggghts-attrition")
pair_sweep = make_sweep(
    # e = 0.1 lasts 1.6 ms
    with_changes(pair_case, simulation={"duration": 2e-3, "timestep": sample_all["timestep"]}),
    [parse_vary(f"interactions.1-1.coefficientRestitution={E_GRID}")],
)
pair_members = [case for _, case in pair_sweep.cases()]
pair_e = np.array([c.interactions["1-1"].coefficient_restitution for c in pair_members])
approach = pair_case.bodies[0].velocity[0] - pair_case.bodies[1].velocity[0]
if liggghts is not None:
    with tempfile.TemporaryDirectory() as work:
        check = check_ensemble(pair_members, addon, liggghts, Path(work))
    e_liggghts = np.array(
        [-(m.values["vx"][0] - m.values["vx"][1]) / approach for m in check.members]
    )
    e_reference = np.array([r.outcome.restitution for r in check.reference])
    print(
        f"{check.processes} LIGGGHTS process, {check.engine_s:.1f} s; all members "
        f"within tolerance: {check.passed}"
    )
    for e, lig, ref in zip(pair_e, e_liggghts, e_reference, strict=True):
        print(f"e set {e:.1f}: LIGGGHTS {lig:.6f}, reference {ref:.6f}")

    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    ax.plot(pair_e, e_liggghts - pair_e, "o", label="LIGGGHTS")
    ax.plot(pair_e, e_reference - pair_e, "k+", ms=10, label="reference")
    ax.axhline(0.0, c="k", lw=0.5)
    ax.set(xlabel="e set", ylabel="e measured - e set")
    ax.legend()
    plt.show()

# %% [markdown]
# ### Exercise 1
#
# Without `limitForce`, the e to set for a measured 0.8 is 0.8 itself (to the time
# step's error). A LIGGGHTS user switches `limitForce on` for the Hertz pair and wants
# it to rebound with e = 0.8. Which `coefficientRestitution` must they set? Find it
# by bisection on the closed form `clipped_restitution`; put it in `e_for_clamped`.

# %%
lo, hi = 0.05, 0.8  # the clamped rebound is above the e set: the answer is below 0.8
for _ in range(60):
    mid = 0.5 * (lo + hi)
    lo, hi = (mid, hi) if clipped_restitution(mid) < 0.8 else (lo, mid)
e_for_clamped = 0.5 * (lo + hi)
print(f"set e = {e_for_clamped:.5f}")

# %%
# check: a run of the pair with that e: its closing speed where the force first pulls
# (the clamped rebound) is 0.8 v, to the step's first-order error (500 steps a contact)
check_pulse = pulse(
    with_changes(
        pair_case,
        interactions={"1-1": {"coefficientRestitution": e_for_clamped}},
        simulation=sample_all,
    )
)
dt_ratio = sample_all["timestep"] / check_pulse["duration"]
clamped = check_pulse["v_zero"] / check_pulse["v0"]
assert abs(clamped - 0.8) < 2.0 * dt_ratio, (clamped, dt_ratio)
assert e_for_clamped < 0.8
print(f"e set {e_for_clamped:.5f}: speed at force zero {clamped:.5f} v")

# %% [markdown]
# ### Exercise 2
#
# A colleague writes `damping tsuji 0.8` for a sphere on a wall in LAMMPS, meaning
# e = 0.8. What restitution does the impact get? Put it in `e_got`, using the mapping
# (ζ = α/√5) and `lammps_damping.tsuji_alpha_wall`.

# %%
z = lammps_damping.tsuji_alpha_wall(0.8) / math.sqrt(5.0)
e_got = math.exp(-math.pi * z / math.sqrt(1.0 - z * z))
print(f"damping tsuji 0.8 restitutes {e_got:.4f}")

# %%
# check: asked for the C that gives e_got, the kit's inverse (a bisection on p) writes
# back 0.8, to its bisection's precision amplified by 1/|dp/dC| (~1e-15 of C)
c_back = lammps_damping.tsuji_coefficient(float(beta_from_restitution(np.array(e_got))), wall=True)
assert abs(c_back - 0.8) < 1e-12, c_back
assert e_got > 0.8  # too little damping: p(C) is about √5|β| / √2
print(f"the kit writes C = {c_back:.15f} for e = {e_got:.6f}")

# %% [markdown]
# ## Closing assertions
#
# Against the converged mode and the closed forms of the linear oscillator (Hooke, and
# Hertz through the mapping); the fixed-step runs within their first-order error.

# %%
# the continuous model restitutes e exactly, Hooke and Hertz, at 0.5 and 10 m/s alike:
# converged solves to rtol 1e-12; the bundled cases expect 1e-9 of it
assert np.abs(converged_hertz - e_set[:, :2]).max() < 1e-9
assert np.abs(converged_hooke - e_set_k[:, :1]).max() < 1e-9
# fixed steps: first order (the forces are not smooth at the contact's ends), with an
# error below one step over the contact time at every step and in every member
for errors, ratio in ((hertz_errors, ratio_hertz), (hooke_errors, ratio_hooke)):
    assert all(err.max() < r for err, r in zip(errors, ratio, strict=True)), ratio
assert all(0.7 < order < 1.3 for order in slopes.values()), slopes
# the lammps dialect's alpha is sqrt(5)|beta| to 5e-16 (lammps_damping): the same e to
# round-off of one impact
assert np.abs(e_lammps - e_hertz).max() < 1e-12
# the tensile force: damped contacts end pulling, the elastic one never pulls
hertz_damped, hooke_damped = pulses["Hertz, e = 0.5"], pulses["Hooke, e = 0.5"]
assert np.all(elastic["F"][elastic["in"]] >= 0.0) and "t_zero" not in elastic
assert hertz_damped["F_last"] < 0.0 and hooke_damped["F_last"] < 0.0
# Hooke's last force is -gamma_n e v: k_n delta of the last step adds at most
# k_n e v dt, a fraction omega0 dt / (2 zeta) of it (plus the step's first-order error)
m_pair = analytic.effective(
    *(analytic.sphere_mass(2 * b.radius, b.density) for b in pair_case.bodies)
)
r_pair = analytic.effective(*(b.radius for b in pair_case.bodies))
mat = pair_case.material(1)
y_pair = analytic.youngs_eff(
    mat.youngs_modulus, mat.poissons_ratio, mat.youngs_modulus, mat.poissons_ratio
)
kn_pair = float(analytic.hooke_stiffness(m_pair, r_pair, y_pair, 2.5))
gamma_pair = 2.0 * zeta * math.sqrt(m_pair * kn_pair)
omega_dt = math.sqrt(kn_pair / m_pair) * sample_all["timestep"]
pull = -gamma_pair * 0.5 * hooke_damped["v0"]
assert abs(hooke_damped["F_last"] / pull - 1.0) < omega_dt / (2 * zeta) + omega_dt
# the force zero precedes the contact's end; the speed there is the clipped e of the
# linear oscillator, in both models, to the first-order error (500 steps a contact)
tol = 2.0 * sample_all["timestep"] / elastic["duration"]
for p in (hertz_damped, hooke_damped):
    assert p["t_zero"] < p["duration"]
    assert abs(p["v_zero"] / p["v0"] - clipped_restitution(0.5)) < tol
    assert abs(p["v_end"] / p["v0"] - 0.5) < tol
assert abs(hooke_damped["t_zero"] / hooke_damped["duration"] - 2 * math.acos(zeta) / math.pi) < tol
# LAMMPS' tsuji fit read with C = e damps sqrt(2) less than LIGGGHTS (a fit: to 5 %)
assert np.all(e_if_c_is_e > e_fine)
alpha_ratio = [
    lammps_damping.tsuji_target(b) / lammps_damping.tsuji_alpha_wall(e)
    for b, e in zip(betas, e_fine, strict=True)
]
assert np.all(np.abs(np.array(alpha_ratio) / math.sqrt(2.0) - 1.0) < 0.05), alpha_ratio
# LIGGGHTS itself: every member equals the reference, and restitutes e within a step
if liggghts is not None:
    assert check.passed, [m.worst_quantity for m in check.members]
    # (first order, as the reference: below dt / t_c, 500 steps a contact)
    assert np.all(np.abs(e_liggghts - pair_e) < sample_all["timestep"] / elastic["duration"])
