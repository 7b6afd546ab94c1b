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
# # Oblique impact: sticking, sliding, and two codes
#
# ## Learning goals
#
# After this notebook you can
#
# - run Chung & Ooi's test 4, an alumina sphere striking a rigid plane at every angle
#   from 5 to 85 degrees, as one ensemble of the reference model;
# - predict its tangential restitution, rebound spin and rebound angle in gross sliding
#   from rigid-body impulse theory, and see where that theory stops;
# - explain why a DEM contact with a tangential spring sends the contact point back
#   reversed at moderate angles, and why it keeps sliding a few degrees below the
#   rigid-body limit;
# - say which arithmetic choice of LAMMPS makes which part of its difference from
#   LIGGGHTS, by turning the kit's dialect switches one at a time.
#
# ## The idea
#
# A sphere (mass m, radius R, I = 2/5 m R²) meets a plane at speed v, θ from the
# normal: v_n = v cos θ into the plane, v_t = v sin θ along it. The normal impulse
# J_n = (1 + e) m v_n turns v_n into e v_n. Friction gives a tangential impulse J_t of at
# most μ J_n. That impulse slows the centre by J_t / m and spins the sphere up:
# ωR grows by J_t R² / I = 5/2 J_t / m. The slip of the contact point, u = v_t − ωR, so
# falls by 7/2 J_t / m.
#
# If u is still forward when the sphere leaves, friction was μ F_n all along (gross
# sliding) and J_t = μ J_n. That needs v_t ≥ 7/2 μ (1 + e) v_n, or with the normalised
# incidence χ = tan θ / (μ (1 + e)): χ ≥ 7/2. Then everything follows from μ and e:
#
# - centre: v_t' / v_t = 1 − 1/χ, and the rebound angle tan θ' = (tan θ − μ (1 + e)) / e;
# - spin: ω'R / v_n = 5/2 μ (1 + e), the same at every angle;
# - contact point: e_t = (v_t' − ω'R) / v_t = 1 − 7/(2χ), Chung & Ooi's tangential
#   restitution.
#
# Below 7/2 a rigid sphere stops slipping during the impact and leaves rolling, e_t = 0.
# A DEM contact is not rigid, and that is where it gets interesting.

# %%
import math
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from harness import codes, dumped_column, engine_binary, place
from refmodel import (
    SWEEPS_DIR,
    analytic,
    closed_forms,
    dialect,
    load_sweep_file,
    make_sweep,
    parse_case,
    parse_vary,
    run_case,
    run_members,
    with_changes,
)

# %% [markdown]
# ## The sweep
#
# The kit bundles the case (`chung_ooi_4_alumina_oblique`: 5 mm alumina, 3.9 m/s,
# e = 0.98, μ = 0.092, on a plane 10⁴ times stiffer than the sphere) and a sweep of it,
# 21 angles from 5 to 85 degrees. `impact.angle` turns the velocity in the case's
# impact frame (n the plane's normal, t the direction of the tangential approach).
# All 21 members share their time step and contact model, so the reference runs them
# side by side as one vectorised ensemble.

# %%
sweep = load_sweep_file(SWEEPS_DIR / "chung_ooi_4_angles.toml")
frame = sweep.frame
members, cases = zip(*sweep.cases(), strict=True)
angles = np.array([m.values[0] for m in members])
print(sweep.case.description)

touch = closed_forms.first_touch(sweep.case, 0)
mu, e = touch.interaction.coefficient_friction, touch.interaction.coefficient_restitution
radius, speed = sweep.case.bodies[0].radius, frame.speed
theta = np.radians(angles)
v_n, v_t = speed * np.cos(theta), speed * np.sin(theta)
chi = analytic.normalised_incidence(np.tan(theta), mu, e)
sliding = chi >= analytic.OBLIQUE_SLIDING_FROM  # the rigid-body theory's gross sliding

reference = run_members(cases)
print(f"{len(cases)} members, {cases[0].simulation.steps} steps each")


def rebound(v, omega, theta=theta, mu=mu):
    """What a sphere leaves with, from its final velocity (M, 3) m/s and spin (M, 3)
    rad/s, member by member at incidences ``theta`` (rad) with friction ``mu``: the
    centre's and the contact point's tangential restitution, the spin ω'R/v_n, tan of
    the rebound angle, the normal restitution, and the tangential impulse over μ times
    the normal one (1 in gross sliding)."""
    vn, vt = speed * np.cos(theta), speed * np.sin(theta)
    vt_after, vn_after = v @ frame.tangent, v @ frame.normal
    spin = omega @ frame.spin_axis * radius  # ω'R, positive rolling along t
    return {
        "centre": vt_after / vt,
        "e_t": (vt_after - spin) / vt,
        "spin": spin / vn,
        "rebound_tan": vt_after / vn_after,
        "e": vn_after / vn,
        "impulse_ratio": (vt - vt_after) / (mu * (vn + vn_after)),
    }


def final(results, body=0):
    """The final velocities and spins of one body of each member (refmodel.integrate.ensemble)."""
    return np.array([r.v[body] for r in results]), np.array([r.omega[body] for r in results])


ref = rebound(*final(reference))

# %% [markdown]
# ## Tangential restitution, spin and rebound angle
#
# The closed form (`refmodel.analytic.oblique_rigid_rebound`) has two branches: gross
# sliding above χ = 7/2 (the grey line), and the rigid sphere that leaves rolling below
# it.

# %%
fine_angles = np.linspace(1.0, 89.0, 400)
rigid = analytic.oblique_rigid_rebound(np.tan(np.radians(fine_angles)), mu, e)
edge = math.degrees(math.atan(analytic.OBLIQUE_SLIDING_FROM * mu * (1.0 + e)))
curves = [
    ("e_t", rigid.contact_tangential_restitution, "tangential restitution e_t"),
    ("spin", rigid.spin, "spin ω'R / v_n"),
    ("rebound_tan", np.degrees(np.arctan(rigid.rebound_tan)), "rebound angle θ' (deg)"),
]
fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
for ax, (key, closed, label) in zip(axes, curves, strict=True):
    measured = np.degrees(np.arctan(ref[key])) if key == "rebound_tan" else ref[key]
    ax.plot(angles, measured, "o", ms=4, label="reference")
    ax.plot(fine_angles, closed, "k-", lw=0.8, label="rigid body")
    ax.axvline(edge, c="grey", lw=0.5)
    ax.set(xlabel="incidence θ (deg)", ylabel=label)
axes[0].legend()
plt.tight_layout()
plt.show()

# %% [markdown]
# Above the grey line the points sit on the curves: the spin is flat at 5/2 μ (1 + e),
# the rebound angle lags the incidence by the friction, and e_t climbs towards 1 as the
# tangential motion dwarfs what friction can take. Below it the rigid theory is wrong
# in a telling way: the contact point does not leave at rest but going *backwards*
# (e_t down to −0.32 near 20 degrees), and at the smallest angles forwards again
# (+0.83 at 5 degrees). Between 10 and 30 degrees the spin overshoots the rolling line
# and the sphere leaves closer to the normal than a rolling one would; at 5 degrees
# both go the other way.

# %% [markdown]
# ### Exercise 1
#
# From μ, e and the sphere's inertia alone (I = 2/5 m R²), compute the incidence in
# degrees above which a *rigid* sphere slides through the whole impact. Put it in
# `rigid_edge`.

# %%
spin_per_impulse = 1.0 / 0.4  # ωR gained per unit J_t / m: R² m / I
rigid_edge = math.degrees(math.atan((1.0 + spin_per_impulse) * mu * (1.0 + e)))

# %%
# check: the rigid-body theory's limit, and the sweep's members on either side of it:
# every member above it slides throughout (impulse ratio 1 to 2e-4: the damped
# contact's last steps, explained below), the nearest one below it does not
assert abs(rigid_edge - math.degrees(math.atan(3.5 * mu * (1 + e)))) < 1e-9, rigid_edge
above, below = angles > rigid_edge, angles < rigid_edge
assert np.all(np.abs(ref["impulse_ratio"][above] - 1.0) < 2e-4)
assert ref["impulse_ratio"][below][-1] < 1.0 - 1e-3
print(f"rigid edge {rigid_edge:.3f} deg; members from {angles[above][0]:g} deg slide")

# %% [markdown]
# ## The tangential spring
#
# LIGGGHTS' history model (the mechanics of the kit's `history/attrition`) keeps a
# spring at each contact: every step it is stretched by the slip u Δt, and it pushes back
# with −k_t ξ, cut to Coulomb's μ |F_n| when it would exceed it (the cut is sliding).
# Its stiffness is Mindlin's for a stuck circular contact of radius a = √(R δ),
# k_t = 8 G* a, beside the normal tangent stiffness k_n = 2 Y* a of Hertz. Both grow
# with a in step, so their ratio is a material constant,
# κ = k_t / k_n = 4 G* / Y* = 2 (1 − ν) / (2 − ν) for a sphere on a rigid plane.
#
# This is the picture of Maw, Barber and Fawcett (1976). While the contact sticks, the
# contact point's tangential motion is an oscillator: stiffness κ k_n against the
# inertia the contact point feels, m / (1 + m R² / I) = 2/7 m. Its natural rate is of
# order √(7κ/2) ≈ 1.7 times that of the normal motion (stiffness k_n, mass m), so a
# stuck spring has time for most of a swing within one impact. The spring first takes
# the slip up, then gives it back: pushed by the relaxing spring, the contact point
# moves backwards, and whatever the spring still holds when the sphere leaves decides
# e_t. How each impact goes is best seen in the ratio of the two impulses of each step,
# F_t / (μ F_n): +1 while the contact slides forwards (friction brakes the sphere), −1
# while it slides the other way (the spring, stretched backwards, drives the sphere
# forwards), in between stuck.

# %%
nu = sweep.case.material(sweep.case.bodies[0].type).poissons_ratio
kappa = 4.0 * touch.g_eff / touch.y_eff
print(f"κ = {kappa:.4f} (2 (1 − ν) / (2 − ν) = {2 * (1 - nu) / (2 - nu):.4f}, ν = {nu})")

# five spheres in one run, 3 diameters apart along y so that they never meet
traced_angles = [5.0, 13.0, 21.0, 29.0, 45.0]
data = sweep.case.model_dump(by_alias=True, exclude_unset=True, mode="json")
data.pop("expect")
ball = data["particles"][0]
data["particles"] = [
    {
        **ball,
        "position": [0.0, 6.0 * radius * k, ball["position"][2]],
        "velocity": frame.velocity(speed, a).tolist(),
    }
    for k, a in enumerate(traced_angles)
]
traced = run_case(parse_case(data, "traced"), trace=True).trajectory
dv = np.diff(traced.v, axis=0)  # each step's impulse over m, (S-1, N, 3)
# steps in contact, but for the few at either end whose normal impulse is tiny
kicked = dv[:, :, 2] > 1e-3 * dv[:, :, 2].max(axis=0)

fig, ax = plt.subplots(figsize=(7, 3.8))
for k, a in enumerate(traced_angles):
    steps = np.flatnonzero(kicked[:, k])
    phase = (steps - steps[0]) / (steps[-1] - steps[0])
    ratio = -dv[steps, k, 0] / (mu * dv[steps, k, 2])
    ax.plot(phase, ratio, lw=1, label=f"{a:g}°")
ax.set(xlabel="time in contact / contact time", ylabel="F_t / (μ F_n)", ylim=(-1.3, 1.3))
ax.legend(ncol=5, fontsize=8, loc="lower left")
plt.show()

# %% [markdown]
# At 45 degrees the ratio is 1 from touch to parting. At 29 degrees it is 1 until the
# last few per cent of the contact, then swings over to −1. At 21, 13 and 5 degrees the
# contact slides forwards, sticks once the slip is used up (the earlier, the smaller the
# angle), and the ratio passes through 0 as the spring relaxes and is stretched the
# other way, until it slides backwards for the rest of the contact. The excursions
# above 1 in the first steps (clearest at 5 degrees) are LIGGGHTS' Coulomb cap: it
# bounds the spring's force, and while the spring is below μ |F_n| the contact counts as
# stuck and the tangential damping force comes on top, which can exceed μ |F_n|.
#
# ## Where gross sliding really ends
#
# The rigid limit assumes sliding stops when u reaches 0. With a spring it stops when
# the slip no longer keeps the spring at its Coulomb length s = μ F_n / k_t. For the
# elastic Hertz force s = μ Y* δ / (6 G*) = 2μ/(3κ) · δ: it lengthens while the sphere
# presses in and shortens as it leaves, at the rate (2μ/(3κ)) dδ/dt. The contact keeps
# sliding while u ≥ (2μ/(3κ)) dδ/dt, and while it slides friction is exactly μ F_n, so
# every rigid-body sliding formula still holds. The difference u − (2μ/(3κ)) dδ/dt
# only falls during the impact (its rate is (F_n/m)(2μ/(3κ) − 7/2 μ) < 0), so the last
# instant decides: u = v_t − 7/2 μ (1 + e) v_n against dδ/dt = −e v_n. Gross sliding
# holds down to
#
# $$ \tan\theta_c = \mu \left( \tfrac{7}{2}(1 + e) - \tfrac{2e}{3\kappa} \right), $$
#
# that is χ_c = 7/2 − 2e / (3κ (1 + e)). Between θ_c and the rigid edge the shrinking
# spring gives the slip room to reverse while the contact still slides: e_t = 1 − 7/(2χ)
# is negative there and still exact.
#
# The test: a fine sweep across the edge, once with the case's e = 0.98 and once
# elastic (e = 1, no damping), as one ensemble (the restitution is an interaction, which
# members may differ in). In gross sliding the impulse ratio J_t / (μ J_n) is 1.


# %%
def compliant_edge(mu, e, kappa=kappa):
    """θ_c (deg): the smallest incidence at which the spring-contact slides throughout."""
    return math.degrees(math.atan(mu * (3.5 * (1.0 + e) - 2.0 * e / (3.0 * kappa))))


edge_sweep = make_sweep(
    sweep.case,
    [
        parse_vary("interactions.1-2.coefficientRestitution=0.98,1"),
        parse_vary("impact.angle=linspace:27:34:71"),
        parse_vary("simulation.duration=2.4e-5"),
    ],
)
edge_members, edge_cases = zip(*edge_sweep.cases(), strict=True)
edge_e = np.array([m.values[0] for m in edge_members])
edge_theta = np.radians([m.values[1] for m in edge_members])
edge_ratio = rebound(*final(run_members(edge_cases)), edge_theta)["impulse_ratio"]
edge_scan = {}
for restitution in (0.98, 1.0):
    on = edge_e == restitution
    edge_scan[restitution] = (np.degrees(edge_theta[on]), edge_ratio[on])
    print(
        f"e = {restitution}: θ_c = {compliant_edge(mu, restitution):.3f} deg, "
        f"rigid edge {math.degrees(math.atan(3.5 * mu * (1 + restitution))):.3f} deg"
    )

fig, ax = plt.subplots(figsize=(7, 3.8))
for restitution, (a, ratio) in edge_scan.items():
    line = ax.semilogy(a, np.maximum(np.abs(1.0 - ratio), 1e-16), ".-", label=f"e = {restitution}")
    ax.axvline(compliant_edge(mu, restitution), c=line[0].get_color(), ls="--", lw=0.8)
ax.axvline(edge, c="grey", lw=0.8, label="rigid edge (e = 0.98)")
ax.set(xlabel="incidence θ (deg)", ylabel="|1 − J_t / (μ J_n)|")
ax.legend()
plt.show()

# %% [markdown]
# The elastic contact slides throughout, to the last bit (10⁻¹⁵), from between 29.8 and
# 29.9 degrees on, where θ_c says 29.83 (a finer scan finds the onset 0.02 degrees
# early: LIGGGHTS' lever R − δ/2 for the torque spins the sphere slower by about δ/R,
# which the estimate leaves out). Below θ_c the contact sticks in its last instants,
# and the impulse ratio falls away smoothly. The damped contact (e = 0.98) has a floor
# of about 10⁻⁴: in its last steps the damping force (which fades as δ^(1/4), slower than
# the elastic δ^(3/2)) makes the net normal force attractive, the normal impulse
# shrinks a little while friction μ |F_n| still acts. Its sliding reaches a little
# further down than the elastic estimate, as the damping enters the Coulomb length too.
# Either way, in the 3 degrees between θ_c and the rigid edge, where a rigid sphere
# would stop slipping, the DEM contact slides throughout, and the sliding formulas,
# continued below χ = 7/2, still hold.

# %% [markdown]
# ### Exercise 2
#
# Raise the friction to μ = 0.2 and make the contact elastic (e = 1). Using the spring
# picture above (κ does not change), predict the incidence θ_c in degrees from which
# the contact slides throughout. Put it in `predicted_edge`.

# %%
predicted_edge = math.degrees(math.atan(0.2 * (3.5 * 2.0 - 2.0 / (3.0 * kappa))))

# %%
# check: four angles around the prediction, as one ensemble. 0.05 deg above it the
# impulse ratio is 1 to round-off; 0.15 deg below it is not. The margins: the lever
# R - delta/2 of LIGGGHTS shifts the edge by about delta_max/R of the spin, 0.02 deg.
probe = with_changes(
    sweep.case,
    interactions={"1-2": {"coefficientFriction": 0.2, "coefficientRestitution": 1.0}},
    simulation={"duration": 2.4e-5},
)
offsets = np.array([-0.3, -0.15, 0.05, 0.3])
probe_angles = ",".join(f"{a:.6f}" for a in predicted_edge + offsets)
probe_sweep = make_sweep(probe, [parse_vary(f"impact.angle={probe_angles}")])
probe_theta = np.radians([m.values[0] for m in probe_sweep.members()])
probe_runs = run_members([c for _, c in probe_sweep.cases()])
ratio = rebound(*final(probe_runs), probe_theta, mu=0.2)["impulse_ratio"]
assert np.all(np.abs(ratio[offsets > 0] - 1.0) < 1e-12), ratio
assert np.all(ratio[offsets < 0] < 1.0 - 1e-6), ratio
print(f"θ_c = {predicted_edge:.3f} deg; impulse ratio - 1 there:", ratio - 1.0)

# %% [markdown]
# ## How LAMMPS computes the same laws
#
# LAMMPS' `pair_style granular` with `fix wall/gran granular` has the same Hertz force
# and the same history spring, but computes six things its own way. The kit names each
# a switch of a dialect (`refmodel.contact.dialect`; docs/model.md, "Dialects", has the
# source lines), and a case runs in either with `contact.dialect`:

# %%
for switch, value in dialect.LAMMPS.differences(dialect.LIGGGHTS).items():
    print(f"{switch:16s} LIGGGHTS {getattr(dialect.LIGGGHTS, switch):18s} LAMMPS {value}")

# %% [markdown]
# To see which switch makes which part of the difference, run the liggghts dialect with
# one switch at a time turned to LAMMPS' value (`LIGGGHTS.but(slip_arm="radius")` ...).
# `harness.codes.runs.one_switch_dialects` registers those six dialects for a block and
# removes them after it. Each dialect is an ensemble of its own (members share their
# contact model), so the whole sweep in the lammps dialect and in the six is seven more
# vectorised runs.


# %%
def outcomes(results, theta=theta):
    """rebound() of each member, with its sphere's final velocity and spin, abrasive
    wear (volume fraction) and its first contact's largest overlap (m)."""
    v, omega = final(results)
    out = rebound(v, omega, theta)
    out["v"], out["omega"] = v, omega
    out["abrasive"] = np.array([r.abrasive[0] for r in results])
    out["max_overlap"] = np.array([r.outcome.max_overlap for r in results])
    return out


by_dialect = {"liggghts": outcomes(reference)}
with codes.one_switch_dialects() as names:
    print("one switch at a time:", ", ".join(names.values()))
    runs = {"lammps": "lammps", **names}
    dialect_cases = [with_changes(c, contact={"dialect": d}) for d in runs.values() for c in cases]
    dialect_results = run_members(dialect_cases)
for k, source in enumerate(runs):
    by_dialect[source] = outcomes(dialect_results[k * len(cases) : (k + 1) * len(cases)])


def change(source, key):
    """What ``source`` changes in ``key`` from the liggghts dialect, member by member."""
    return by_dialect[source][key] - by_dialect["liggghts"][key]


switches = list(names)
remainder = {
    key: change("lammps", key) - sum(change(s, key) for s in switches) for key in ("spin", "e_t")
}
idle = [s for s in switches if not np.any(change(s, "spin")) and not np.any(change(s, "e_t"))]
print("switches that change nothing here:", idle)

# %% [markdown]
# ## LIGGGHTS and LAMMPS themselves
#
# The attribution holds only if the dialects are the codes. The two programs run the
# whole sweep too, each in one process: `harness.check.ensemble.place` sets the 21 spheres
# side by side on one plane, far enough apart never to meet (as `attrition check
# --sweep` runs a sweep in an engine), and the final state of each is read back. The
# add-on `liggghts-attrition` computes the wear itself; LAMMPS has none, and the kit
# post-processes it from LAMMPS' own contacts of every step (harness/engines/postprocess.py).


# %%
def run_code(name, cases=cases):
    """The final velocity, spin and abrasive wear of each member's sphere as the code
    ``name`` computes it, all members in one process; None if it is not installed."""
    engine, binary = engine_binary(name)
    if binary is None:
        return None
    placed = place(cases, name.replace("-", "_") + "_sweep")
    with tempfile.TemporaryDirectory(prefix="nb04-") as workdir:
        end = engine.run(binary, placed.case, Path(workdir)).frames()[-1]
    assert end.step == placed.case.simulation.steps, f"{name} stopped at step {end.step}"
    last, rows = end.columns, placed.first
    v, omega = dumped_column(last, "v")[rows], dumped_column(last, "omega")[rows]
    return {"v": v, "omega": omega, "abrasive": last["f_attrition_abrasive"][rows]}


in_code = {"liggghts": run_code("liggghts-attrition"), "lammps": run_code("lammps")}


def dialect_error(code):
    """The largest difference between the code and the reference in its dialect, over
    each quantity's scale: the impact speed, it over R, the largest wear."""
    ours, theirs = by_dialect[code], in_code[code]
    return max(
        np.abs(theirs["v"] - ours["v"]).max() / speed,
        np.abs(theirs["omega"] - ours["omega"]).max() * radius / speed,
        np.abs(theirs["abrasive"] - ours["abrasive"]).max() / ours["abrasive"].max(),
    )


errors = {code: dialect_error(code) for code, run in in_code.items() if run is not None}
for code, error in errors.items():
    print(f"{code}: largest difference from the {code} dialect {error:.1e} of the scale")

# %% [markdown]
# ## Which switch makes which difference
#
# The spin (relative to LIGGGHTS') and the tangential restitution (an absolute
# difference: e_t crosses zero twice) of LAMMPS against LIGGGHTS, and each switch's
# share alone. The dotted line is a closed form for the torque arm in gross sliding,
# below; the crosses are the two programs themselves where they are installed.

# %%
# a wall contact's torque arm: LIGGGHTS R - δ/2, LAMMPS R. In gross sliding the spin is
# μ/I times the integral of arm·F_n, so LAMMPS' is larger by (d/2)/(R - d/2), with d
# the force-weighted mean overlap, B(7/5, 1/2)/2 δ_max for a Hertz pulse
hertz_mean = math.gamma(1.4) * math.gamma(0.5) / math.gamma(1.9) / 2.0  # B(7/5, 1/2) / 2
mean_overlap = hertz_mean * by_dialect["liggghts"]["max_overlap"]
arm_estimate = (mean_overlap / 2.0) / (radius - mean_overlap / 2.0)

spin_base = by_dialect["liggghts"]["spin"]
acting = [s for s in switches if s not in idle]
fig, (ax_s, ax_e) = plt.subplots(1, 2, figsize=(12, 4))
ax_s.plot(angles, change("lammps", "spin") / spin_base, "k-", lw=2, label="lammps dialect: all")
ax_e.plot(angles, change("lammps", "e_t"), "k-", lw=2, label="lammps dialect: all")
for s in acting:
    ax_s.plot(angles, change(s, "spin") / spin_base, ".-", label=s)
    ax_e.plot(angles, change(s, "e_t"), ".-", label=s)
ax_s.plot(angles, remainder["spin"] / spin_base, "--", c="grey", label="remainder")
ax_e.plot(angles, remainder["e_t"], "--", c="grey", label="remainder")
ax_s.plot(angles[sliding], arm_estimate[sliding], "k:", label="torque arm, closed form")
if all(run is not None for run in in_code.values()):
    codes_out = {c: rebound(run["v"], run["omega"]) for c, run in in_code.items()}
    ax_s.plot(
        angles,
        codes_out["lammps"]["spin"] / codes_out["liggghts"]["spin"] - 1,
        "kx",
        label="LAMMPS − LIGGGHTS",
    )
    ax_e.plot(
        angles,
        codes_out["lammps"]["e_t"] - codes_out["liggghts"]["e_t"],
        "kx",
        label="LAMMPS − LIGGGHTS",
    )
for ax in (ax_s, ax_e):
    ax.axvline(edge, c="grey", lw=0.5)
    ax.set_yscale("symlog", linthresh=1e-4)
    ax.set_xlabel("incidence θ (deg)")
ax_s.set_ylabel("spin, relative change")
ax_e.set_ylabel("e_t, change")
ax_s.legend(fontsize=7)
ax_e.legend(fontsize=7)
plt.tight_layout()
plt.show()

# %% [markdown]
# What the switches do on a plane:
#
# - **`history_update`** and **`pair_history`** change nothing, to the last bit. LAMMPS
#   turns the spring into the new tangent plane before adding to it; a plane's normal
#   never turns. It clears a pair's spring as soon as the pair parts; there is no pair.
# - **`damping`** changes only round-off (10⁻¹⁵): the kit gives LAMMPS the coefficient of
#   its `tsuji` damping whose α is LIGGGHTS' damping to the last bits.
# - **`slip_arm`**: LAMMPS takes the rotation's part of the slip with the lever R,
#   LIGGGHTS with R − δ/2, the distance to the contact point. While the contact sticks
#   the spring integrates that slip, so the lever matters (−0.8 % of the spin at
#   5 degrees). While it slides, friction is μ F_n however fast it slips: above the edge
#   it changes nothing but in the last sticking instants (10⁻⁸).
# - **`wall_torque_arm`**: friction turns the sphere about the lever of its torque, R in
#   LAMMPS, R − δ/2 in LIGGGHTS. In gross sliding this is the whole difference: LAMMPS
#   spins faster by (d/2)/(R − d/2), d = B(7/5, 1/2)/2 δ_max ≈ 0.82 δ_max the overlap
#   weighted by the force (the dotted line: 0.11 % at 33 degrees, falling with v_n, and
#   so δ_max, to 0.02 % at 85). The centre's tangential velocity does not change (the
#   force is the same; but for 10⁻⁷ near the edge, from the last sticking steps), the
#   contact point's does.
# - **`coulomb_cap`**: LIGGGHTS caps the spring's force at μ |F_n| and adds the
#   tangential damping while stuck; LAMMPS caps the sum of the two and shortens the
#   spring to match. It matters where the contact sticks (+8 % of the small spin at
#   5 degrees), and in gross sliding only in the first steps, whether they stick
#   depending on where the touch falls within a step (up to 10⁻⁴, at some angles 0).
#
# The single switches add up to the whole where they act on different parts of the
# impact; what is left (the remainder) is where they act together: −2 % of the spin at
# 5 degrees, where one switch moves the moment the contact sticks and the others change
# what happens after it; below 10⁻³ of the whole in gross sliding. The crosses, where the two
# codes ran, lie on the reference's line: the differences of the programs are those of
# the dialects, and the attribution carries over to them.

# %% [markdown]
# ## Closing assertions
#
# Against the rigid-body closed form, the spring-contact edge derived above, the torque
# arm's closed form, and LIGGGHTS and LAMMPS themselves.

# %%
closed = analytic.oblique_rigid_rebound(np.tan(theta[sliding]), mu, e)
arm = 1.0 - mean_overlap[sliding] / (2.0 * radius)  # LIGGGHTS' mean torque arm over R
# the plane decouples the normal motion: e at every angle within test 3's time-step
# error of the damped contact (first order in dt, 3e-5 measured at the case's t_c/315)
assert np.all(np.abs(ref["e"] / e - 1.0) < 1e-4), ref["e"]
# gross sliding: friction is μ|F_n| throughout, J_t = μ J_n but for the last steps'
# attractive normal force (up to 1.2e-4 measured, explained above): bound 2e-4. With
# that and e to 1e-4, v_t'/v_t = 1 - J_t / (m v_t) is the closed form to (3e-4)/χ < 1e-4
assert np.all(np.abs(ref["impulse_ratio"][sliding] - 1.0) < 2e-4)
assert np.all(np.abs(ref["centre"][sliding] - closed.tangential_restitution) < 1e-4)
# the spin 5/2 μ (1 + e) v_n / R, with LIGGGHTS' torque arm R - d/2: to the same 3e-4
assert np.all(np.abs(ref["spin"][sliding] / (closed.spin * arm) - 1.0) < 3e-4)
# the rebound angle, tan θ' = v_t' / (e v_n): the centre's 1e-4 over it and e's 1e-4
assert np.all(np.abs(ref["rebound_tan"][sliding] / closed.rebound_tan - 1.0) < 3e-4)
# e_t = v_t'/v_t - ω'R/v_t: the centre's 1e-4 and the spin's 3e-4 of 5/2 μ(1+e)/tan θ
# (at most 0.7): 3.1e-4
e_t_closed = closed.tangential_restitution - closed.spin * arm / np.tan(theta[sliding])
assert np.all(np.abs(ref["e_t"][sliding] - e_t_closed) < 4e-4)

# the spring contact's edge of gross sliding, elastic: sliding to round-off from 0.05 deg
# above θ_c, not from 0.15 deg below (the lever R - δ/2 moves it by 0.02 deg, above)
elastic_angles, elastic_ratio = edge_scan[1.0]
theta_c = compliant_edge(mu, 1.0)
assert np.all(np.abs(elastic_ratio[elastic_angles >= theta_c + 0.05] - 1.0) < 1e-12)
assert np.all(elastic_ratio[elastic_angles <= theta_c - 0.15] < 1.0 - 1e-6)
# damped (the case): it slides throughout (2e-4, as above) between θ_c and the rigid edge
damped_angles, damped_ratio = edge_scan[0.98]
between = (damped_angles >= compliant_edge(mu, e) + 0.05) & (damped_angles < edge)
assert between.sum() >= 20 and np.all(np.abs(damped_ratio[between] - 1.0) < 2e-4)

# the switches in gross sliding: those that cannot act on a plane change nothing; the
# damping round-off; the slip arm only in the last sticking steps; the torque arm's
# spin change is its closed form, to 1e-3 (the elastic pulse's d for a damped one,
# O(β²) ~ 4e-5, and the last steps: 5e-4 measured at the edge), and it leaves the
# centre's velocity as it was but for those last steps (1.3e-7 measured)
for s in ("history_update", "pair_history"):
    assert not np.any(change(s, "spin")) and not np.any(change(s, "centre")), s
assert np.all(np.abs(change("damping", "spin") / spin_base) < 1e-12)
assert np.all(np.abs(change("slip_arm", "spin")[sliding] / spin_base[sliding]) < 1e-7)
torque_arm = change("wall_torque_arm", "spin")[sliding] / spin_base[sliding]
assert np.all(np.abs(torque_arm / arm_estimate[sliding] - 1.0) < 1e-3), torque_arm
assert np.all(np.abs(change("wall_torque_arm", "centre")[sliding]) < 1e-6)  # the same
# ... and the whole spin difference is the torque arm's and the cap's, to 1e-3 of it:
# the cap acts in the first steps, the arm over the whole slide, so they hardly meet
# (the remainder, 2e-4 of the whole at most, measured, at the edge)
whole = change("lammps", "spin")[sliding]
parts = change("wall_torque_arm", "spin")[sliding] + change("coulomb_cap", "spin")[sliding]
assert np.all(np.abs(whole - parts) <= 1e-3 * np.abs(whole))

# the codes: each equals the reference in its dialect, velocity, spin and wear, to 1e-9
# of the scale (codes.DIALECT_TOLERANCE; the mechanics agree bit for bit)
for code, error in errors.items():
    assert error <= codes.DIALECT_TOLERANCE, (code, error)
if len(errors) == 2:  # so LAMMPS - LIGGGHTS is lammps - liggghts, by the same bound:
    # the spin's ω'R/v_n twice 1e-9 speed/v_n, e_t's two terms twice 1e-9 speed/v_t
    bounds = {"spin": 2e-9 * speed / v_n, "e_t": 4e-9 * speed / v_t}
    for key, bound in bounds.items():
        programs = codes_out["lammps"][key] - codes_out["liggghts"][key]
        assert np.all(np.abs(programs - change("lammps", key)) <= bound), key
