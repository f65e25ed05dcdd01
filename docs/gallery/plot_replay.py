"""
A replay: an overturn on the 10 deg slope
=========================================

A landing beyond the boundary: the adaptive gear on the 10 deg slope, moving up the slope at
vy = 3.5 m/s and descending at 1.5 m/s, from touchdown. At this slope the vehicle stays up to
about 3 m/s (:ref:`sphx_glr_auto_gallery_plot_boundary.py`); here it tips over its leading
footpads. The replay below is live: drag to turn the view, scroll to zoom, use the slider to
scrub. It shows the support polygon of the footpads in contact, coloured by the stability
distance (green at the run's largest, red at 0 and below), the centre of mass and its ground
projection, the contact forces (magenta arrows), the time and the stability distance.

A :class:`~uavland.viz.meshcat.Replay` as a cell's last expression shows inline in Jupyter in
the same way (its ``_repr_html_``: an ``<iframe>`` holding the self-contained page of
:meth:`~uavland.viz.meshcat.Replay.static_html`).
"""

import uavland as ul
from uavland.viz import plot_landing
from uavland.viz.meshcat import Replay

case = ul.landing_case(10.0, 3.5, "adaptive", duration=1.5)  # [deg], [m/s], [s]
m = case.metrics
print(f"overturned: {m['overturned']}, first at {m['overturn_time_s']:.3f} s")
fig = plot_landing(case, label="adaptive gear, 10 deg slope, vy = 3.5 m/s")

# %%
# The replay. A tumbling vehicle needs many keyframes; considering every 5th logged sample
# (5 ms) and interpolating to within 5 mm keeps the page small (its size is printed below).

replay = Replay(
    case.trajectory,
    vehicle=case.vehicle,
    terrain=case.terrain,
    stride=5,
    tolerance=0.005,  # [m]
)
print(f"{replay.n_frames} keyframes, a page of {len(replay.static_html()) / 1e6:.2f} MB")
replay
