"""
Figure 7: the drop tests
========================

The paper's drop tests of section 3.2: the adaptive gear, adapted to the ground, falls onto a
0.05 m step and onto a 10 deg slope and touches down at 1.5 m/s. Both drops are simulated
here (one simulated second each), and :func:`uavland.viz.figure7 <uavland.viz.plots.figure7>`
draws the paper's four panels, with the paper's published values overlaid ("paper" in the
legend).
"""

import time

import uavland as ul
from uavland.viz import figure7, plot_drop

start = time.perf_counter()
step = ul.drop_test(None, ul.Step(step_height=0.05), vz=1.5, duration=1.0)  # [m], [m/s], [s]
slope = ul.drop_test(None, ul.Slope(angle_deg=10.0), vz=1.5, duration=1.0)  # [deg], [m/s], [s]
print(f"two drops simulated in {time.perf_counter() - start:.2f} s")
fig7 = figure7(step, slope)

# %%
# The figures of each drop, as ``uavland drop --json`` prints them: the supremum of leg 1's
# normal force over the run (the paper's 2644 N on the step, 2427 N on the slope, from
# MATLAB/Simulink), when it occurs, and the first touchdown.

for name, result in (("0.05 m step", step), ("10 deg slope", slope)):
    m = result.metrics
    print(
        f"{name:>12}: leg-1 peak {m['peak_normal_force_n'][0]:7.1f} N at "
        f"{m['peak_normal_force_time_s'][0]:.4f} s, touchdown at {m['touchdown_time_s']:.3f} s"
    )

# %%
# All four legs
# -------------
#
# The paper shows leg 1. ``legs="all"`` draws every leg's normal force and cushion stroke
# (one line style a leg). The gear adapted to the step puts the four footpads down at the
# same instant, and their forces and strokes nearly coincide:

fig_legs = plot_drop(step, legs="all", label="0.05 m step")
for leg, (peak, when) in enumerate(
    zip(step.metrics["peak_normal_force_n"], step.metrics["peak_normal_force_time_s"], strict=True),
    start=1,
):
    print(f"leg {leg}: peak {peak:.1f} N at {when:.4f} s")

# %%
# The time series as a table
# --------------------------
#
# :meth:`~uavland.trajectory.Trajectory.to_dataframe` gives every logged series, one row per
# sample (pandas: the ``data`` extra). Here leg 1's contact and absorber around the touchdown:

df = step.trajectory.to_dataframe()
columns = ["time_s", "normal_force_leg1_n", "penetration_leg1_m", "stroke_leg1_m"]
df.loc[(df.time_s >= 0.150) & (df.time_s <= 0.160), columns]
