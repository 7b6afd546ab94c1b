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
# # A small assembly: the sheared bed
#
# ## Learning goals
#
# After this notebook you can
#
# - run a bed of 192 spheres on a moving floor and read its per-particle wear, split
#   into the erosive part (impacts) and the abrasive part (sliding);
# - say why the abrasion piles up in the layer that touches the moving floor, estimate
#   its rate from Archard's law, the bed's weight and the floor's speed, and split it
#   exactly into the floor's part and the rest;
# - list the stages a case runs (`attrition run --explain`), turn them on one at a
#   time, and read what each costs as a ratio against the mechanics alone;
# - hold the bed's wear against LIGGGHTS itself, and its bookkeeping against the impacts
#   it logged;
# - explain why a coarse-grained parcel does not wear like the particles it stands for,
#   with the exponents worked out from the two wear laws and checked by runs.
#
# ## The idea
#
# In a single impact everything happens at one contact. In an assembly the wear of a
# particle is the sum over all the contacts it has had, and those differ a great deal:
# the model's abrasion is ξ_a = α_a |F_n| Δs per step, so a contact wears fast only
# where a large normal force meets a large slip. In a bed sheared from below, both meet
# at the floor: the bottom layer carries the weight of everything above it, and the
# floor slides under it. Erosion, ξ_e = α_e u² ρ_p d_p once at the start of each contact,
# goes instead wherever contacts open and close again: throughout the jostling bed.
#
# An assembly also costs more than a pair. Each wear stage is work done for every
# contact at every step, and the kit only runs the stages a case calls for; so it is
# worth knowing which ones run and what each adds.

# %%
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PatchCollection
from matplotlib.colors import LogNorm
from matplotlib.patches import Circle

from harness import ASSEMBLY_HORIZON, engine_binary, mechanics_case, tolerance
from refmodel import analytic, find_case, load_case, parse_case, run_case, with_changes

# %% [markdown]
# ## The case
#
# `cases/sheared_bed.toml`: an 8 x 8 x 3 simple-cubic lattice of 4 mm spheres, let go
# just above a floor that moves at 0.2 m/s along x, inside four side walls. The lattice's
# gaps (0.05 mm) close as it falls; from then on the floor drags the bed.
#
# **Shortened.** The case runs 0.1 s (10,000 steps). This notebook runs its first
# 4,000 steps, 0.04 s, for two reasons: it keeps the notebook within its time budget
# (the reference takes some 3 s for these steps), and it is the horizon over which the
# kit compares an assembly with LIGGGHTS particle by particle (`ASSEMBLY_HORIZON` of
# `harness/check/compare.py`). Beyond it the flow's chaos lets round-off part the two codes'
# trajectories, and only statistics can be compared. Within these 0.04 s the bed lands,
# goes through a phase of rolling, and then shears steadily for its last 20 ms (below).

# %%
case_path = find_case("sheared_bed")
case = load_case(case_path)
print(case.description)
dt = case.simulation.timestep
bed = with_changes(
    case, simulation={"duration": ASSEMBLY_HORIZON * dt, "output_every": 100}
)  # the first 4,000 steps, sampled every 1 ms
floor = next(w for w in bed.walls if w.plane == "zplane")
V = floor.velocity[0]  # m/s, the floor's speed along x
inter = bed.interaction(1, 1)  # the one type pair: spheres with spheres and with walls
alpha_a, alpha_e = inter.abrasive_wear_severity, inter.erosive_wear_severity
g = -bed.simulation.gravity[2]
sphere = bed.bodies[0]
m = analytic.sphere_mass(sphere.diameter, sphere.density)
print(
    f"{len(bed.bodies)} spheres, d = {sphere.diameter} m, m = {m:.4g} kg; floor at {V} m/s; "
    f"{bed.simulation.steps} steps of {dt} s"
)
print(
    f"alpha_a = {alpha_a} 1/(N m), alpha_e = {alpha_e} 1/(Pa m), mu = {inter.coefficient_friction}"
)

# %% [markdown]
# ## Which stages run
#
# The kit compiles a case into the stages of its time step and runs only those marked
# `+`; the reason is printed beside each. `attrition run CASE --explain` prints the list
# and stops:

# %%
explained = subprocess.run(
    [sys.executable, "-m", "attrition", "run", str(case_path), "--explain"],
    capture_output=True,
    text=True,
    check=True,
)
print(explained.stdout)

# %% [markdown]
# Both wear laws run, because both severities are positive; every optional stage is off,
# because its setting is. `outputAttritionSeparate = "on"` is not a stage: it only
# asks for the two parts, `attrition_erosive` and `attrition_abrasive`, to be written.
#
# ## The run

# %%
result = run_case(bed)
s = result.samples
p = result.scene.particles
t = np.array(s.step) * dt
z0 = np.array(s.x[0])[:, 2]
layer = np.round((z0 - z0.min()) / (z0[z0 > z0.min()].min() - z0.min())).astype(int)
layers = np.unique(layer)
erosive, abrasive = result.erosive, result.abrasive
print(f"{result.scene.steps} steps in {result.elapsed_s:.1f} s; {len(result.impacts)} impacts")
print(f"spheres per layer: {np.bincount(layer)}")
for k in layers:
    sel = layer == k
    print(
        f"layer {k + 1}: mean abrasive {abrasive[sel].mean():.3e}, "
        f"mean erosive {erosive[sel].mean():.3e}"
    )

# %% [markdown]
# A side view of one vertical slice of the bed (the row of spheres at the middle y),
# each sphere coloured by its abrasive and by its erosive fraction at the end, and then
# every sphere's wear against its distance from the floor, z - r.

# %%
y0 = np.array(s.x[0])[:, 1]
row = np.round((y0 - y0.min()) / (y0[y0 > y0.min()].min() - y0.min())).astype(int)
middle = row == 3  # the lattice's fourth row of eight along y
fig, axes = plt.subplots(1, 2, figsize=(11, 3.2), sharey=True)
for ax, values, title in ((axes[0], abrasive, "abrasive"), (axes[1], erosive, "erosive")):
    circles = [
        Circle((x * 1e3, z * 1e3), r * 1e3) for (x, _, z), r in zip(p.x, p.radius, strict=True)
    ]
    shown = PatchCollection(
        [c for c, keep in zip(circles, middle, strict=True) if keep],
        cmap="viridis",
        norm=LogNorm(values[values > 0].min(), values.max()),
        edgecolor="k",
        linewidth=0.3,
    )
    shown.set_array(values[middle])
    ax.add_collection(shown)
    ax.axhline(0.0, c="k", lw=2)
    ax.annotate("", xy=(30, -0.6), xytext=(20, -0.6), arrowprops={"arrowstyle": "->"})
    ax.text(8, -1.3, f"floor, {V} m/s", fontsize=8)
    ax.set(
        xlim=(-1, 34), ylim=(-1.5, 13), aspect="equal", xlabel="x (mm)", title=f"{title} fraction"
    )
    fig.colorbar(shown, ax=ax, shrink=0.8)
axes[0].set_ylabel("z (mm)")
plt.show()

gap = p.x[:, 2] - p.radius  # m, distance from the floor
fig, ax = plt.subplots(figsize=(6, 3.8))
ax.semilogy(gap * 1e3, abrasive, "o", ms=3, label="abrasive")
ax.semilogy(gap * 1e3, erosive, "s", ms=3, mfc="none", label="erosive")
ax.set(xlabel="distance from the moving floor, z - r (mm)", ylabel="volume fraction lost")
ax.legend()
plt.show()

# %% [markdown]
# Two different pictures. The abrasion is an order of magnitude larger in the bottom
# layer than in the middle one, and smaller again at the top. The erosion is spread over
# the bed, about half as large in the top layer, whose spheres have neighbours below
# only.
#
# ## Why the abrasion sits at the floor
#
# Archard's product needs a load and a slip. The load: in the settled bed each bottom
# sphere holds up its column, three spheres' weight on average, since the floor's push
# on the bed balances the bed's weight once the bed no longer accelerates (give or take
# what the side walls hold by friction). The slip is the floor's speed against the
# contact point of the sphere on it, V - (v_x - r ω_y). The bottom layer's mean, against
# time:

# %%
v, omega, radius = np.array(s.v), np.array(s.omega), np.array(s.radius)
slip = V - (v[:, :, 0] - radius * omega[:, :, 1])
bottom = layer == 0
jammed = t >= 0.02  # the bottom layer held by the downstream wall (see the plot)
floor_slip = slip[:, bottom].mean(axis=1)
fig, ax = plt.subplots(figsize=(6, 3.2))
ax.plot(t * 1e3, floor_slip, label="bottom layer, mean floor slip")
ax.plot(t * 1e3, v[:, bottom, 0].mean(axis=1), label="bottom layer, mean v_x")
ax.axhline(V, c="k", ls="--", lw=0.8, label="floor speed V")
ax.set(xlabel="time (ms)", ylabel="speed (m/s)")
ax.legend(fontsize=8)
plt.show()
estimate = alpha_a * 3.0 * m * g * V
print(f"mean floor slip over t >= 20 ms: {slip[jammed][:, bottom].mean():.4f} m/s (V = {V} m/s)")
print(f"estimate of the bottom layer's floor abrasion rate, alpha_a 3 m g V = {estimate:.3e} 1/s")

# %% [markdown]
# Three phases. The lattice lands within a few milliseconds. Then the floor's friction
# sets the bottom layer rolling: for some 8 ms its spheres roll on the floor without
# slipping (the slip is zero), and move along at about 0.08 m/s, while the bed spreads
# to fill the 1 mm of slack that the box leaves between eight spheres and its walls.
# Once the bottom layer reaches the downstream wall it is held there, its spin dies
# away, and from about 20 ms on the floor slides under it at nearly the full V. Only
# then do a large load and a large slip meet, and nothing else in the bed combines the
# two. The estimate α_a · 3 m g · V is the rate to expect in that last phase.
#
# Which part of the bottom layer's abrasion is the floor's? The model can say so
# exactly, because the wear severities belong to a type pair: give the floor a type of
# its own, with the very same material properties, and let only the sphere-floor pair
# abrade.
#
# ### Exercise 1
#
# Build the bed with the floor as type 2 (a copy of material 1), the interactions
# `1-2` and `2-2` those of `1-1`, and `abrasiveWearSeverity = 0` for `1-1` (spheres with
# spheres and with the side walls). Run it and put its result in `floor_run`.

# %%
split = bed.model_dump(by_alias=True, exclude_unset=True, mode="json")
split["materials"]["2"] = dict(split["materials"]["1"])
pair = split["interactions"]["1-1"]
split["interactions"] = {"1-1": pair | {"abrasiveWearSeverity": 0.0}, "1-2": pair, "2-2": pair}
for wall in split["walls"]:
    if wall["plane"] == "zplane":
        wall["type"] = 2
floor_run = run_case(parse_case(split, "sheared_bed_floor_abrades"))

# %%
# check: the same mechanics to the bit (the floor's type has the same properties, so its
# tables hold the same numbers, and wear does not act back); floor abrasion only in the
# bottom layer, the only one touching the floor; nowhere more than the whole abrasion
# (the rest, from the spheres' other contacts, is a sum of non-negative terms)
floor_abrasive = floor_run.abrasive
assert np.array_equal(floor_run.scene.particles.x, p.x)
assert np.all(floor_abrasive[~bottom] == 0.0) and np.all(floor_abrasive[bottom] > 0.0)
assert np.all(floor_abrasive <= abrasive * (1.0 + 1e-12))
share = floor_abrasive[bottom].sum() / abrasive[bottom].sum()
print(f"the floor gives {share:.0%} of the bottom layer's abrasion")

# %% [markdown]
# The mean wear of each layer against time, the bottom layer's floor part, and the
# estimate's slope drawn from 20 ms:

# %%
ab_t, er_t = np.array(s.abrasive), np.array(s.erosive)
floor_t = np.array(floor_run.samples.abrasive)[:, bottom].mean(axis=1)
at_20 = floor_t[jammed][0]
fig, (ax_a, ax_e) = plt.subplots(1, 2, figsize=(11, 3.8))
for k in layers:
    sel = layer == k
    ax_a.plot(t * 1e3, ab_t[:, sel].mean(axis=1), label=f"layer {k + 1}")
    ax_e.plot(t * 1e3, er_t[:, sel].mean(axis=1), label=f"layer {k + 1}")
ax_a.plot(t * 1e3, floor_t, ":", c="C0", label="layer 1, floor contacts")
ax_a.plot(
    t[jammed] * 1e3,
    at_20 + estimate * (t[jammed] - t[jammed][0]),
    "k--",
    lw=0.8,
    label="slope α_a 3 m g V",
)
ax_a.set(xlabel="time (ms)", ylabel="mean abrasive fraction")
ax_e.set(xlabel="time (ms)", ylabel="mean erosive fraction")
ax_a.legend(fontsize=8)
ax_e.legend(fontsize=8)
plt.show()
fit = np.polyfit(t[jammed], floor_t[jammed], 1)[0]
print(f"floor abrasion rate of the bottom layer over t >= 20 ms: {fit:.3e} 1/s,")
print(f"{fit / estimate:.2f} times the estimate")

# %% [markdown]
# While the bottom layer rolls (5 to 13 ms) the floor does not abrade it at all: a
# rolling contact does not slip. Once it is held, the floor abrades it at about the
# estimated rate; not exactly at it, because the load on a bottom sphere is the
# column's weight only on average (the side walls take some by friction, and the rest
# is shared unevenly), and load and slip fluctuate together as the spheres rattle.
#
# The rest of the bottom layer's abrasion comes from its contacts with its neighbours:
# the floor drives the jammed bed against the wall, which presses the spheres sideways
# too, and a bottom sphere that spins slides against the spheres beside and above it.
# Higher up the loads are smaller and the spheres move together, so little slides.
#
# ## Where the erosion comes from
#
# Erosion counts once per contact, at its first step (R1 in docs/model.md), so a sphere
# erodes every time it touches a neighbour anew. The run logs every such impact
# (`result.impacts`: the step, the two particles or the particle and the wall, the
# normal speed u the model saw, and the fractions asked for). Most are gentle
# re-contacts of rattling spheres; the bottom layer's burst in the erosion plot above
# comes as it runs into the downstream wall and stops spinning (13 to 18 ms), the middle
# layer's later (25 to 35 ms).

# %%
imp = result.impacts
walls_hit = imp.wall >= 0
n_walls = np.count_nonzero(walls_hit)
print(f"{len(imp)} impacts: {len(imp) - n_walls} between spheres, {n_walls} on walls")
print("u quantiles 10/50/90 %:", np.round(np.quantile(imp.u, [0.1, 0.5, 0.9]), 4), "m/s")
print("impacts in each 5 ms:", np.histogram(imp.step * dt, bins=8, range=(0.0, 0.04))[0])

# %% [markdown]
# ### Exercise 2
#
# Rebuild every sphere's erosive fraction from the impact log with the Ghadiri-Zhang
# law, ξ_e = α_e u² ρ_p d_p, each sphere of a pair with its own ρ_p and d_p, a wall's
# impact only for its sphere. Put the result (one value a sphere) in `rebuilt`.

# %%
xi = alpha_e * imp.u**2
rebuilt = np.bincount(imp.i, xi * p.density[imp.i] * 2.0 * p.radius[imp.i], minlength=p.n)
pairs = imp.j >= 0
rebuilt += np.bincount(
    imp.j[pairs], xi[pairs] * p.density[imp.j[pairs]] * 2.0 * p.radius[imp.j[pairs]], minlength=p.n
)

# %%
# check: the ledger's erosive totals are the impacts' sum; 1e-12: the two add the same
# terms in other orders (the ledger with Kahan's compensation), a few roundings apart
assert np.allclose(rebuilt, erosive, rtol=1e-12, atol=0.0)
print(f"largest difference {np.max(np.abs(rebuilt - erosive)) / erosive.max():.1e} of the largest")

# %% [markdown]
# ## The same bed in LIGGGHTS
#
# The kit's LIGGGHTS add-on computes `history/attrition` in LIGGGHTS 3.8 itself. Over
# these 4,000 steps the two codes should agree sphere by sphere, up to the round-off of
# summing a sphere's contacts in another order, which the flow amplifies: the kit's own
# cross-check allows an assembly 1e-6 of each quantity's largest value over this horizon
# (docs/harness.md, "Default tolerances"), far below any modelling error.

# %%
engine, binary = engine_binary("liggghts-attrition")
if binary is not None:
    with tempfile.TemporaryDirectory() as tmp:
        last = engine.run(binary, bed, Path(tmp)).frames()[-1].columns
    engine_wear = {
        "attrition": (result.attrition, last["f_attrition"]),
        "attrition_erosive": (erosive, last["f_attrition_erosive"]),
        "attrition_abrasive": (abrasive, last["f_attrition_abrasive"]),
    }
    for name, (ours, theirs) in engine_wear.items():
        worst = np.max(np.abs(ours - theirs)) / ours.max()
        print(f"{name:20s} max |reference - LIGGGHTS| / max = {worst:.1e}")

# %% [markdown]
# ## What each stage costs
#
# To time the stages on a bed in steady shear rather than on a falling lattice, the
# bed's state at 40 ms (positions, velocities, spins) is written out as a case of its
# own, a snapshot (the shear springs start again from zero in it). Then the same 60
# steps run with the stages switched on one at a time: once to warm up (those runs'
# outputs are kept), then timed in five interleaved rounds, the best of each kept. The
# machine is shared, so a ratio measured side by side is what to read, not the seconds.
# `simulation.effects` restricts the wear stages a case may run;
# `harness.check.compare.mechanics_case` gives the case with plain `history` (the mechanics
# only).

# %%
snap_data = bed.model_dump(by_alias=True, exclude_unset=True, mode="json")
snap_data.pop("particle_blocks")
snap_data["particles"] = [
    body.model_dump(by_alias=True, exclude_unset=True, mode="json")
    | {"position": x.tolist(), "velocity": u.tolist(), "omega": w.tolist()}
    for body, x, u, w in zip(bed.bodies, p.x, p.v, p.omega, strict=True)
]
snap_data["simulation"].update(duration=60 * dt, output_every=60)
snap = parse_case(snap_data, "sheared_bed_at_40ms")

variants = {
    "history: mechanics only": mechanics_case(snap),
    "history/attrition, no stage": with_changes(snap, simulation={"effects": []}),
    "+ erosion": with_changes(snap, simulation={"effects": ["erosion"]}),
    "+ abrasion": with_changes(snap, simulation={"effects": ["abrasion"]}),
    "erosion + abrasion (the case)": snap,
    "+ heating": with_changes(snap, contact={"settings": {"heating_tangential_history": "on"}}),
    "+ limit, mass and size change": with_changes(
        snap,
        contact={
            "settings": {
                "useAttritionLimit": "on",
                "changeParticleMass": "on",
                "changeParticleSize": "on",
            }
        },
        materials={"1": {"attritionLimit": 0.5}},
    ),
}
runs = {name: run_case(variant) for name, variant in variants.items()}  # warm-up, outputs
best = dict.fromkeys(variants, np.inf)
for _ in range(5):
    for name, variant in variants.items():
        start = time.process_time()  # CPU time: the other jobs disturb it less
        run_case(variant)
        best[name] = min(best[name], time.process_time() - start)
ratio = {name: best[name] / best["history: mechanics only"] for name in variants}
for name in variants:
    print(f"{name:32s} {ratio[name]:5.2f}  {' '.join(runs[name].pipeline.effects[3:]) or '-'}")

# %%
fig, ax = plt.subplots(figsize=(7, 3.6))
names = list(variants)
ax.barh(names, [ratio[n] for n in names], color="tab:blue", label="measured, best of 5")
ax.axvline(1.0, c="k", lw=0.8, label="mechanics only")
ax.invert_yaxis()
ax.set(xlabel="run time / mechanics-only run time", ylabel="stages switched on")
ax.legend(loc="lower right", fontsize=8)
plt.show()

# %% [markdown]
# Read the ratios with the machine's noise in mind: on a shared machine they move by ten
# per cent or more from one execution to the next, so only larger differences mean
# something. A stage that is off is not run at all, rather than run and thrown away:
# `history/attrition` with no stage costs what plain `history` costs. Each wear law adds
# of the order of ten to thirty per cent on a bed this small, where a step is a chain of
# small NumPy operations whose fixed cost counts for more than their arithmetic; heating,
# which works out every contact's dissipated power, adds a little more on top of both.
# The optional stages that work per particle (limit, mass, size) add little.
# `python -m bench gating` measures the same on a 2,000-particle bed (docs/performance.md,
# "Effect gating").
#
# The wear does not act back on the mechanics unless the mass or the size follows it:
# every variant but the last moves the spheres to the very same bits, and each wear
# stage's output does not depend on which other stages run.

# %%
moved = {
    n: np.array_equal(r.scene.particles.x, runs["history: mechanics only"].scene.particles.x)
    for n, r in runs.items()
}
print("positions bit for bit as the mechanics alone:", moved)

# %% [markdown]
# ## Coarse-graining: a parcel does not wear like its particles
#
# A coarse-grained simulation replaces groups of k³ particles by parcels of diameter
# k d, to run a large plant with fewer bodies; the parcels keep the material, the
# density and the velocities of the flow. The model's wear fractions were written for
# real particles, though, and neither law is free of size.
#
# Take one collision at the same speeds, scaled by k in size, with no gravity. Hertz
# contact of the same material at the same speed is self-similar: the overlap grows as
# k (δ_max ∝ (m*/(Y* √R*))^(2/5) v^(4/5), and m* ∝ k³, √R* ∝ k^(1/2)), the contact lasts k
# times longer, the normal force grows as k² (Y* √R* δ^(3/2) ∝ k^(1/2) k^(3/2)), and the
# tangential spring, the damping and the spin scale alike, so velocities after the
# contact are the same and spins are 1/k of the particle's. Then
#
# - erosion, α_e u² ρ_p d_p: u and ρ_p are the same, d_p is k times larger: ξ_e ∝ k;
# - abrasion, α_a Σ |F_n| Δs: F_n ∝ k², and Δs = |v_t| Δt summed over a contact k times
#   longer at the same slip speeds ∝ k: ξ_a ∝ k³.
#
# In a bed of the same depth H sheared from below, on the other hand, a sustained floor
# contact carries the weight of a parcel's column, P (k d)² with P the pressure at the
# floor, and the floor slides V t under it whatever k is: there ξ_a ∝ k². So a parcel
# loses k times the fraction a real particle loses in the same impact, k³ times in the
# same sliding collision, k² times at the same place on the floor. No single rescaling
# of α_a or α_e puts all three right, which is why the seed warns that this model and
# coarse-graining do not mix well.
#
# The check: `oblique_pw_45` (a sphere hitting a wall at 45 degrees, sliding through the
# contact, no gravity) scaled by k = 1, 2 and 4 in its lengths and its time step, the
# speeds kept.

# %%
oblique = load_case(find_case("oblique_pw_45"))


def parcel(k):
    """oblique_pw_45 with every length and the time step k times larger: (ξ_e, ξ_a,
    velocity m/s, spin rad/s) of the sphere after its contact."""
    data = oblique.model_dump(by_alias=True, exclude_unset=True, mode="json")
    data.pop("expect")  # they hold for the case as written
    (body,) = data["particles"]
    body["diameter"] *= k
    body["position"] = [k * c for c in body["position"]]
    data["simulation"]["timestep"] *= k
    data["simulation"]["duration"] *= k
    r = run_case(parse_case(data, f"{oblique.name}_k{k}"))
    return r.erosive[0], r.abrasive[0], r.scene.particles.v[0], r.scene.particles.omega[0]


scales = (1, 2, 4)
parcels = {k: parcel(k) for k in scales}
for k, (e, a, vel, spin) in parcels.items():
    print(f"k = {k}: erosive {e:.4e}, abrasive {a:.4e}, v = {np.round(vel, 6)}, ", end="")
    print(f"omega_y = {spin[1]:.3f} rad/s")

ks = np.array(scales, dtype=float)
fig, ax = plt.subplots(figsize=(5, 3.8))
ax.loglog(ks, [parcels[k][0] for k in scales], "o", label="erosive, runs")
ax.loglog(ks, parcels[1][0] * ks, "k:", lw=0.8, label="∝ k")
ax.loglog(ks, [parcels[k][1] for k in scales], "s", label="abrasive, runs")
ax.loglog(ks, parcels[1][1] * ks**3, "k--", lw=0.8, label="∝ k³")
ax.set(xlabel="parcel size / particle size, k", ylabel="volume fraction lost in one impact")
ax.legend()
plt.show()

# %% [markdown]
# ### Exercise 3
#
# Predict the erosive and abrasive fractions of a parcel three times the particle's
# size in the same impact, from the k = 1 run and the exponents above. Put them in
# `predicted_e` and `predicted_a`.

# %%
predicted_e = parcels[1][0] * 3.0
predicted_a = parcels[1][1] * 3.0**3

# %%
# check: against a run at k = 3. 1e-12: the scaled contact is the same sequence of
# operations on scaled numbers, so only rounding (a few ulps a step) separates them
e3, a3, _, _ = parcel(3)
assert abs(predicted_e / e3 - 1.0) < 1e-12, (predicted_e, e3)
assert abs(predicted_a / a3 - 1.0) < 1e-12, (predicted_a, a3)
print(f"erosive {predicted_e:.6e} vs {e3:.6e}; abrasive {predicted_a:.6e} vs {a3:.6e}")

# %% [markdown]
# ## Closing assertions
#
# Against the stages the case's own settings call for, against the wear laws
# (the impacts' Ghadiri-Zhang sum, the similarity exponents), against the mechanics
# that wear must not change, and against LIGGGHTS itself; never against saved numbers.

# %%
# the pipeline holds exactly the stages the settings call for: the three of the
# mechanics, a wear law where its severity is positive, each optional stage where its
# keyword is on (all off in this case)
settings = bed.contact.settings
called_for = {"contact_detection", "normal_force", "tangential_force"}
called_for |= {"erosion"} if alpha_e > 0 else set()
called_for |= {"abrasion"} if alpha_a > 0 else set()
optional = {
    "attrition_limit": settings.on("use_attrition_limit"),
    "coating": settings.on("coating_attrition"),
    "species": settings.coating_species_name is not None,
    "mass_change": settings.on("change_particle_mass"),
    "size_change": settings.on("change_particle_size"),
    "heating": settings.on("heating_tangential_history"),
}
called_for |= {stage for stage, on in optional.items() if on}
assert set(result.pipeline.effects) == called_for, result.pipeline.effects
assert all(f"+ {st}" in explained.stdout for st in called_for)
assert sum(line.startswith("+") for line in explained.stdout.splitlines()) == len(called_for)
# simulation.effects only restricts: each restricted run has the mechanics and the listed stage
mechanics = ["contact_detection", "normal_force", "tangential_force"]
assert runs["history/attrition, no stage"].pipeline.effects == mechanics
assert runs["+ erosion"].pipeline.effects == [*mechanics, "erosion"]
assert runs["+ abrasion"].pipeline.effects == [*mechanics, "abrasion"]
# wear without mass or size change does not act on the mechanics: the same bits as plain
# history; with mass and size following the wear it does
assert all(moved[n] for n in names[:-1]) and not moved[names[-1]], moved
# the stages are independent: each part alone is the part with both, bit for bit; the
# total is their sum (no cap here) within a few roundings, each total being a compensated
# sum within two roundings of its increments' exact sum (docs/model.md, "Running totals")
full = runs["erosion + abrasion (the case)"]
assert np.array_equal(runs["+ erosion"].erosive, full.erosive)
assert np.array_equal(runs["+ abrasion"].abrasive, full.abrasive)
assert np.allclose(result.attrition, erosive + abrasive, rtol=1e-13, atol=0.0)
# the ledger's erosion is the Ghadiri-Zhang law summed over the logged impacts (rounding)
assert np.allclose(rebuilt, erosive, rtol=1e-12, atol=0.0)
# coarse-graining: the scaled impact's erosion grows as k and its abrasion as k³, its
# velocities stay and its spin goes as 1/k. The scaled run is the same arithmetic on
# scaled numbers (by powers of two here, so even the roundings scale): 1e-12 leaves room
# for any rounding
for k in scales[1:]:
    e, a, vel, spin = parcels[k]
    assert abs(e / (k * parcels[1][0]) - 1.0) < 1e-12, (k, e)
    assert abs(a / (k**3 * parcels[1][1]) - 1.0) < 1e-12, (k, a)
    assert np.allclose(vel, parcels[1][2], rtol=1e-12, atol=1e-15), (k, vel)
    assert np.allclose(k * spin, parcels[1][3], rtol=1e-12, atol=1e-12), (k, spin)
# LIGGGHTS with the add-on gives every sphere the same wear, within the kit's assembly
# tolerance (harness/check/compare.py: round-off of the contact sums' order, grown by the flow
# over the first 4,000 steps; measured 1e-15 to 1e-13)
if binary is not None:
    for name, (ours, theirs) in engine_wear.items():
        assert np.max(np.abs(ours - theirs)) <= tolerance(bed, name) * ours.max(), name
