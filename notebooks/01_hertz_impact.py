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
# # A Hertz impact
#
# ## Learning goals
#
# After this notebook you can
#
# - run a head-on impact of two spheres with the kit's reference model (`refmodel`) and
#   read its normal force pulse;
# - say why the contact time of an elastic Hertz impact falls as the impact speed to
#   the power -1/5, and see it on a log-log plot;
# - hold the measured peak overlap, peak force and contact time against the closed forms
#   of Hertz theory, and tell how much of the difference is the time step;
# - count the time steps per contact and compare the time step with the Rayleigh time,
#   the two usual criteria of explicit DEM.
#
# ## The idea
#
# Two elastic spheres pressed together by an overlap δ push back with the Hertz force
# F = 4/3 Y* √R* δ^(3/2), where Y* and R* are the effective Young's modulus and radius of
# the pair. The force is stiffer the deeper the overlap: a spring whose stiffness grows
# as √δ. Energy fixes how deep an impact goes: the kinetic energy ½ m* v² of the
# relative motion (m* the effective mass, v the approach speed) is stored as
# 8/15 Y* √R* δ^(5/2) at the deepest point, so δ_max grows as v^(4/5). The time in
# contact is of the order of δ_max / v, which is v^(4/5 - 1) = v^(-1/5): a harder
# impact is a shorter one, but only slowly.
#
# A DEM code integrates this force with a fixed time step. It must resolve the contact,
# so the time step is a small fraction of the contact time, and it must not outrun the
# elastic waves in the particle, so it is a small fraction of the Rayleigh time too.

# %%
import copy

import matplotlib.pyplot as plt
import numpy as np

from refmodel import advisor, analytic, find_case, load_case, measure, parse_case, run_case

# %% [markdown]
# ## The case
#
# The kit bundles the scene: two equal spheres (d = 10 mm, ρ = 2500 kg/m³, a soft
# Y = 5 MPa) flying at each other at 1 m/s each, elastic (e = 1).

# %%
case = load_case(find_case("headon_pp_elastic"))
print(case.description)
one, two = case.bodies
material = case.material(one.type)
mass = analytic.sphere_mass(2.0 * one.radius, one.density)
m_eff = analytic.effective(mass, mass)
r_eff = analytic.effective(one.radius, two.radius)
y, nu = material.youngs_modulus, material.poissons_ratio
y_eff = analytic.youngs_eff(y, nu, y, nu)
v_rel = float(np.linalg.norm(np.subtract(one.velocity, two.velocity)))
print(f"m* = {m_eff:.4g} kg, R* = {r_eff:.4g} m, Y* = {y_eff:.4g} Pa, v = {v_rel} m/s")

# %% [markdown]
# A small helper builds variants: the same pair at another speed, with the time step
# chosen as a number of steps per (closed-form) contact time, and every step sampled.
# `contact_series=True` keeps each particle's normal contact force and overlap with the
# samples; `trace=True` keeps every step's state, from which `refmodel.integrate.outcome.measure`
# finds the contact's start and end between steps.

# %%
base = case.model_dump(by_alias=True, exclude_unset=True, mode="json")
base.pop("expect")  # they hold for the case as written, not for its variants
gap = np.linalg.norm(np.subtract(two.position, one.position)) - one.radius - two.radius


def impact(speed, steps_per_contact):
    """Run the pair at ``speed`` m/s each, head-on; returns (result, outcome, t_c)."""
    t_c = analytic.hertz_contact_time(m_eff, r_eff, y_eff, 2.0 * speed)
    data = copy.deepcopy(base)
    data["particles"][0]["velocity"] = [speed, 0.0, 0.0]
    data["particles"][1]["velocity"] = [-speed, 0.0, 0.0]
    data["simulation"] = {
        "timestep": t_c / steps_per_contact,
        "duration": gap / (2.0 * speed) + 1.3 * t_c,  # fly, touch, and part
        "output_every": 1,
    }
    result = run_case(parse_case(data, case.name), trace=True, contact_series=True)
    return result, measure(result), t_c


# %% [markdown]
# ## The force pulse
#
# At 1 m/s each, with 200 steps per contact:

# %%
result, outcome, t_c = impact(1.0, 200)
t = np.array(result.samples.step) * result.scene.dt
force = np.array(result.samples.normal_force)[:, 0]
overlap = np.array(result.samples.overlap)[:, 0]
touching = overlap > 0
t0 = t[touching][0]

fig, (ax_f, ax_d) = plt.subplots(1, 2, figsize=(10, 3.5))
ax_f.plot((t[touching] - t0) * 1e3, force[touching], ".-", ms=2)
ax_f.axhline(analytic.hertz_max_force(m_eff, r_eff, y_eff, v_rel), ls="--", c="k", lw=0.8)
ax_f.set(xlabel="time in contact (ms)", ylabel="normal force (N)", title="force pulse")
ax_d.plot(overlap[touching] * 1e3, force[touching], ".", ms=2, label="run")
d = np.linspace(0.0, overlap.max(), 100)
ax_d.plot(d * 1e3, 4.0 / 3.0 * y_eff * np.sqrt(r_eff) * d**1.5, "k--", lw=0.8, label="Hertz")
ax_d.set(xlabel="overlap (mm)", ylabel="normal force (N)", title="force against overlap")
ax_d.legend()
plt.show()

# %% [markdown]
# The pulse looks like a half sine but is not one: the contact starts with zero
# stiffness (√δ at δ = 0) and hardens as it deepens, so the force rises slowly at first,
# as δ^(3/2), where a linear spring's would rise at once. Loading and unloading follow
# the same Hertz curve: an elastic contact returns all the energy it stores.
#
# ## Peak overlap, peak force and contact time against the closed forms

# %%
closed = {
    "contact time (s)": (outcome.contact_duration, t_c),
    "max overlap (m)": (
        outcome.max_overlap,
        analytic.hertz_max_overlap(m_eff, r_eff, y_eff, v_rel),
    ),
    "peak force (N)": (force.max(), analytic.hertz_max_force(m_eff, r_eff, y_eff, v_rel)),
}
for name, (run, exact) in closed.items():
    print(f"{name:18s} run {run:.6e}  closed form {exact:.6e}  rel. error {run / exact - 1:+.1e}")

# %% [markdown]
# ## Contact time against speed
#
# Five speeds over two decades, each with the same 200 steps per contact. On log-log
# axes a power law is a straight line; its slope is the exponent.

# %%
speeds = np.array([0.015, 0.05, 0.15, 0.5, 1.5])
durations = np.array([impact(v, 200)[1].contact_duration for v in speeds])
slope = np.polyfit(np.log(2.0 * speeds), np.log(durations), 1)[0]
v_fine = np.geomspace(speeds[0], speeds[-1], 50)

fig, ax = plt.subplots(figsize=(5, 3.5))
ax.loglog(2.0 * speeds, durations * 1e3, "o", label=f"runs (slope {slope:.4f})")
ax.loglog(
    2.0 * v_fine,
    [analytic.hertz_contact_time(m_eff, r_eff, y_eff, 2.0 * v) * 1e3 for v in v_fine],
    "k--",
    lw=0.8,
    label="Hertz closed form",
)
ax.set(xlabel="approach speed (m/s)", ylabel="contact time (ms)")
ax.legend()
plt.show()
print(f"fitted exponent {slope:.5f}, Hertz -1/5")

# %% [markdown]
# ## How much of the difference is the time step?
#
# Halve the time step a few times. Velocity Verlet is of second order, so each halving
# should divide the error by about four. The error can also be estimated from the runs
# alone, without the closed form (Richardson): with order p, the run at step dt is off
# by about (t(dt) - t(dt/2)) · 2^p / (2^p - 1).

# %%
steps = np.array([25, 50, 100, 200, 400])
measured = np.array([impact(1.0, n)[1].contact_duration for n in steps])
error = np.abs(measured / t_c - 1.0)
orders = np.log2(error[:-1] / error[1:])
for n, e in zip(steps, error, strict=True):
    print(f"{n:4d} steps per contact: relative error of the contact time {e:.2e}")
print("observed orders:", np.round(orders, 3))

fig, ax = plt.subplots(figsize=(5, 3.5))
ax.loglog(steps, error, "o-", label="|t_run / t_Hertz - 1|")
ax.loglog(steps, error[0] * (steps[0] / steps) ** 2, "k--", lw=0.8, label="slope -2")
ax.set(xlabel="steps per contact", ylabel="relative error")
ax.legend()
plt.show()

# %% [markdown]
# ## Steps per contact and the Rayleigh time
#
# `refmodel.advisor` estimates both criteria from the case before it runs: the elastic
# contact time at the largest approach speed the scene can reach, over the time step,
# and the Rayleigh time t_R = π r √(ρ/G) / (0.1631 ν + 0.8766), the time a surface wave
# takes to cross the sphere. It warns below 50 steps per contact or above 0.2 t_R.

# %%
advice = advisor.advise(case)
contact = advice.contacts[0]
t_rayleigh = advice.types[0].rayleigh_time
print(f"time step {advice.timestep:.3g} s")
print(f"{contact.label}: contact time {contact.contact_time:.4g} s, {contact.steps:.0f} steps")
print(f"Rayleigh time {t_rayleigh:.4g} s: the step is {advice.timestep / t_rayleigh:.2e} of it")
print("warnings:", [w.message for w in advice.warnings] or "none")

# %% [markdown]
# ### Exercise 1
#
# Use only the scaling law t_c ∝ v^(-1/5) and the contact time measured at 1 m/s each
# (`outcome.contact_duration`) to predict the contact time at 0.1 m/s each. Put it in
# `predicted`.

# %%
predicted = outcome.contact_duration * (0.1 / 1.0) ** (-1.0 / 5.0)

# %%
# check: the prediction against Hertz's closed form at 0.1 m/s each
exact = analytic.hertz_contact_time(m_eff, r_eff, y_eff, 0.2)
assert abs(predicted / exact - 1.0) < 1e-4, (predicted, exact)
print(f"predicted {predicted:.6e} s, closed form {exact:.6e} s")

# %% [markdown]
# ### Exercise 2
#
# The same spheres now meet at 10 m/s each. What is the longest time step that still
# gives the advisor's 50 steps per contact? Put it in `longest_step` (s). Hint: the
# contact time at that speed is in `analytic.hertz_contact_time`.

# %%
t_fast = analytic.hertz_contact_time(m_eff, r_eff, y_eff, 20.0)
longest_step = t_fast / advisor.MIN_STEPS_PER_CONTACT

# %%
# check: the advisor, on the case at 10 m/s each with that step, counts 50 steps
fast = copy.deepcopy(base)
fast["particles"][0]["velocity"] = [10.0, 0.0, 0.0]
fast["particles"][1]["velocity"] = [-10.0, 0.0, 0.0]
fast["simulation"]["timestep"] = longest_step
counted = advisor.advise(parse_case(fast, case.name)).contacts[0].steps
assert abs(counted - advisor.MIN_STEPS_PER_CONTACT) < 1e-6, counted
print(f"longest step {longest_step:.3e} s: {counted:.2f} steps per contact")

# %% [markdown]
# ## Closing assertions
#
# What this notebook claimed, held against Hertz's closed forms and against the
# time-step error the runs themselves show (never against saved numbers).

# %%
# second order: each halving of the step divides the error by about four
assert np.all((orders > 1.8) & (orders < 2.2)), orders
# at 200 steps per contact the contact time is off the closed form by no more than
# twice the Richardson estimate of its time-step error (from the 200 and 400 runs)
richardson = abs(measured[3] - measured[4]) * 4.0 / 3.0 / t_c
assert error[3] <= 2.0 * richardson, (error[3], richardson)
assert abs(outcome.contact_duration / t_c - 1.0) <= 2.0 * richardson
# peak overlap and force sampled at the steps: within the same order, (dt / t_c)^2
for name, (run, exact) in closed.items():
    assert abs(run / exact - 1.0) < 2.0 * (1.0 / 200) ** 2, name
# the exponent of the contact time against speed is -1/5
assert abs(slope + 0.2) < 1e-3, slope
# the bundled case resolves its contact well and steps far below the Rayleigh time
assert contact.steps > advisor.MIN_STEPS_PER_CONTACT and not advice.warnings
assert advice.timestep < advisor.MAX_RAYLEIGH_FRACTION * t_rayleigh
