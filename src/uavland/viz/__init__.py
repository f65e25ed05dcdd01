"""Plots and replays of recorded trajectories (never of the running loop).

The paper's figures and the plots of one landing (:mod:`uavland.viz.plots`; matplotlib is
imported when a figure is drawn, ``pip install 'uavland[viz]'``); the Meshcat replays are in
:mod:`uavland.viz.meshcat`.
"""

from uavland.viz.plots import figure7, figure9, figure10, plot_drop, plot_landing

__all__ = ["figure7", "figure9", "figure10", "plot_drop", "plot_landing"]
