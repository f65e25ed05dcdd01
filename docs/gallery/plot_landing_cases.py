"""
Figure 9: landing cases, adaptive and conventional gear
=======================================================

The paper's landing cases of section 4.2, from touchdown at 1.5 m/s descent: flat ground at
vy = 1.5 m/s and the 10 deg slope at vy = -0.2 m/s, each with the adaptive gear (solid) and
the conventional one (dashed). The four landings (2.5 s each) are simulated here, and
:func:`uavland.viz.figure9 <uavland.viz.plots.figure9>` draws (a) the roll angle and (b) the
stability distance of the paper's eq. 5, which is negative once the vehicle has overturned.
The paper's published times are overlaid.
"""

import time

import uavland as ul
from uavland.scenarios import PAPER_LANDING_CASES
from uavland.viz import figure9

start = time.perf_counter()
results = {
    (case, gear): ul.landing_case(slope_deg, vy, gear, duration=2.5)  # [deg], [m/s], [s]
    for case, (slope_deg, vy) in PAPER_LANDING_CASES.items()
    for gear in ("adaptive", "conventional")
}
print(f"four landings simulated in {time.perf_counter() - start:.2f} s")
fig9 = figure9(results)

# %%
# What each landing did: whether it overturned, its largest roll, its smallest stability
# distance, and when the roll settled (None: it did not within the run). The paper has the
# conventional gear overturn in both cases (at 1.8 s and 0.4 s); uavland's does not
# (:doc:`/validation` discusses the gap).

for (case, gear), result in results.items():
    m = result.metrics
    roll = abs(result.trajectory.roll_deg).max()
    settle = m["roll_settle_time_s"]
    print(
        f"{case:>21} {gear:>12}: overturned {m['overturned']!s:5}, largest roll "
        f"{roll:5.1f} deg, smallest d_min {m['min_stability_distance_m']:.3f} m, roll settles "
        + ("not at all" if settle is None else f"after {settle:.2f} s")
    )
