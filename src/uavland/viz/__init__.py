"""Plots and replays of recorded trajectories (never of the running loop)."""
