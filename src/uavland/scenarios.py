"""The paper's experiments as scenarios: drop tests (section 3.2) and landing cases (4.2).

A landing is an initial state, a terrain, a gear and stop conditions:

* the **adaptive** gear is adapted to the terrain at the touchdown point first (section 3.1),
  so that its four footpads touch at once; the **conventional** gear (rigid fulcrums) is
  simply lowered until its first footpad touches;
* ``start="drop"`` (section 3.2's drop test): the vehicle free-falls from h = v^2 / (2 g)
  above its touchdown pose, travelling at the horizontal speed, and reaches the terrain at
  the descent speed after t = v / g (0.153 s at 1.5 m/s);
* ``start="touchdown"``: the footpads start on the surface with the descent and horizontal
  speeds. This is what the paper's stability boundary needs (section 4.3): its initial
  vertical velocity of 1.5 m/s is the touchdown speed, and it excludes the region where the
  vehicle "is not in direct contact with the landing surface at the beginning of the
  simulation", which only makes sense for a start at touchdown. (On a slope, a fast
  down-slope speed makes the ground fall away faster than the vehicle descends,
  ``|vy| tan(alpha) > vz``, and the first real touchdown comes later and faster: the paper's red
  region of Figure 10b. Its edge at 8.5 deg is vz / tan 8.5 deg = 10.04 m/s, the paper's most
  negative boundary value, -10.037 m/s.)

Speeds follow the paper: ``vz`` is the descent speed (positive down), ``vy`` the horizontal
speed along +Y_b (uavland's +y, towards the rising side of a slope).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uavland.errors import ParameterError
from uavland.landing import G, Start, terrain_for, touchdown_state
from uavland.physics import Physics
from uavland.simulation import DEFAULT_DT, Controller, Simulation
from uavland.stability import StabilityHistory, stability_history
from uavland.terrain import Terrain
from uavland.trajectory import Trajectory
from uavland.vehicle.model import Vehicle
from uavland.vehicle.params import GearName, check_gear

#: The roll has settled once it stays within this of its final value [deg]: a tenth of the
#: paper's smallest reported steady-roll difference between its two tools (0.01 deg is below
#: what a plot shows; 0.5 deg is what it shows).
ROLL_SETTLE_BAND_DEG = 0.5
#: Steady values are averaged over the last part of the run [s].
STEADY_WINDOW_S = 0.2


@dataclass(frozen=True, slots=True)
class LandingResult:
    """The outcome of one landing.

    Attributes:
        vehicle: The vehicle that landed (the conventional one for ``gear="conventional"``).
        terrain: The terrain.
        trajectory: The logged trajectory.
        stability: The stability distance along it.
        metrics: The figures of ``uavland drop --json`` (see :func:`landing_metrics`).
        settings: The scenario's inputs (speeds, start, gear, dt, duration).
    """

    vehicle: Vehicle
    terrain: Terrain
    trajectory: Trajectory
    stability: StabilityHistory
    metrics: dict[str, Any]
    settings: dict[str, Any] = field(default_factory=dict)


def _vehicle_for(vehicle: Vehicle | None, gear: GearName) -> Vehicle:
    check_gear(gear)
    if vehicle is None:
        return Vehicle.paper(gear=gear)
    if gear == "conventional" and vehicle.gear == "adaptive":
        if vehicle.params is None:
            raise ParameterError("gear", "a conventional gear needs the vehicle's parameters")
        return Vehicle.conventional(vehicle.params)
    if gear == "adaptive" and vehicle.gear == "conventional":
        raise ParameterError(
            "gear", "'adaptive' was asked for a conventional vehicle; pass Vehicle.paper()"
        )
    return vehicle


def landing_metrics(
    trajectory: Trajectory, stability: StabilityHistory, wall_time: float | None = None
) -> dict[str, Any]:
    """The figures of a landing (the ``uavland drop --json`` contract).

    Keys: ``overturned``, ``overturn_time_s``, ``touchdown_time_s`` (the first footpad's,
    located inside its step), ``peak_normal_force_n`` and ``peak_normal_force_time_s`` (per
    footpad: the supremum of the normal law over the run, kept by the engine at every sub-step,
    not a logged sample), ``peak_applied_normal_force_n`` and
    ``peak_applied_normal_force_time_s`` (per footpad: the largest mean force one step
    applied, impulse / dt, and its step's start), ``min_vertical_velocity_mps`` (the paper's
    sign: negative on the rebound), ``steady_roll_deg``, ``steady_stroke_m`` (per absorber),
    ``steady_total_normal_force_n``, ``roll_settle_time_s``, ``min_stability_distance_m``,
    ``energy_balance_error_j``, ``steps``, ``wall_time_s``, ``stop_reason``.
    """
    t = trajectory.time
    fn = trajectory.normal_force
    touched = trajectory.touchdown_times
    touched = touched[np.isfinite(touched)]
    touchdown = float(np.min(touched)) if touched.size else None
    after = t >= (touchdown if touchdown is not None else t[-1])
    peaks = trajectory.peak_normal_force
    peak_times = trajectory.peak_normal_force_time
    vz_paper = trajectory.vertical_velocity
    window = t >= t[-1] - STEADY_WINDOW_S
    roll = trajectory.roll_deg
    final_roll = float(np.mean(roll[window]))
    outside = np.flatnonzero(np.abs(roll - final_roll) > ROLL_SETTLE_BAND_DEG)
    settle = (
        float(t[outside[-1] + 1])
        if outside.size and outside[-1] + 1 < t.size
        else (float(t[0]) if not outside.size else None)
    )
    stroke = trajectory.stroke
    return {
        "overturned": stability.overturned,
        "overturn_time_s": stability.overturn_time,
        "touchdown_time_s": touchdown,
        "peak_normal_force_n": peaks.tolist(),
        "peak_normal_force_time_s": peak_times.tolist(),
        "peak_applied_normal_force_n": trajectory.peak_applied_normal_force.tolist(),
        "peak_applied_normal_force_time_s": trajectory.peak_applied_normal_force_time.tolist(),
        "min_vertical_velocity_mps": float(np.min(vz_paper[after])) if after.any() else None,
        "steady_roll_deg": final_roll,
        "steady_stroke_m": (stroke[window].mean(axis=0).tolist() if stroke.shape[1] else []),
        "steady_total_normal_force_n": float(np.mean(fn[window].sum(axis=1))),
        "roll_settle_time_s": settle,
        "min_stability_distance_m": float(np.min(stability.d_min)),
        "energy_balance_error_j": float(np.max(np.abs(trajectory.energy_balance_error))),
        "steps": int(trajectory.meta["steps"]),
        "wall_time_s": float(
            wall_time if wall_time is not None else trajectory.meta["wall_time_s"]
        ),
        "stop_reason": trajectory.meta["stop_reason"],
    }


def land(
    vehicle: Vehicle | None,
    terrain: Terrain,
    *,
    vz: float = 1.5,
    vy: float = 0.0,
    gear: GearName | None = None,
    start: Start = "drop",
    duration: float = 2.0,
    dt: float = DEFAULT_DT,
    physics: Physics | None = None,
    log_rate: float | None = None,
    stop_on_overturn: bool = False,
    settle: bool = False,
    controller: Controller | None = None,
    control_rate: float | None = None,
) -> LandingResult:
    """Simulate one landing and evaluate the paper's criteria.

    Args:
        vehicle: The vehicle (default the paper's UAV with the chosen gear).
        terrain: The terrain.
        vz: Descent speed at touchdown [m/s], positive down (the paper's V_Z).
        vy: Horizontal speed [m/s] along +y (the paper's V_Y).
        gear: ``"adaptive"`` or ``"conventional"``; default the vehicle's own.
        start: ``"drop"`` or ``"touchdown"`` (see the module docstring).
        duration: Simulated time [s].
        dt: Time step [s].
        physics: Physical parameters; default :meth:`Physics.paper`.
        log_rate: Logging rate [Hz]; default 1 kHz or the nearest exact rate below it (see
            :meth:`Simulation.run <uavland.simulation.Simulation.run>`).
        stop_on_overturn: Stop at the first sample whose stability distance is negative.
        settle: Stop once the vehicle has settled.
        controller: A landing controller commanding the servos during the landing (see
            :meth:`Simulation.run <uavland.simulation.Simulation.run>`); its ``reset(sim)``
            method, if it has one, gets the simulation (servo names, adapted targets) first.
        control_rate: The controller's rate [Hz] (default as ``log_rate``).
    """
    if gear is None:
        gear = (
            "conventional"
            if vehicle is not None and vehicle.gear == "conventional"
            else ("adaptive")
        )
    v = _vehicle_for(vehicle, gear)
    physics = physics or Physics.paper()
    state, targets = touchdown_state(
        v, terrain, vz=vz, vy=vy, start=start, gravity=physics.gravity or G
    )
    sim = Simulation(v, terrain, physics, dt=dt, targets=targets)
    wall = _time.perf_counter()
    traj = sim.run(
        state,
        duration,
        log_rate=log_rate,
        settle=settle,
        controller=controller,
        control_rate=control_rate,
        stop_on_overturn=stop_on_overturn,
    )
    wall = _time.perf_counter() - wall
    history = stability_history(traj.time, traj.footpad_positions, traj.com)
    settings = {
        "terrain": terrain.spec or terrain.describe(),
        "vz_mps": vz,
        "vy_mps": vy,
        "gear": gear,
        "start": start,
        "duration_s": duration,
        "dt_s": dt,
    }
    return LandingResult(
        vehicle=v,
        terrain=terrain,
        trajectory=traj,
        stability=history,
        metrics=landing_metrics(traj, history, wall),
        settings=settings,
    )


def drop_test(
    vehicle: Vehicle | None,
    terrain: Terrain,
    vz: float = 1.5,
    vy: float = 0.0,
    gear: GearName | None = None,
    duration: float = 2.0,
    **kwargs: Any,
) -> LandingResult:
    """The paper's drop test (section 3.2): free fall onto the terrain at ``vz``.

    Same arguments as :func:`land` (``start`` defaults to ``"drop"``).
    """
    kwargs.setdefault("start", "drop")
    return land(vehicle, terrain, vz=vz, vy=vy, gear=gear, duration=duration, **kwargs)


#: The paper's two landing cases of section 4.2 (Figure 9): (slope_deg, vy_mps), vz = 1.5.
PAPER_LANDING_CASES: dict[str, tuple[float, float]] = {
    "flat_vy_1_5": (0.0, 1.5),
    "slope10_vy_minus_0_2": (10.0, -0.2),
}


def landing_case(
    slope_deg: float,
    vy: float,
    gear: GearName = "adaptive",
    *,
    vehicle: Vehicle | None = None,
    vz: float = 1.5,
    duration: float = 2.5,
    start: Start = "touchdown",
    **kwargs: Any,
) -> LandingResult:
    """A landing on a slope with a horizontal speed (section 4.2), from touchdown by default."""
    return land(
        vehicle,
        terrain_for(slope_deg),
        vz=vz,
        vy=vy,
        gear=gear,
        duration=duration,
        start=start,
        **kwargs,
    )


__all__ = [
    "G",
    "PAPER_LANDING_CASES",
    "GearName",
    "Start",
    "LandingResult",
    "drop_test",
    "land",
    "landing_case",
    "landing_metrics",
    "touchdown_state",
]
