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
# # Abrasion: a sphere sliding into rolling
#
# ## Learning goals
#
# After this notebook you can
#
# - follow a sphere put down sliding on a plane as friction turns its slip into spin,
#   and hold its final speed and slip time against rigid-body mechanics;
# - compute the Archard abrasion of that slip by hand, α_a m v0² / (7 μ), and see the
#   model reach it;
# - explain why a sticking contact abrades too in this model (reading R3 of
#   docs/model.md), and how much it adds;
# - switch abrasion off below a normal force with `useForceLimit`.
#
# ## The idea
#
# The model's abrasion is Archard's law per step: each particle of a contact loses the
# volume fraction α_a |F_n| Δs, with α_a the `abrasiveWearSeverity`, F_n the normal
# force and Δs the step's tangential displacement at the contact point.
#
# A sphere of mass m set down at speed v0 without spin, under gravity g, on a plane
# with friction μ: friction μ m g slows the centre (dv/dt = -μ g) and spins the sphere
# up (d(ωr)/dt = 5/2 μ g, a solid sphere's I = 2/5 m r²). The slip v - ωr falls as
# v0 - 7/2 μ g t, so it ends at t_s = 2 v0 / (7 μ g), when the sphere rolls at 5 v0 / 7.
# The slip distance is the area under the slip speed, v0 t_s / 2 = v0² / (7 μ g); times
# α_a m g that is α_a m v0² / (7 μ). More friction, *less* abrasion: the sphere stops
# slipping sooner.

# %%
import matplotlib.pyplot as plt
import numpy as np

from refmodel import analytic, find_case, load_case, parse_case, run_case, with_changes

# %% [markdown]
# ## The case
#
# The kit bundles it: a 10 mm sphere resting on a wall (at its static Hertz overlap),
# given 0.5 m/s along x.

# %%
case = load_case(find_case("slide_to_roll"))
print(case.description)
(ball,) = case.bodies
inter = case.interaction(ball.type, case.walls[0].type)
mu, alpha_a = inter.coefficient_friction, inter.abrasive_wear_severity
g = -case.simulation.gravity[2]
v0 = ball.velocity[0]
m = analytic.sphere_mass(2.0 * ball.radius, ball.density)
t_s = analytic.slide_to_roll_time(v0, mu, g)
print(f"mu = {mu}, alpha_a = {alpha_a}, v0 = {v0} m/s, m = {m:.4g} kg, t_s = {t_s:.4g} s")


def histories(result):
    """Time (s), centre speed v_x (m/s), surface speed of spin omega_y r (m/s) and the
    abrasive volume fraction, at the samples."""
    s = result.samples
    t = np.array(s.step) * result.scene.dt
    v = np.array(s.v)[:, 0, 0]
    spin = np.array(s.omega)[:, 0, 1] * np.array(s.radius)[:, 0]
    return t, v, spin, np.array(s.abrasive)[:, 0]


result = run_case(case)
t, v, spin, abrasion = histories(result)
print(f"{result.scene.steps} steps in {result.elapsed_s:.2f} s")

# %% [markdown]
# ## Slip becomes spin

# %%
rigid_t = np.linspace(0.0, t[-1], 200)
rigid_v = np.where(rigid_t < t_s, v0 - mu * g * rigid_t, 5.0 * v0 / 7.0)
rigid_spin = np.where(rigid_t < t_s, 2.5 * mu * g * rigid_t, 5.0 * v0 / 7.0)

fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(t * 1e3, v, label="v_x (run)")
ax.plot(t * 1e3, spin, label="ω_y r (run)")
ax.plot(rigid_t * 1e3, rigid_v, "k--", lw=0.8, label="rigid Coulomb")
ax.plot(rigid_t * 1e3, rigid_spin, "k--", lw=0.8)
ax.axvline(t_s * 1e3, c="grey", lw=0.5)
ax.set(xlabel="time (ms)", ylabel="speed (m/s)")
ax.legend()
plt.show()

# %% [markdown]
# ## The abrasion of the slip
#
# Up to t_s the rigid theory's abrasion is α_a m g ∫ (v0 - 7/2 μ g t) dt; after it,
# nothing, because the sphere rolls without slip.

# %%
closed_form = analytic.slide_to_roll_abrasion(alpha_a, m, v0, mu)
tt = np.minimum(rigid_t, t_s)
rigid_abrasion = alpha_a * m * g * (v0 * tt - 1.75 * mu * g * tt**2)

fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(t * 1e3, abrasion, label="run")
ax.plot(rigid_t * 1e3, rigid_abrasion, "k--", lw=0.8, label="rigid Coulomb")
ax.set(xlabel="time (ms)", ylabel="abrasive volume fraction")
ax.legend()
plt.show()
print(f"abrasion {abrasion[-1]:.5e}, closed form {closed_form:.5e}")
print(f"relative difference {abrasion[-1] / closed_form - 1:+.2e}")

# %% [markdown]
# ## Sticking contacts abrade too
#
# The seed document defines Δs from the relative tangential *displacement*, and the
# model reads it as |v_t| Δt every step in contact, sliding or not (R3 of
# docs/model.md). Once the sphere rolls, the contact sticks, but the tangential spring
# of the history model still stretches and relaxes as the sphere settles, so a little
# abrasion keeps coming. How much, from 1.2 t_s to 2 t_s (a longer run)?

# %%
t_long, v_long, spin_long, abrasion_long = histories(
    run_case(with_changes(case, simulation={"duration": 2.0 * t_s}))
)
late = t_long >= 1.2 * t_s
after = abrasion_long[-1] - abrasion_long[late][0]
print(f"abrasion from 1.2 t_s to 2 t_s: {after:.3e}, {after / abrasion_long[-1]:.3%} of the total")
print(f"slip v - ωr at 2 t_s: {v_long[-1] - spin_long[-1]:+.2e} m/s")

# %% [markdown]
# ## More friction, less abrasion
#
# The closed form falls as 1/μ. Three friction coefficients, each run for 1.3 slip
# times (the case's own 0.06 s is too short for μ = 0.15).

# %%
frictions = np.array([0.15, 0.3, 0.6])
worn = []
for f in frictions:
    slip_time = analytic.slide_to_roll_time(v0, f, g)
    variant = with_changes(
        case,
        interactions={"1-1": {"coefficientFriction": float(f)}},
        simulation={"duration": 1.3 * slip_time},
    )
    worn.append(histories(run_case(variant))[3][-1])
worn = np.array(worn)
expected = np.array([analytic.slide_to_roll_abrasion(alpha_a, m, v0, f) for f in frictions])

fig, ax = plt.subplots(figsize=(5, 3.5))
ax.loglog(frictions, worn, "o", label="runs")
ax.loglog(frictions, expected, "k--", lw=0.8, label="α_a m v0² / (7 μ)")
ax.set(xlabel="coefficient of friction μ", ylabel="abrasive volume fraction")
ax.legend()
plt.show()
print("relative differences:", np.round(worn / expected - 1.0, 5))

# %% [markdown]
# ## The force limit
#
# With `useForceLimit = "on"` a contact abrades only while |F_n| is at least the pair's
# `forceLimit` (R5). The resting sphere presses with about its weight m g, so a limit
# just above m g switches abrasion off and one just below leaves it as it was.

# %%
weight = m * g
limited = {}
for factor in (0.9, 1.1):
    variant = with_changes(
        case,
        contact={"settings": {"useForceLimit": "on"}},
        interactions={"1-1": {"forceLimit": factor * weight}},
    )
    limited[factor] = histories(run_case(variant))[3][-1]
    print(f"forceLimit = {factor} m g: abrasion {limited[factor]:.4e}")

# %% [markdown]
# ### Exercise 1
#
# The sphere is now set down at 1 m/s instead of 0.5 m/s, everything else as in the
# case. Using only the measured abrasion of the case (`abrasion[-1]`) and how the
# closed form scales with v0, predict its abrasion. Put it in `predicted`.

# %%
predicted = abrasion[-1] * (1.0 / 0.5) ** 2

# %%
# check: against a run at 1 m/s, long enough for its slip (0.5 % as in R3's test)
data = case.model_dump(by_alias=True, exclude_unset=True, mode="json")
data.pop("expect")  # they hold for the case as written
data["particles"][0]["velocity"] = [1.0, 0.0, 0.0]
data["simulation"]["duration"] = 1.3 * analytic.slide_to_roll_time(1.0, mu, g)
measured = histories(run_case(parse_case(data, case.name)))[3][-1]
assert abs(predicted / measured - 1.0) < 5e-3, (predicted, measured)
print(f"predicted {predicted:.4e}, run {measured:.4e}")

# %% [markdown]
# ## Closing assertions
#
# Against the rigid-body closed forms, to 0.5 %: the contact's compliance (its static
# overlap and tangential spring) shifts the run from the rigid theory by about 2e-3,
# as printed above; the kit's own test of R3 uses the same bound.

# %%
rel = 5e-3
assert abs(v[-1] / analytic.slide_to_roll_speed(v0) - 1.0) < rel, v[-1]
assert abs(spin[-1] / analytic.slide_to_roll_speed(v0) - 1.0) < rel, spin[-1]
assert abs(abrasion[-1] / closed_form - 1.0) < rel, abrasion[-1]
assert np.all(np.abs(worn / expected - 1.0) < rel), worn / expected
# sticking abrades (R3), but little: under 1 % of the slip's abrasion over 0.8 t_s
assert 0.0 < after < 1e-2 * abrasion_long[-1], after
# the force limit: off above the weight, unchanged below it
assert limited[1.1] == 0.0 and abs(limited[0.9] / abrasion[-1] - 1.0) < 1e-9, limited
