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
# # What accuracy costs
#
# ## Learning goals
#
# After this notebook you can
#
# - sweep the time step of a two-body impact and measure each run against the kit's
#   converged mode, a solution of the same model with no time step at all;
# - read the observed order of convergence off a log-log plot, and say why an elastic
#   impact converges at second order while a damped, sliding, wearing one converges at
#   first order;
# - explain why a contact's start and end, read off at whole steps, are only first
#   order, and how the kit measures them between steps instead;
# - tell what the kit's two fixed-step modes, `standard` and `synchronised`, differ in,
#   and see where the difference shows;
# - price accuracy: plot the error against the wall time, say what one more digit
#   costs at order 1 and at order 2, and hold LIGGGHTS' own runs beside the reference's.
#
# ## The idea
#
# A fixed-step DEM code replaces the continuous motion by steps of length dt. Whatever
# it measures, a rebound speed, a contact's duration, the volume worn away, comes out
# off the continuous answer by an error that behaves, for small enough dt, like
# C dt^p. The exponent p is the order of convergence: on log-log axes the error against
# dt is a straight line of slope p. Velocity Verlet, the integrator of LIGGGHTS and of
# the kit's reference, is of second order (p = 2) when the force is a smooth function
# of the state; anything that is not smooth, a kink, a jump, something done once per
# step rather than continuously, can pull p down to 1.
#
# To measure an error one needs the answer without it. The kit's *converged mode*
# (`refmodel.converged`) solves the same contact model as a system of ordinary
# differential equations with an adaptive high-order solver (scipy's DOP853) to a
# relative tolerance of 1e-12, and locates the contact's start, end, stick-slip
# switches and the like as events, exactly where they happen between any steps. For a
# one- or two-body scene it is the limit dt → 0 of the fixed-step runs.
#
# The cost of a fixed-step run is its number of steps, T / dt. With error ∝ dt^p, one
# more digit of accuracy (a tenth of the error) needs 10^(1/p) times as many steps:
# ten times the cost at first order, about 3.2 times at second order.

# %%
import math
import time

import matplotlib.pyplot as plt
import numpy as np

import refmodel
from harness import engine_binary, liggghts_runner
from refmodel import REFERENCE, accuracy, find_case, load_case, measure, run_case, with_changes


def bundled(name):
    return load_case(find_case(name))


def log_steps(tc, coarsest, finest, points):
    """Time steps (s), log-spaced from tc / coarsest to tc / finest."""
    return [float(dt) for dt in np.geomspace(tc / coarsest, tc / finest, points)]


def errs(points, q):
    """The relative errors of quantity ``q`` along a line of sweep points."""
    return np.array([p.errors[q] for p in points])


def fit(points, q):
    """(order p, constant C) of error = C dt^p: the kit's least-squares order, and the
    constant of the same straight line (it passes through the mean of the points)."""
    dts, e = np.array([p.dt for p in points]), errs(points, q)
    p = accuracy.observed_order(dts, e)
    return p, float(np.exp(np.mean(np.log(e) - p * np.log(dts))))


# %% [markdown]
# ## The reference: the converged mode
#
# First the reference itself, on the bundled head-on impact of two equal elastic
# spheres (d = 10 mm, Y = 5 MPa, 1 m/s each). For this scene Hertz theory gives the
# contact time in closed form, t_c = 2.943 δ_max / v with δ_max = (15 m* v² / (16 Y*
# √R*))^(2/5) (v the approach speed), and an elastic contact returns every bit of the
# approach speed: the restitution is 1. `accuracy.first_contact_time` computes that t_c
# from the case, and is also how the sweep picks its steps.

# %%
head = bundled("headon_pp_elastic")
tc_head = accuracy.first_contact_time(head)
converged = refmodel.mode("converged")  # rtol 1e-12
ref_head = converged.outcome(head)
print(f"Hertz t_c {tc_head:.12e} s, converged mode {ref_head.contact_duration:.12e} s")
print(f"restitution {ref_head.restitution:.15f}")

# %% [markdown]
# The converged mode lands on both closed forms to about 1e-12. It also checks itself:
# solved again with a ten times tighter tolerance, it should barely move. Below, every
# fixed-step error will be set against this shift.

# %%
tighter = refmodel.Converged(rtol=1e-13)
shift_head = accuracy.errors(tighter.outcome(head), ref_head)
for q, e in shift_head.items():
    print(f"{q:24s} rtol 1e-13 against 1e-12: {e:.1e}")

# %% [markdown]
# (n/a, printed as nan, where the reference value is zero: this head-on impact has no
# spin, no tangential motion and, but for round-off, no abrasion.)
#
# ## A smooth case: the elastic head-on impact
#
# `accuracy.sweep` runs the case at each time step (rounded so that a whole number of
# steps ends at the case's own end time), measures each run and takes its relative
# errors against the converged outcome. Seven steps from t_c / 10 to t_c / 1000.
#
# The sweep accepts a *runner* per engine: a function that runs the case at one step
# and returns the outcome and the wall time. Here a runner of our own wraps the
# reference's run so that we can also read the contact's duration the naive way:
# count the steps at which the spheres overlap and multiply by dt.


# %%
counted = {}  # time step (s) -> the contact's duration read off at whole steps (s)


def counting_runner(case, mode):
    """The reference at the case's step in ``mode``: its outcome and the wall time (s)
    of the run; also notes the duration as (steps with overlap) x dt."""
    start = time.perf_counter()
    result = run_case(case, mode=refmodel.fixed_step_mode(mode), trace=True)
    wall = time.perf_counter() - start
    x, radius = result.trajectory.x, result.trajectory.radius
    overlap = radius.sum(axis=1) - np.linalg.norm(x[:, 0] - x[:, 1], axis=1)
    counted[case.simulation.timestep] = np.count_nonzero(overlap > 0.0) * result.scene.dt
    return measure(result), wall


sweep_head = accuracy.sweep(
    head,
    dts=log_steps(tc_head, 10, 1000, 7),
    modes=["standard"],
    runners={REFERENCE: counting_runner},
    reference=ref_head,
    contact_time=tc_head,
)
line_head = sweep_head.line(REFERENCE, "standard")
dt_head = np.array([p.dt for p in line_head])
t_ref = ref_head.contact_duration
naive = np.array([abs(counted[p.dt] - t_ref) for p in line_head]) / t_ref
order_head = sweep_head.orders()[REFERENCE, "standard"]
order_naive = accuracy.observed_order(dt_head, naive)

print(" steps  dt/t_c    duration   overlap    rebound v  duration counted in steps")
for p, e in zip(line_head, naive, strict=True):
    er = p.errors
    print(
        f"{p.steps:6d}  {p.dt / tc_head:.2e}  {er['contact_duration']:.2e}  "
        f"{er['max_overlap']:.2e}  {er['velocity']:.2e}  {e:.2e}"
    )
print(
    f"observed orders: duration {order_head['contact_duration']:.3f}, overlap "
    f"{order_head['max_overlap']:.3f}, rebound velocity {order_head['velocity']:.3f}, "
    f"duration counted in steps {order_naive:.3f}"
)

# %%
x = dt_head / tc_head
fig, ax = plt.subplots(figsize=(6.5, 4.5))
ax.loglog(x, errs(line_head, "contact_duration"), "o-", label="contact duration")
ax.loglog(x, errs(line_head, "max_overlap"), "s-", label="largest overlap")
ax.loglog(x, errs(line_head, "velocity"), "^-", label="rebound velocity")
ax.loglog(x, naive, "v:", label="duration counted in whole steps")
ax.loglog(x, 0.5 * x**2, "k--", lw=0.8, label="slope 2")
ax.loglog(x, x, "k-.", lw=0.8, label="slope 1: dt / t_c")
ax.set(xlabel="time step dt / t_c", ylabel="relative error against the converged mode")
ax.set_title("headon_pp_elastic, standard mode")
ax.legend(fontsize=8)
plt.show()

# %% [markdown]
# **The smooth quantities.** The duration and the largest overlap fall on slope-2
# lines: each halving of the step divides their error by four. The elastic Hertz force
# F ∝ δ^(3/2) starts at zero with zero slope: smooth enough for these to keep the
# integrator's second order.
#
# **The rebound velocity** stays under a slope-2 envelope but hops about beneath it.
# Roughly why: where the force is smooth, velocity Verlet conserves a nearby "shadow"
# energy, which in free flight (no force) is the true energy, so the smooth middle of
# the contact leaves no lasting error in the speed. What does remain is made at the
# two steps where the force switches on and off (δ^(3/2) is not smooth at δ = 0), and
# how much depends on where within its step the touch and the parting fall. That phase
# changes irregularly with dt, so the error is bounded by about C dt² without being a
# smooth function of dt: its fitted order means little; its envelope is what to read.
#
# **Events read at whole steps.** The naive duration (steps in contact × dt) is off by
# up to one step at each end, whatever the integrator: an error of order dt / t_c, a
# slope of 1, and it scatters between 0 and that bound as the contact's ends slide
# across the step grid. The kit does not measure that way
# (`refmodel.integrate.outcome.measure_states`): it takes the contact's start and end where the
# overlap, drawn as a straight line between the two steps either side, crosses zero,
# which is off by O(dt²) only; the velocities before and after are the free-flight
# states of the nearest step outside the contact, carried exactly (a parabola under
# gravity) to those crossing times; the peak overlap is the top of the parabola
# through the three samples around the largest. So the measurement adds nothing worse
# than the integrator's own second order.
#
# (The attrition of this case is pure erosion, read from the approach speed, which is
# constant in free flight: it is exact at every step, error 0.)
#
# ## The realistic case: a damped, sliding, wearing oblique impact
#
# The bundled `oblique_pp_30`: a sphere at 2 m/s hits one at rest 30° off the line of
# centres, with restitution 0.9 and friction 0.3; the contact slides, then sticks, and
# both spheres wear by erosion and abrasion. The sweep runs it in both of the
# reference's fixed-step modes and, where it is installed, in LIGGGHTS with the kit's
# add-on (`history/attrition`), at the same steps.

# %%
oblique = bundled("oblique_pp_30")
tc_ob = accuracy.first_contact_time(oblique)
engine, binary = engine_binary("liggghts-attrition")
engines, runners = [REFERENCE], {}
if binary is not None:
    engines.append(engine.name)
    runners[engine.name] = liggghts_runner(engine, binary)
sweep_ob = accuracy.sweep(
    oblique,
    dts=log_steps(tc_ob, 10, 1000, 7),
    engines=engines,
    runners=runners,
    contact_time=tc_ob,
)
ref_ob = sweep_ob.reference
std_ob = sweep_ob.line(REFERENCE, "standard")
syn_ob = sweep_ob.line(REFERENCE, "synchronised")
dt_ob = np.array([p.dt for p in std_ob])
orders_ob = sweep_ob.orders()
shown = ("velocity", "omega", "contact_duration", "xi_erosive", "xi_abrasive", "attrition")
print(f"t_c = {tc_ob:.4g} s; observed orders:")
for (name, mode), orders in orders_ob.items():
    print(f"  {name:18s} {mode:12s}", "  ".join(f"{q} {orders[q]:.2f}" for q in shown))

# %%
x = dt_ob / tc_ob
fig, ax = plt.subplots(figsize=(6.5, 4.5))
for q, marker in zip(shown, "o^sDvp", strict=True):
    ax.loglog(x, errs(std_ob, q), marker + "-", ms=4, label=q)
if binary is not None:
    lig_ob = sweep_ob.line(engine.name, "standard")
    for q in ("velocity", "xi_abrasive"):
        ax.loglog(x, errs(lig_ob, q), "kx", ms=9, label=f"{q}, LIGGGHTS")
ax.loglog(x, 0.05 * x, "k-.", lw=0.8, label="slope 1")
ax.set(xlabel="time step dt / t_c", ylabel="relative error against the converged mode")
ax.set_title("oblique_pp_30, standard mode")
ax.legend(fontsize=7, ncol=2)
plt.show()

# %% [markdown]
# Everything here converges at first order, and the reasons are all of the kind met
# above: something not smooth, or something done once per step.
#
# - **Damping.** LIGGGHTS' normal and tangential damping grow as δ^(1/4) times the
#   relative velocity (from the damped Hertz law), so their slope is infinite where δ
#   = 0, at both ends of every damped contact: the first and last steps cannot resolve
#   them. The forces also see the half-step velocity, dt/2 behind the full-step
#   positions.
# - **The tangential spring** (standard mode) grows with a velocity that mixes two
#   time levels; the next section shows what that does on its own.
# - **Wear read per step.** The abrasion adds |F_n| times the step's slip, with the
#   force of the full step, counting whole steps from the contact's start (reading R3
#   of docs/model.md); the erosion of an oblique pair reads the normal speed along the
#   line of centres of the first step in contact, turned a little from the instant of
#   touching (R1). Both are event-like, as the naive duration was.
#
# The total attrition is the sum of the two, and here their errors have opposite
# signs: the fixed step under-counts the erosion (the normal has turned a little by
# the first step in contact, so less of the approach speed lies along it) and
# over-counts the abrasion. They partly cancel, by a different amount at each step,
# so the total's error wanders and its fitted order means little. The abrasion on its
# own converges cleanly; the erosion, which depends on where the first step in contact
# falls, jumps about a first-order trend.
#
# ## LIGGGHTS beside the reference
#
# The add-on implements the `standard` step. Run at the same steps and measured by the
# same function, LIGGGHTS' outcome should be the reference's, to the last bits.

# %%
if binary is not None:
    parity = []
    print(" steps  reference wall (s)  LIGGGHTS wall (s)  largest relative difference")
    for r, g in zip(std_ob, lig_ob, strict=True):
        diff = [e for e in accuracy.errors(g.outcome, r.outcome).values() if math.isfinite(e)]
        parity.append(max(diff))
        print(f"{r.steps:6d}  {r.wall_s:18.4f}  {g.wall_s:17.3f}  {parity[-1]:.1e}")
    start_up, per_step = np.polyfit([g.steps for g in lig_ob], [g.wall_s for g in lig_ob], 1)[::-1]
    print(
        f"LIGGGHTS: about {start_up:.2f} s a run before the first step, and "
        f"{per_step * 1e6:.0f} us a step after it (a noisy fit)"
    )
else:
    parity, lig_ob = [], []
    print("no LIGGGHTS here: the reference alone")

# %% [markdown]
# LIGGGHTS agrees with the reference's standard mode to round-off (0, or an ulp or so
# where a compiler orders an operation differently). So the first-order errors above
# are LIGGGHTS' own: the converged mode is the limit its steps approach, and the sweep
# measures LIGGGHTS' discretisation error. Its wall time is nearly flat: a process
# start-up (printed above; about 0.4 s on a quiet machine) dwarfs the few ms of
# stepping these short runs need.
# docs/accuracy.md has the same comparison over all the bundled two-body cases.
#
# ## The two fixed-step modes
#
# Both modes are velocity Verlet: kick the velocities half a step, drift the positions
# a full step, evaluate the forces, kick again. In LIGGGHTS' order (`standard`) the
# forces of a step see the full-step positions but the half-step velocities, and the
# history model grows the tangential spring by vtr · dt with vtr, the contact point's
# tangential velocity, built from those half-step velocities but from the full-step
# normal and lever arms. In an oblique contact the normal turns as the spheres roll
# round each other, by an amount of order dt a step, so each step a sliver of the
# normal velocity leaks into the spring: a first-order error in the tangential force,
# the spin and the tangential restitution.
#
# `synchronised` changes only that increment: it builds vtr at one time level, the
# middle of the drift, x(n+½) = x(n+1) − dt/2 · v(n+½), with that point's normal,
# overlap and lever arms (the midpoint rule for the slip), then turns the spring into
# the full step's tangent plane, where the force acts. The normal force, the Coulomb
# cap, the damping's half-step velocity, the erosion are as in `standard`. It costs
# one more evaluation of the contact's kinematics a step.
#
# Two consequences to check. A head-on impact has no tangential motion, so the two
# modes must be the same step, bit for bit, in all the mechanics:

# %%
at = accuracy.with_timestep(head, dt_head[3])
synchronised_head, _ = accuracy.run_reference(at, "synchronised")
standard_head = vars(line_head[3].outcome)
for name, value in vars(synchronised_head).items():
    if np.array_equal(standard_head[name], value, equal_nan=True):
        print(f"{name:24s} the same bits")
    else:
        print(f"{name:24s} differs: standard {standard_head[name]}, synchronised {value}")
mechanics = ("velocity", "omega", "restitution", "contact_duration", "max_overlap")
same_bits = all(
    np.array_equal(standard_head[k], vars(synchronised_head)[k], equal_nan=True) for k in mechanics
)
abrasion_noise = np.max(np.abs(synchronised_head.xi_abrasive - standard_head["xi_abrasive"]))

# %% [markdown]
# All the same but the abrasion, which is 1e-22 or so in both: the spheres' tangential
# velocity is zero only up to the last bit of the normal's components, and the
# abrasion multiplies that bit by the force. The modes round it differently; the kit
# counts a wear fraction below 1e-12 of the attrition as round-off
# (`accuracy.WEAR_ROUNDOFF`), and this is far below it.
#
# And on `oblique_pp_30` the damping's first order hides the gain (the orders of both
# modes above are about 1). To see it, make the impact elastic (restitution 1, so no
# damping): then the spring's mixed time levels are the only first-order term left in
# the mechanics, and `synchronised` should remove it.

# %%
elastic = with_changes(oblique, interactions={"1-1": {"coefficientRestitution": 1.0}})
tc_el = accuracy.first_contact_time(elastic)
sweep_el = accuracy.sweep(elastic, dts=log_steps(tc_el, 20, 2000, 6), contact_time=tc_el)
std_el = sweep_el.line(REFERENCE, "standard")
syn_el = sweep_el.line(REFERENCE, "synchronised")
orders_el = sweep_el.orders()
dt_el = np.array([p.dt for p in std_el])
spin_q = ("tangential_restitution", "omega", "velocity")
for mode, line in (("standard", std_el), ("synchronised", syn_el)):
    o = orders_el[REFERENCE, mode]
    print(
        f"{mode:12s} orders:",
        "  ".join(f"{q} {o[q]:.2f}" for q in (*spin_q, "contact_duration")),
        f"| error at t_c/2000: tangential restitution {line[-1].errors[spin_q[0]]:.1e}",
    )

fig, axes = plt.subplots(1, 2, figsize=(10, 4))
for ax, q in zip(axes, ("tangential_restitution", "velocity"), strict=True):
    ax.loglog(dt_el / tc_el, errs(std_el, q), "o-", label="standard (LIGGGHTS' step)")
    ax.loglog(dt_el / tc_el, errs(syn_el, q), "s-", label="synchronised")
    ax.set(xlabel="time step dt / t_c", ylabel="relative error", title=f"elastic oblique: {q}")
    ax.legend(fontsize=8)
plt.show()

# %% [markdown]
# With the damping gone, `standard` is still cleanly first order in everything
# tangential: that is LIGGGHTS' step, and its error is LIGGGHTS' own, as the parity
# above shows. `synchronised` converges faster and ends dozens of times more accurate
# at the finest step, but it is not a clean second order either: its points scatter,
# as the head-on rebound velocity's did, and the fitted order moves with the range
# swept (docs/model.md reports 1.6 to 1.9 on an elastic sphere-wall impact). The
# contact's duration, a normal quantity, is second order in both.
#
# ## The price list
#
# Now put the cost on the horizontal axis: the error of `oblique_pp_30` against the
# wall time of each run. The converged mode goes on the same axes, as stars, solved at
# a few looser tolerances and measured against its rtol 1e-12 solution.

# %%
ladder = []
for rtol in (1e-4, 1e-6, 1e-8, 1e-10):
    outcome, wall = refmodel.Converged(rtol=rtol).timed_outcome(oblique)
    ladder.append((rtol, wall, accuracy.errors(outcome, ref_ob)))

priced = ("velocity", "xi_abrasive")
lines = [("reference, standard", std_ob, "o-"), ("reference, synchronised", syn_ob, "s-")]
if lig_ob:
    lines.append(("LIGGGHTS", lig_ob, "x-"))
fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
for ax, q in zip(axes, priced, strict=True):
    for label, line, style in lines:
        ax.loglog([p.wall_s for p in line], errs(line, q), style, ms=5, label=label)
    stars = [(w, e[q]) for _, w, e in ladder if e[q] > 0.0]
    ax.loglog(*zip(*stars, strict=True), "k*", ms=11, label="converged, rtol 1e-4 .. 1e-10")
    ax.set(xlabel="wall time of the run (s)", ylabel="relative error", title=q)
    ax.legend(fontsize=7)
plt.show()

# %% [markdown]
# Read it as a price list. The reference's lines fall at slope -1: error ∝ dt ∝ 1 /
# cost, one digit for ten times the wall time. LIGGGHTS' line is almost vertical: its
# steps are many times cheaper than the Python reference's, but every run pays the
# start-up first, so it wins only once a run is long. The converged mode's first
# digits cost more than a coarse fixed-step run, but each further digit costs only a
# little more time: an adaptive eighth-order solver puts its steps where the contact
# needs them. It is a reference, not a production tool: it solves one contact of two
# bodies.
#
# From the fitted lines, what a target costs with this case in the standard step:

# %%
p_abr, c_abr = fit(std_ob, "xi_abrasive")
per_step_ref = sum(p.wall_s for p in std_ob) / sum(p.steps for p in std_ob)
print(
    f"xi_abrasive: error = {c_abr:.3g} dt^{p_abr:.3f}; reference {per_step_ref * 1e6:.0f} us a step"
)
print("target error   dt (s)      steps   reference (s)   LIGGGHTS (s)")
for target in (1e-2, 1e-3, 1e-4, 1e-5):
    dt = (target / c_abr) ** (1.0 / p_abr)
    steps = oblique.simulation.duration / dt
    liggghts = f"{start_up + per_step * steps:12.2f}" if lig_ob and per_step > 0 else "-"
    print(f"{target:10.0e}   {dt:.3e}  {steps:8.0f}  {per_step_ref * steps:12.3f}  {liggghts}")
p_dur, _ = fit(line_head, "contact_duration")
print(
    f"one more digit costs {10 ** (1 / p_abr):.1f} x the steps at order {p_abr:.2f} (this wear), "
    f"{10 ** (1 / p_dur):.1f} x at order {p_dur:.2f} (the elastic head-on's duration)"
)
for rtol, wall, e in ladder:
    print(
        f"converged, rtol {rtol:.0e}: {wall:.3f} s, velocity {e['velocity']:.1e}, "
        f"xi_abrasive {e['xi_abrasive']:.1e}"
    )

# %% [markdown]
# ### Exercise 1
#
# Using only the fitted line of `xi_abrasive` in the standard mode (`fit(std_ob,
# "xi_abrasive")`), predict the time step at which the abrasion of `oblique_pp_30` is
# off by 1e-3. Put it in `dt_predicted` (s).

# %%
p, c = fit(std_ob, "xi_abrasive")
dt_predicted = (1e-3 / c) ** (1.0 / p)

# %%
# check: run the case at that step (a whole number of steps to the same end time)
run_at = accuracy.with_timestep(oblique, dt_predicted)
outcome, wall = accuracy.run_reference(run_at, "standard")
got = accuracy.errors(outcome, ref_ob)["xi_abrasive"]
# the sweep's own points lie within a factor of 1.5 of the fitted line (printed): 2 is
# room for that scatter
scatter = errs(std_ob, "xi_abrasive") / (c * dt_ob**p)
print(
    f"{run_at.simulation.steps} steps: error {got:.3e}; sweep points / line: {np.round(scatter, 2)}"
)
assert 0.5e-3 < got < 2e-3, got

# %% [markdown]
# ### Exercise 2
#
# The same for the elastic head-on impact's contact duration, second order: predict
# the time step at which its relative error is 1e-6 from the fitted line of
# `line_head`. Put it in `dt_head_predicted` (s).

# %%
p, c = fit(line_head, "contact_duration")
dt_head_predicted = (1e-6 / c) ** (1.0 / p)

# %%
# check: run it; a clean second-order line predicts to well within 25 %
run_at = accuracy.with_timestep(head, dt_head_predicted)
outcome, wall = accuracy.run_reference(run_at, "standard")
got = accuracy.errors(outcome, ref_head)["contact_duration"]
print(f"{run_at.simulation.steps} steps: error {got:.3e}")
assert 0.75e-6 < got < 1.25e-6, got

# %% [markdown]
# ## Closing assertions
#
# What this notebook claimed, held against the theory of the integrator, Hertz's
# closed forms, the converged mode and LIGGGHTS itself.

# %%
# the converged mode is on Hertz's closed forms (elastic: t_c, and restitution 1) to
# 1e-9, a thousand times its rtol of 1e-12: room for what it accumulates over its own
# steps and events (about 2e-12, printed at the top)
assert abs(ref_head.contact_duration / tc_head - 1.0) < 1e-9
assert abs(ref_head.restitution - 1.0) < 1e-9
# and it is self-consistent: a ten times tighter rtol moves every quantity by less than
# a thousandth of the smallest error any fixed step in the sweeps made of it
for shift, sweep in (
    (shift_head, sweep_head),
    (accuracy.errors(tighter.outcome(oblique), ref_ob), sweep_ob),
):
    for q, moved in shift.items():
        fixed = [
            p.errors[q] for p in sweep.points if math.isfinite(p.errors[q]) and p.errors[q] > 0
        ]
        if fixed:
            assert moved < 1e-3 * min(fixed), (q, moved, min(fixed))
# smooth quantities of an elastic impact are second order: the fit spans dt = t_c/10 to
# t_c/1000, where the next term, O(dt/t_c) relative, bends the slope by at most ~0.1
for q in ("contact_duration", "max_overlap"):
    assert 1.9 < order_head[q] < 2.1, (q, order_head[q])
    assert np.all(np.diff(errs(line_head, q)) < 0.0), q
# the duration counted in whole steps is off the run's own crossings by less than a
# step (each end is read up to a step late), so off the converged one by less than dt
# plus the kit's measured error and its interpolation's O(dt^2 / t_c); order ~1, not 2
kit_error = errs(line_head, "contact_duration") * t_ref
assert np.all(naive * t_ref < dt_head + dt_head**2 / tc_head + kit_error)
assert order_naive < 1.5
# the damped oblique impact is first order (damping ~ delta^(1/4), wear read per
# step): within 0.25 of 1, room for the second-order remainder at the coarse end and
# the parts of the error that change sign, in a fit over two decades of dt
for q in ("velocity", "contact_duration", "xi_abrasive"):
    for mode in ("standard", "synchronised"):
        assert 0.75 < orders_ob[REFERENCE, mode][q] < 1.25, (q, mode)
assert np.all(np.diff(errs(std_ob, "contact_duration")) < 0.0)
assert np.all(np.diff(errs(std_ob, "xi_abrasive")) < 0.0)
# the modes: the same mechanics, bit for bit, without tangential motion (the abrasion
# of a last-bit slip aside, round-off by the kit's own measure); on the elastic oblique
# impact standard is first order tangentially (the mixed time levels: an O(dt^2) leak
# a step over O(1/dt) steps), and synchronised, which removes that leak, the bulk of
# standard's error there, is at least ten times more accurate at t_c/2000
assert same_bits
assert abrasion_noise <= accuracy.WEAR_ROUNDOFF * np.max(synchronised_head.attrition)
assert 0.85 < orders_el[REFERENCE, "standard"]["tangential_restitution"] < 1.15
for q in spin_q:
    assert syn_el[-1].errors[q] < 0.1 * std_el[-1].errors[q], q
# LIGGGHTS with the add-on is the reference's standard step: every quantity at every
# step to the harness's single-case tolerance, 1e-9 (in practice 0 or an ulp)
if binary is not None:
    assert len(parity) == len(std_ob) and max(parity) <= 1e-9, parity
