"""Analytic outcome maps: known boundaries, to check the search and the sweep machinery.

Each function has the signature of a :class:`~uavland.sweep.tasks.FunctionTask`,
``f(slope_deg, vy, **params)``, and costs nothing (unless asked to sleep), so a test can check
that a search finds a boundary it knows, exactly, and that the runner, the store and the
executors behave, without simulating. Use them by import path::

    stability_boundary(slopes_deg=[0, 5], function="uavland.sweep.synthetic:intervals",
                       function_params={"stable": [[-2.5, 1.7283]]})
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from collections.abc import Sequence
from typing import Any

from uavland.errors import SimulationDiverged


def intervals(
    slope_deg: float,
    vy: float,
    stable: Sequence[Sequence[float]] = ((-1.7283, 1.7283),),
    tilt: float = 0.0,
    delay: float = 0.0,
    raise_at: Sequence[float] = (),
    diverge_at: Sequence[float] = (),
    hang_at: Sequence[float] = (),
    hang_hard_at: Sequence[float] = (),
    die_at: Sequence[float] = (),
) -> tuple[str, dict[str, Any]]:
    """Stable inside closed intervals of vy, which move with the slope.

    Args:
        slope_deg: Slope [deg].
        vy: Speed [m/s].
        stable: The stable intervals [[lo, hi], ...] at 0 deg [m/s].
        tilt: How far the intervals move per degree of slope [m/s per deg].
        delay: Sleep this long first [s] (a stand-in for a simulation's cost).
        raise_at: Speeds at which it raises RuntimeError [m/s] (within 1e-9).
        diverge_at: Speeds at which it raises SimulationDiverged [m/s].
        hang_at: Speeds at which it sleeps for an hour [m/s].
        hang_hard_at: Speeds at which it blocks SIGALRM, then sleeps for an hour: a hang the
            worker cannot interrupt (only the runner's backstop ends it).
        die_at: Speeds at which its worker process kills itself (SIGKILL); ignored in a
            main process, so that it never kills a driver.
    """
    if delay > 0.0:
        time.sleep(delay)
    if any(abs(vy - v) < 1e-9 for v in raise_at):
        raise RuntimeError(f"synthetic failure at vy = {vy:g} m/s")
    if any(abs(vy - v) < 1e-9 for v in diverge_at):
        return "diverged", {"message": f"synthetic divergence at vy = {vy:g} m/s"}
    if any(abs(vy - v) < 1e-9 for v in hang_at):
        time.sleep(3600.0)
    if any(abs(vy - v) < 1e-9 for v in hang_hard_at):
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGALRM})
        time.sleep(3600.0)
    if any(abs(vy - v) < 1e-9 for v in die_at) and multiprocessing.parent_process() is not None:
        os.kill(os.getpid(), signal.SIGKILL)
    shift = tilt * slope_deg
    inside = any(lo + shift <= vy <= hi + shift for lo, hi in stable)
    return ("stable" if inside else "overturned"), {"shift_mps": shift}


def paper_like(slope_deg: float, vy: float, delay: float = 0.0) -> str:
    """A map shaped like the paper's Figure 10 (not its values).

    Stable for ``-10.037 - 0.1 |slope - 8.5| <= vy <= 1.728 - 0.0236 min(slope, 20 - slope)``
    (the positive boundary dips to 1.492 at 10 deg, as the paper's does), with an unstable
    island from 0.8 to 1.1 m/s at 12 to 14 deg, wider than the default scan step.
    """
    if delay > 0.0:
        time.sleep(delay)
    high = 1.728 - 0.0236 * min(slope_deg, 20.0 - slope_deg)
    low = -10.037 - 0.1 * abs(slope_deg - 8.5)
    if 12.0 <= slope_deg <= 14.0 and 0.8 <= vy <= 1.1:
        return "overturned"
    return "stable" if low <= vy <= high else "overturned"


def always_fails(slope_deg: float, vy: float) -> str:
    """Raises at every point (for failure handling)."""
    raise SimulationDiverged(f"synthetic divergence at {slope_deg:g} deg, {vy:g} m/s")


__all__ = ["always_fails", "intervals", "paper_like"]
