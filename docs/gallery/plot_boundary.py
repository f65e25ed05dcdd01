"""
Figure 10: the stability boundary (coarse)
==========================================

Section 4.3 of the paper maps the landing stability boundary over the slope (0 to 20 deg)
and the horizontal speed (-15 to 15 m/s) at 1.5 m/s descent. This page computes a **coarse**
map in the docs build: five slopes (0, 5, 10, 15, 20 deg) to 0.1 m/s, in this process
(``executor="inline"``, so the script needs no ``if __name__ == "__main__":`` guard).

The paper's full map, 41 slopes by 0.5 deg to 1 mm/s, is
``uavland boundary --slopes 0:20:0.5`` (45.4 s on two cores, measured by
``python benchmarks/bench_boundary.py``, part A: :doc:`/boundary`); its values are the ones
:doc:`/boundary` quotes. The figure draws only the computed slopes (one bar each); the lines
that join their boundary points are interpolations, and the legend says so.
"""

import uavland as ul
from uavland.viz import figure10

table = ul.stability_boundary(
    ul.LandingSpec(),  # the paper's vehicle, physics and 1.5 m/s descent
    slopes_deg=[0.0, 5.0, 10.0, 15.0, 20.0],  # [deg]
    resolution=0.1,  # [m/s]
    options=ul.SweepOptions(executor="inline", progress=False),  # one process, no bar
)
run = table.stats
print(f"{run.n_ran} landings ({dict(run.ran)}) in {run.wall_time_s:.1f} s, one process")
fig10 = figure10(table)

# %%
# The table: at each slope the stable interval around vy = 0 (its ends ``vy_min_mps`` and
# ``vy_max_mps``, to 0.1 m/s here, and what ends each), the exclusion edge -vz / tan(alpha)
# and the paper's up-slope trend vz tan(alpha).

table.to_dataframe()[
    [
        "slope_deg",
        "vy_min_mps",
        "min_limited_by",
        "vy_max_mps",
        "max_limited_by",
        "excluded_below_mps",
        "upslope_trend_mps",
        "evaluations",
    ]
]
