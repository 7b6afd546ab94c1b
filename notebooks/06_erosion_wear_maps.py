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
# # Erosion and wear maps
#
# ## Learning goals
#
# After this notebook you can
#
# - compute the erosion of one impact by hand, ξ_e = α_e u² ρ_p d_p, and see that a run
#   gives exactly that: a straight line against u², a slope of 2 against u on log-log
#   axes;
# - switch erosion off for slow impacts with `useVelocityLimit`, and say why the
#   erosion then jumps at the threshold instead of growing from zero;
# - cap a particle's loss with `useAttritionLimit` / `attritionLimit` and watch the
#   wear saturate there, for one hard impact and for a long slide;
# - read a wear map over impact speed and angle, and show that its erosion depends on
#   the normal speed alone: an impact at speed v and angle θ from the normal erodes as
#   a head-on one at v cos θ;
# - say what this leaves out: the model has no angle of maximum erosion, unlike the
#   Finnie-type laws for the erosion of walls;
# - ask the kit's HTTP API for the wear of one contact and get refmodel's numbers.
#
# ## The idea
#
# The model's erosion counts impacts, not time. When a contact begins, each particle
# of it loses the volume fraction α_e u² ρ_p d_p (Ghadiri and Zhang's chipping law),
# where α_e is the pair's `erosiveWearSeverity` (1/(Pa·m)), ρ_p and d_p are the
# particle's own density and diameter, and u is the *normal* part of the relative
# velocity at that moment. The kit reads "at that moment" as the first time step in
# contact, with the velocity the force evaluation saw (reading R1 of docs/model.md),
# and counts one erosion per unbroken contact.
#
# In volume rather than fraction, the loss is ξ_e π d_p³ / 6 ∝ α_e ρ_p u² d_p⁴, while
# the kinetic energy of the normal approach is ½ m u² ∝ ρ_p d_p³ u²: the chipped volume
# is proportional to that energy times the diameter. Two switches change the law.
# `useVelocityLimit = "on"` lets an impact erode only if u is strictly above the pair's
# `velocityLimit` u_0 (R4); `useAttritionLimit = "on"` stops all wear of a particle once
# its total loss reaches its material's `attritionLimit` (R6).

# %%
import math
import warnings

import matplotlib.pyplot as plt
import numpy as np

from refmodel import (
    SWEEPS_DIR,
    AxisSpec,
    Values,
    analytic,
    find_case,
    load_case,
    load_sweep_file,
    make_sweep,
    run_case,
    run_members,
    wear_contact,
    with_changes,
)
from service.app import create_app

with warnings.catch_warnings():
    # Starlette's test client asks for httpx2 over httpx: plumbing, not the kit's concern
    warnings.filterwarnings("ignore", message="Using `httpx` with", category=UserWarning)
    from fastapi.testclient import TestClient


def bundled(name):
    """The bundled case ``name``."""
    return load_case(find_case(name))


def axis(path, *numbers):
    """A sweep axis over the listed values."""
    return AxisSpec(path, Values("values", tuple(float(x) for x in numbers)), path)


def normal_speed(member_case, frame):
    """The member's approach speed along the wall's normal (m/s), from its initial
    velocity: without gravity, free flight keeps it to the wall exactly."""
    return -float(np.dot(member_case.bodies[0].velocity, frame.normal))


# %% [markdown]
# ## The case and the law by hand
#
# `velocity_limit_above`: a 10 mm sphere of density 2500 kg/m³ flies at a wall at
# 2 m/s, no gravity, with a velocity limit of 1.5 m/s for the sphere-wall pair.

# %%
case = bundled("velocity_limit_above")
print(case.description)
(ball,) = case.bodies
pair = case.interaction(ball.type, case.walls[0].type)
alpha_e, u0 = pair.erosive_wear_severity, pair.velocity_limit
rho, d = ball.density, ball.diameter
k_e = alpha_e * rho * d  # xi_e = k_e u^2, in (s/m)^2
print(f"alpha_e = {alpha_e} 1/(Pa m), u0 = {u0} m/s, rho = {rho} kg/m3, d = {d} m")
print(f"xi_e = {k_e:.3e} u^2: at 2 m/s {analytic.erosion_normal_impact(alpha_e, 2.0, rho, d):.3e}")

# %% [markdown]
# ## Erosion against impact speed, as one ensemble
#
# The bundled sweep `cases/sweeps/erosion_speed.toml` sends this sphere at the wall at
# 18 speeds from 0.5 to 4 m/s, several just either side of u_0. `attrition sweep
# erosion_speed` runs it from the command line. Here its speeds go through
# `refmodel.integrate.ensemble.run_members`: all members side by side in one vectorised run, each
# giving bit for bit what it gives alone. The file runs 4 ms so that the slowest
# sphere has bounced off by the end, for its restitution; erosion is counted at the
# first step in contact, so the case's own 1.5 ms is enough here.
#
# A second set rides along in the same call: the same case with `useAttritionLimit`
# on and an `attritionLimit` of 4e-5, twice the erosion of a 2 m/s impact, so that
# the fastest impacts of the set would take more than the cap. Its settings differ, so
# `run_members` runs it as an ensemble of its own.

# %%
bundled_speeds = load_sweep_file(SWEEPS_DIR / "erosion_speed.toml").axes[0]
speed_sweep = make_sweep(case, [AxisSpec("impact.speed", bundled_speeds.given, "speeds")])
frame = speed_sweep.frame
cap = 4e-5
capped_case = with_changes(
    case,
    contact={"settings": {"useAttritionLimit": "on"}},
    materials={str(ball.type): {"attritionLimit": cap}},
)
capped_sweep = make_sweep(capped_case, [axis("impact.speed", *np.linspace(0.5, 4.0, 15))])
speed_cases = [c for _, c in speed_sweep.cases()]
capped_cases = [c for _, c in capped_sweep.cases()]
results = run_members(speed_cases + capped_cases)
speed_results, capped_results = results[: len(speed_cases)], results[len(speed_cases) :]

u = np.array([normal_speed(c, frame) for c in speed_cases])
xi_e = np.array([r.erosive[0] for r in speed_results])
total = np.array([r.attrition[0] for r in speed_results])  # erosion plus abrasion
u_capped = np.array([normal_speed(c, frame) for c in capped_cases])
xi_capped = np.array([r.erosive[0] for r in capped_results])
total_capped = np.array([r.attrition[0] for r in capped_results])
print(f"{len(results)} members; no erosion at or below u0: {np.all(xi_e[u <= u0] == 0.0)}")

# %% [markdown]
# Against u² the eroding members lie on a straight line through the origin, slope k_e;
# on log-log axes against u they lie on a line of slope 2. The slow ones have nothing,
# and nothing joins the two: at u_0 the erosion jumps from 0 to k_e u_0², because the
# threshold is a switch, not an offset (the law is not α_e (u² - u_0²) ρ_p d_p).

# %%
above = u > u0
law = k_e * u**2
slope = np.polyfit(np.log(u[above]), np.log(xi_e[above]), 1)[0]
u_line = np.linspace(0.0, u.max(), 200)

fig, (ax_lin, ax_log) = plt.subplots(1, 2, figsize=(10, 3.8))
ax_lin.plot(u[above] ** 2, xi_e[above], "o", label="runs, u > u_0")
ax_lin.plot(u[~above] ** 2, xi_e[~above], "x", c="C3", label="runs, u ≤ u_0")
ax_lin.plot(u_line**2, k_e * u_line**2, "k--", lw=0.8, label="α_e u² ρ_p d_p")
ax_lin.axvline(u0**2, c="grey", lw=0.5)
ax_lin.set(xlabel="u² (m²/s²)", ylabel="erosive volume fraction ξ_e")
ax_lin.legend()
ax_log.loglog(u[above], xi_e[above], "o", label=f"runs (slope {slope:.6f})")
u_log = np.geomspace(1.0, u.max(), 50)
ax_log.loglog(u_log, k_e * u_log**2, "k--", lw=0.8, label="k_e u², slope 2")
ax_log.axvline(u0, c="grey", lw=0.5, label="velocityLimit u_0")
ax_log.set(xlabel="normal impact speed u (m/s)", ylabel="erosive volume fraction ξ_e")
ax_log.legend()
plt.show()
worst = np.max(abs(xi_e[above] / law[above] - 1))
print(f"largest relative difference from the law above u0: {worst:.1e}")

# %% [markdown]
# ## Saturation at the attrition limit
#
# With the cap, a slow enough impact takes the law's amount and a fast one lands
# exactly on the cap: the step's request is scaled down so the total equals
# `attritionLimit`, never more (R6). The velocity limit is still on, so the capped set
# shows all three regimes: nothing, the law, the cap.

# %%
fig, ax = plt.subplots(figsize=(6, 3.8))
ax.plot(u_capped, xi_capped, "o", label="runs, attritionLimit 4e-5")
ax.plot(u_line, np.where(u_line > u0, k_e * u_line**2, 0.0), "k--", lw=0.8, label="law with u_0")
ax.axhline(cap, c="C3", lw=0.8, label="attritionLimit")
ax.set(xlabel="normal impact speed u (m/s)", ylabel="erosive volume fraction ξ_e")
ax.legend()
plt.show()

# %% [markdown]
# The cap is a limit on the particle, not on one impact: it holds all its wear,
# abrasion included, over the whole run. The bundled case `attrition_limit_reached`
# shows the slow kind of saturation: a sphere set down sliding on a wall with a large
# abrasive severity, capped at 0.1 %. Run for its first 30 ms, once with the cap and
# once without it.

# %%
# 30 ms of the case's 60: the cap is reached after some 20 ms
slide = with_changes(bundled("attrition_limit_reached"), simulation={"duration": 0.03})
slide_cap = slide.material(slide.bodies[0].type).attrition_limit
runs = {
    "useAttritionLimit on": run_case(slide),
    "useAttritionLimit off": run_case(
        with_changes(slide, contact={"settings": {"useAttritionLimit": "off"}})
    ),
}
fig, ax = plt.subplots(figsize=(6, 3.8))
for label, run in runs.items():
    t = np.array(run.samples.step) * run.scene.dt
    ax.plot(t * 1e3, np.array(run.samples.attrition)[:, 0], label=label)
ax.axhline(slide_cap, c="grey", lw=0.5)
ax.set(xlabel="time (ms)", ylabel="attrition (volume fraction)")
ax.legend()
plt.show()
slide_attrition = np.array(runs["useAttritionLimit on"].samples.attrition)[:, 0]
reached = int(np.argmax(slide_attrition >= slide_cap))
print(f"cap {slide_cap} reached at sample {reached} of {len(slide_attrition)}")

# %% [markdown]
# ## A wear map over speed and angle
#
# The bundled sweep `cases/sweeps/oblique_pw_wear_map.toml` maps `oblique_pw_45`
# (the same sphere and wall, no velocity limit) over impact.angle θ, from 0 (head-on)
# to 75° from the wall's normal, and two speeds, in a 2 ms run so that the slowest
# normal approach has left the wall by its end. Below it has five speeds instead of
# two. Each member's normal speed is v cos θ and its tangential speed v sin θ.
#
# The same ensemble holds a head-on twin of every member, fired at that member's
# normal speed: the law says the twin erodes exactly as much.

# %%
map_sweep = load_sweep_file(SWEEPS_DIR / "oblique_pw_wear_map.toml")
oblique = map_sweep.case
angle_axis, _, duration_axis = map_sweep.axes
angles = angle_axis.values
speeds = np.array([2.0, 2.5, 3.0, 3.5, 4.0])
duration = AxisSpec(duration_axis.path, duration_axis.given, "duration")
fine = make_sweep(
    oblique,
    [AxisSpec("impact.angle", angle_axis.given, "angles"), axis("impact.speed", *speeds), duration],
)
fine_cases = [c for _, c in fine.cases()]
u_map = np.array([normal_speed(c, fine.frame) for c in fine_cases])
twins = make_sweep(oblique, [axis("impact.angle", 0.0), axis("impact.speed", *u_map), duration])
twin_cases = [c for _, c in twins.cases()]
both = run_members(fine_cases + twin_cases)
shape = (len(angles), len(speeds))  # the first axis is the slowest
erosive = np.array([r.erosive[0] for r in both[: len(fine_cases)]]).reshape(shape)
abrasive = np.array([r.abrasive[0] for r in both[: len(fine_cases)]]).reshape(shape)
erosive_twin = np.array([r.erosive[0] for r in both[len(fine_cases) :]]).reshape(shape)
u_map = u_map.reshape(shape)
ended = all(np.isfinite(r.outcome.contact_duration) for r in both)  # abrasion complete
map_pair = oblique.interaction(oblique.bodies[0].type, oblique.walls[0].type)
k_map = map_pair.erosive_wear_severity * oblique.bodies[0].density * oblique.bodies[0].diameter
apart = np.max(abs(erosive - erosive_twin))
print(f"{len(both)} members, all contacts over: {ended}; erosion minus its twin's: {apart:.1e}")

# %%
fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
for ax, values, title in (
    (axes[0], erosive, "erosion ξ_e"),
    (axes[1], abrasive, "abrasion ξ_a"),
    (axes[2], erosive + abrasive, "attrition ξ_e + ξ_a"),
):
    mesh = ax.pcolormesh(speeds, angles, values, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="volume fraction")
    ax.set(xlabel="impact speed v (m/s)", ylabel="impact.angle θ from the normal (deg)")
    ax.set_title(title)
plt.show()

# %% [markdown]
# Erosion falls with the angle and vanishes toward grazing; abrasion, which needs
# sliding, is zero head-on (to round-off) and largest in between. Put every member's
# erosion on one axis, its normal speed v cos θ, and the whole map falls on the head-on
# law.
#
# A wall makes this test clean: its normal never turns. Between two spheres the kit
# takes u along the normal of the first step in contact, which has turned a little
# since the touch, so an oblique pair's erosion matches the law only to first order in
# the time step (R1).

# %%
fig, ax = plt.subplots(figsize=(6, 3.8))
for j, v in enumerate(speeds):
    ax.plot(u_map[:, j], erosive[:, j], "o", label=f"v = {v:g} m/s, θ = 0..75°")
un = np.linspace(0.0, speeds.max(), 100)
ax.plot(un, k_map * un**2, "k--", lw=0.8, label="head-on law k_e (v cos θ)²")
ax.set(xlabel="normal speed v cos θ (m/s)", ylabel="erosive volume fraction ξ_e")
ax.legend()
plt.show()

# %% [markdown]
# ## What the model does not capture
#
# Its erosion sees the normal speed and nothing else. The tangential speed of an
# oblique impact, the sliding during it and its duration all go to abrasion, which is
# a different law with a different severity. So, at a given speed, erosion is largest
# head-on and falls as cos² θ (θ from the normal), that is as sin² α with α = 90° - θ
# the angle from the surface, the convention of the wall-erosion literature.
#
# Laws for the erosion of ductile walls by hard particles, since Finnie (1960), have
# the opposite shape: the particle cuts the surface like a tool, the loss peaks at a
# shallow angle and is small head-on. Finnie's angle function,
# f(α) = sin 2α - 3 sin² α for tan α ≤ 1/3 and cos² α / 3 above it, peaks at
# α ≈ 16.8°, where tan 2α = 2/3. The two laws describe different things (here the
# particle is chipped; there the wall is cut, and in this model a wall never wears,
# R2), but a user who needs an angle of maximum erosion will not find one here. An
# oblique maximum of the *total* wear can still appear, through abrasion, when α_a is
# large against α_e: the map above shows abrasion peaking between head-on and grazing.

# %%
alpha = np.radians(np.linspace(0.0, 90.0, 181))
finnie = np.where(
    np.tan(alpha) <= 1.0 / 3.0, np.sin(2 * alpha) - 3 * np.sin(alpha) ** 2, np.cos(alpha) ** 2 / 3
)
a_peak = 0.5 * math.atan(2.0 / 3.0)
finnie_peak = math.sin(2 * a_peak) - 3 * math.sin(a_peak) ** 2
head_on = erosive[0, -1]  # 4 m/s, θ = 0

fig, ax = plt.subplots(figsize=(6, 3.8))
ax.plot(np.degrees(alpha), np.sin(alpha) ** 2, "k--", lw=0.8, label="this model: sin² α")
ax.plot(90.0 - angles, erosive[:, -1] / head_on, "o", label="runs at 4 m/s")
ax.plot(np.degrees(alpha), finnie / finnie_peak, label="Finnie (ductile wall), scaled")
ax.set(xlabel="impact angle α from the surface (deg)", ylabel="erosion / its largest value")
ax.set_ylim(0.0, 1.5)
ax.legend(loc="upper right")
plt.show()

# %% [markdown]
# ## The same numbers through the HTTP API
#
# The kit's service (`service/`, docs/service.md) answers `POST /v1/wear` with the wear
# of one contact: one impact at `impactSpeed` plus sliding `slidingDistance` under
# `normalForce`, with the seed's keywords for the switches. `fastapi.testclient`
# calls the app in this process, no server needed. Two questions: the head-on 2 m/s
# impact of the speed sweep (velocity limit on), and the 3.5 m/s impact of the capped
# set, which the cap must cut down. Neither slides: normal force and distance 0.

# %%
member_2 = int(np.flatnonzero(u == 2.0)[0])
member_35 = int(np.argmin(abs(u_capped - 3.5)))
contact = {
    "normalForce": 0.0,
    "slidingDistance": 0.0,
    "density": rho,
    "diameter": d,
    "abrasiveWearSeverity": pair.abrasive_wear_severity,
    "erosiveWearSeverity": alpha_e,
    "useVelocityLimit": "on",
    "velocityLimit": u0,
}
queries = {
    "2 m/s, velocity limit": {**contact, "impactSpeed": u[member_2]},
    "3.5 m/s, capped": {
        **contact,
        "impactSpeed": u_capped[member_35],
        "useAttritionLimit": "on",
        "attritionLimit": cap,
    },
}
with TestClient(create_app()) as client:
    answers = {}
    for label, body in queries.items():
        response = client.post("/v1/wear", json=body)
        response.raise_for_status()
        answers[label] = response.json()
        print(label, answers[label])
kernel = {
    label: wear_contact(
        normal_force=0.0,
        sliding_distance=0.0,
        impact_speed=body["impactSpeed"],
        density=rho,
        diameter=d,
        abrasive_severity=body["abrasiveWearSeverity"],
        erosive_severity=alpha_e,
        velocity_limit=u0,
        attrition_limit=body.get("attritionLimit"),
    )
    for label, body in queries.items()
}
runs_said = {"2 m/s, velocity limit": total[member_2], "3.5 m/s, capped": total_capped[member_35]}
for label in queries:
    print(f"{label}: service {answers[label]['attrition']!r}, run {float(runs_said[label])!r}")

# %% [markdown]
# The service calls `refmodel.wear.laws.wear_contact`: the three laws (erosion, abrasion,
# the cap) that the time stepper applies at every contact, on the same doubles. So its
# answer is refmodel's to the last bit, and it equals the runs' totals because the runs
# saw exactly this impact speed.
#
# ### Exercise 1
#
# An impact of `oblique_pw_45`'s sphere at 3 m/s, 40° from the wall's normal. Using
# only the head-on erosion of the map at 2 m/s (`erosive[0, 0]`) and the law's
# dependence on the normal speed, predict its erosion. Put it in `predicted`.

# %%
predicted = erosive[0, 0] * (3.0 * math.cos(math.radians(40.0)) / 2.0) ** 2

# %%
# check: against a run of that impact (no gravity: the law holds to round-off)
check_sweep = make_sweep(oblique, [axis("impact.angle", 40.0), axis("impact.speed", 3.0)])
(measured,) = run_members([c for _, c in check_sweep.cases()])
assert abs(predicted / measured.erosive[0] - 1.0) < 1e-12, (predicted, measured.erosive[0])
print(f"predicted {predicted:.6e}, run {measured.erosive[0]:.6e}")

# %% [markdown]
# ### Exercise 2
#
# In the capped set (attritionLimit 4e-5), from which head-on speed on does a single
# impact reach the cap? Use the law only. Put it in `u_cap` (m/s).

# %%
u_cap = math.sqrt(cap / k_e)

# %%
# check: just below that speed an impact erodes less than the cap, just above it the
# cap stops it exactly
check_sweep = make_sweep(capped_case, [axis("impact.speed", 0.99 * u_cap, 1.01 * u_cap)])
below, beyond = run_members([c for _, c in check_sweep.cases()])
assert below.attrition[0] < cap and beyond.attrition[0] == cap, (below.attrition, beyond.attrition)
print(
    f"u_cap = {u_cap:.4f} m/s: {below.attrition[0]:.4e} below it, {beyond.attrition[0]:.4e} above"
)

# %% [markdown]
# ## Closing assertions
#
# Against the closed form α_e u² ρ_p d_p, with u each member's own initial normal speed.
# Without gravity nothing acts on the sphere before it touches, so the velocity the
# first contact step sees is the initial one to the bit, and a wall's normal is an
# axis; what is left is the rounding of a few products, so 1e-12 relative (thousands
# of ulps) is generous and still says "exact". The same bound is used by the bundled
# sweep's `[[expect]]`. The cap is met exactly (R6 scales the request to land on it).

# %%
rel = 1e-12
# erosion is the closed form above the velocity limit, and nothing at or below it
assert np.all(np.abs(xi_e[above] / law[above] - 1.0) < rel), xi_e[above] / law[above]
# and so is each run's total: a head-on contact abrades by round-off only, at most
# 4 eps alpha_a |v_n| sum(F_n dt) (docs/model.md), some 1e-20, far below 1e-12 of it
assert np.all(np.abs(total[above] / law[above] - 1.0) < rel), total[above] / law[above]
assert np.all(total[~above] < 1e-18), total[~above]
assert np.all(xi_e[~above] == 0.0) and np.any(u[~above] == u0), xi_e[~above]
# so on log-log axes a slope of 2 (each point exact to 1e-12 over a factor 2.7 in u)
assert abs(slope - 2.0) < 1e-9, slope
# the cap: the law below it, exactly the cap above; and the slide saturates before its end
capped_law = np.where(u_capped > u0, np.minimum(k_e * u_capped**2, cap), 0.0)
assert np.all(np.abs(xi_capped - capped_law) <= rel * capped_law), xi_capped - capped_law
assert np.all(total_capped[k_e * u_capped**2 >= cap] == cap)
assert 0 < reached < len(slide_attrition) - 1 and np.all(slide_attrition[reached:] == slide_cap)
assert runs["useAttritionLimit off"].attrition[0] > slide_cap  # without the cap it goes on
assert ended  # every contact of the map and its twins is over by the end of the run
# the wear map's erosion follows the normal speed only: the head-on law at v cos(theta),
# and its head-on twin's erosion
assert np.all(np.abs(erosive / (k_map * u_map**2) - 1.0) < rel)
assert np.all(np.abs(erosive / erosive_twin - 1.0) < rel)
assert np.allclose(u_map, speeds[None, :] * np.cos(np.radians(angles))[:, None], rtol=rel, atol=0)
# no angle of maximum erosion: at each speed it falls monotonically from head-on
assert np.all(np.diff(erosive, axis=0) < 0.0)
# the service answers refmodel's kernel to the bit, and the kernel is what the runs gave
for label in queries:
    assert answers[label]["attrition"] == float(kernel[label].attrition), label
    assert answers[label]["xi_erosive"] == float(kernel[label].xi_erosive), label
    assert abs(answers[label]["attrition"] / runs_said[label] - 1.0) < rel, label
assert (
    answers["3.5 m/s, capped"]["limits"]["attrition"]
    and answers["3.5 m/s, capped"]["attrition"] == cap
)
