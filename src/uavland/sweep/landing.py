"""One point of a stability map: a landing from touchdown, stopped early, classified.

The boundary search asks one question many thousand times: does the paper's UAV, touching
down at (slope, vy) with the descent speed vz, stay up? :func:`simulate_landing` answers it
with the same scenario as :func:`uavland.scenarios.landing_case` (``start="touchdown"``, the
gear adapted to the slope at the touchdown point, the paper's stability criterion checked at
every logged sample) and two early stops, which are what make a sweep affordable:

* **overturned**: the first logged sample whose stability distance (paper eq. 5) is negative;
  the criterion of :mod:`uavland.stability`, evaluated by a compiled copy of it;
* **settled**: every generalized velocity below ``settle_speed`` [m/s, rad/s] for
  ``settle_time`` [s] with the stability distance positive. At 2 cm/s the vehicle's kinetic
  energy is about 10 mJ, three orders of magnitude below the work needed to tip its centre of
  mass over a side of the footprint (about 15 J for the paper's UAV). But a vehicle balancing
  on two legs just past the boundary can tip slowly enough to pass this test: of the 82
  bracket ends of the paper's map that ``benchmarks/bench_boundary.py`` lands again for 2.2 s,
  one (14 deg, vy = 3.056 m/s, the stable end of that slope's bracket) was stopped as settled
  and overturns later.

Otherwise the run ends at ``duration`` (2.2 s: the paper's slowest overturn is at 1.8 s).

Outcomes (:data:`OUTCOMES`): ``stable``, ``overturned``, ``diverged`` (the engine's
divergence or tunnelling guards), ``beyond adaptation limit`` (the gear cannot adapt to the
slope: the yellow region of the paper's Figure 10), ``error`` (anything else, with its
message) and ``timeout`` (the run took longer than its wall-clock budget).

**Excluded points** (the red region of Figure 10b). A start at touchdown means that the
footpads are on the ground at t = 0 with the descent speed vz. On a slope rising towards +y
a down-slope speed vy < 0 makes the ground fall away at ``|vy| tan(alpha)``: when that exceeds
vz the footpads leave the ground at once, the vehicle flies a parabola and touches down again
later and faster than vz. The paper leaves these points out of its study. uavland's rule::

    excluded  <=>  vy < 0  and  |vy| tan(alpha) > vz

The edge, vy = -vz / tan(alpha), is the paper's most negative boundary value (-10.037 m/s at
8.5 deg, -4.121 m/s at 20 deg). When such a point is simulated anyway, its metrics say what
happened: ``lost_contact_at_start`` and the descent speed of the second touchdown,
``retouch_descent_speed_mps``.
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from uavland.constants import STANDARD_GRAVITY
from uavland.errors import (
    AdaptationError,
    SimulationDiverged,
    StableStepWarning,
    UavlandError,
)
from uavland.physics import Physics
from uavland.scenarios import touchdown_state
from uavland.simulation import DEFAULT_DT, Simulation
from uavland.stability import stability_distance_fast
from uavland.terrain import Flat, Slope, Terrain
from uavland.vehicle.model import Vehicle

STABLE = "stable"
OVERTURNED = "overturned"
DIVERGED = "diverged"
BEYOND_LIMIT = "beyond adaptation limit"
ERROR = "error"
TIMEOUT = "timeout"
#: Every outcome a simulation can have; only ``stable`` counts as a stable landing.
OUTCOMES = (STABLE, OVERTURNED, DIVERGED, BEYOND_LIMIT, ERROR, TIMEOUT)
#: Outcomes of a task that failed as a computation (retried on request), not as a landing.
FAILED = (ERROR, TIMEOUT)

#: Simulated time of one landing [s]: the paper's slowest overturn comes at 1.8 s.
DURATION_S = 2.2
#: Settling speed of the early stop [m/s or rad/s] (see the module docstring).
SETTLE_SPEED = 0.02
#: How long every velocity must stay below it [s]: longer than a rocking motion's turning
#: point lingers there (an angular speed below 0.02 rad/s lasts about 0.04 s / alpha_dot).
SETTLE_TIME_S = 0.1
#: Rate at which the stability criterion is checked [Hz]: the rate of landing_case's log (None:
#: 1 kHz, or the nearest exact rate below it, see Simulation.run).
CHECK_RATE_HZ: float | None = None


class TaskTimeout(UavlandError):
    """A simulation ran past its wall-clock budget."""


def is_excluded(slope_deg: float, vy: float, vz: float) -> bool:
    """Whether the paper leaves the point out: the ground falls away faster than vz.

    Args:
        slope_deg: Slope angle [deg], rising towards +y.
        vy: Horizontal speed along +y [m/s].
        vz: Descent speed [m/s], positive down.
    """
    return vy < 0.0 and -vy * math.tan(math.radians(slope_deg)) > vz


def exclusion_edge(slope_deg: float, vz: float) -> float | None:
    """The most negative vy that is not excluded, -vz / tan(alpha) [m/s]; None on flat ground."""
    tan = math.tan(math.radians(slope_deg))
    return None if tan <= 0.0 else -vz / tan


def upslope_trend_vy(slope_deg: float, vz: float) -> float:
    """The paper's up-slope trend line (Figure 10a, red dashes): vy = vz tan(alpha) [m/s].

    Above it the footpads' motion relative to the slope at touchdown is up the slope.
    """
    return vz * math.tan(math.radians(slope_deg))


def terrain_for(slope_deg: float) -> Terrain:
    """The landing surface: flat ground at 0 deg, else a plane rising towards +y."""
    return Flat() if slope_deg == 0.0 else Slope(angle_deg=slope_deg)


class _Watch:
    """The stop condition: overturn, settling and the wall-clock budget, checked per sample."""

    def __init__(
        self,
        sim: Simulation,
        settle_speed: float,
        settle_time: float,
        deadline: float | None,
    ) -> None:
        self.model = sim.model
        self.data = sim.model.createData()
        self.frames = [sim.model.getFrameId(f.name) for f in sim.vehicle.footpads]
        self.feet = np.empty((len(self.frames), 2))
        self.settle_speed = settle_speed
        self.settle_time = settle_time
        self.deadline = deadline
        self.calm_since: float | None = None
        self.reason = "duration"
        self.d_min = math.inf
        self.overturn_time: float | None = None
        self.checks = 0

    def distance(self, q: NDArray[np.float64]) -> float:
        com = pin.centerOfMass(self.model, self.data, q, False)
        for i, f in enumerate(self.frames):
            self.feet[i] = pin.updateFramePlacement(self.model, self.data, f).translation[:2]
        return float(stability_distance_fast(self.feet, float(com[0]), float(com[1])))

    def __call__(self, t: float, q: NDArray[np.float64], v: NDArray[np.float64]) -> bool:
        self.checks += 1
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise TaskTimeout(f"the simulation ran past its wall-clock budget at t = {t:.4g} s")
        d = self.distance(q)
        self.d_min = min(self.d_min, d)
        if d < 0.0:
            self.reason = OVERTURNED
            self.overturn_time = t
            return True
        if float(np.max(np.abs(v))) < self.settle_speed:
            if self.calm_since is None:
                self.calm_since = t
            elif t - self.calm_since >= self.settle_time - 1e-12:
                self.reason = "settled"
                return True
        else:
            self.calm_since = None
        return False


def _vehicle(params: dict[str, Any] | None, gear: str) -> Vehicle:
    from uavland.vehicle.params import VehicleParams

    return Vehicle.paper(
        gear=gear,  # type: ignore[arg-type]
        params=None if params is None else VehicleParams.from_dict(params),
    )


def simulate_landing(
    slope_deg: float,
    vy: float,
    *,
    vz: float = 1.5,
    gear: str = "adaptive",
    vehicle: Vehicle | None = None,
    physics: Physics | None = None,
    dt: float = DEFAULT_DT,
    duration: float = DURATION_S,
    settle_speed: float = SETTLE_SPEED,
    settle_time: float = SETTLE_TIME_S,
    timeout: float | None = None,
) -> tuple[str, dict[str, Any]]:
    """Simulate one landing from touchdown and classify it (see the module docstring).

    Args:
        slope_deg: Slope angle [deg], rising towards +y.
        vy: Horizontal speed along +y [m/s] (the paper's V_Y).
        vz: Descent speed at touchdown [m/s], positive down (the paper's V_Z).
        gear: ``"adaptive"`` or ``"conventional"``.
        vehicle: The vehicle (default the paper's UAV with that gear).
        physics: The physics (default :meth:`Physics.paper`).
        dt: Time step [s].
        duration: Longest simulated time [s].
        settle_speed: Early stop once every velocity stays below this [m/s or rad/s]; 0
            disables the settling stop.
        settle_time: ... for this long [s].
        timeout: Wall-clock budget of the run [s] (None: unlimited).

    Returns:
        The outcome (one of :data:`OUTCOMES`) and a dictionary of metrics (plain values).
    """
    start = time.perf_counter()
    deadline = None if timeout is None else start + timeout
    metrics: dict[str, Any] = {"excluded": is_excluded(slope_deg, vy, vz)}
    try:
        v = vehicle if vehicle is not None else _vehicle(None, gear)
        physics = physics or Physics.paper()
        terrain = terrain_for(slope_deg)
        state, targets = touchdown_state(
            v, terrain, vz=vz, vy=vy, start="touchdown", gravity=physics.gravity or STANDARD_GRAVITY
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StableStepWarning)
            sim = Simulation(v, terrain, physics, dt=dt, targets=targets)
        watch = _Watch(sim, settle_speed, settle_time, deadline)
        traj = sim.run(state, duration, log_rate=CHECK_RATE_HZ, stop=watch)
    except AdaptationError as exc:
        metrics["message"] = str(exc)
        return BEYOND_LIMIT, metrics
    except SimulationDiverged as exc:
        metrics["message"] = f"{type(exc).__name__}: {exc}"
        return DIVERGED, metrics
    except TaskTimeout as exc:
        metrics["message"] = str(exc)
        return TIMEOUT, metrics
    if watch.reason == "duration":
        # The engine logs the last sample without asking the stop condition: check it here.
        watch.d_min = min(watch.d_min, watch.distance(np.asarray(sim.to_model_q(traj.q[-1]))))
        if watch.d_min < 0.0:
            watch.reason = OVERTURNED
            watch.overturn_time = float(traj.time[-1])
    outcome = OVERTURNED if watch.reason == OVERTURNED else STABLE
    metrics.update(_trajectory_metrics(traj, vz))
    metrics.update(
        {
            "overturned": outcome == OVERTURNED,
            "overturn_time_s": watch.overturn_time,
            "stop_reason": watch.reason,
            "min_stability_distance_m": float(watch.d_min),
            "simulated_time_s": float(traj.time[-1]),
            "steps": int(traj.meta["steps"]),
        }
    )
    return outcome, metrics


def _trajectory_metrics(traj: Any, vz: float) -> dict[str, Any]:
    """Peak forces, final roll and the airborne phase right after t = 0, if any."""
    contact = np.asarray(traj.contact_active, dtype=bool)
    t = np.asarray(traj.time)
    touching: NDArray[np.bool_] = np.asarray(contact.any(axis=1), dtype=bool)
    lost = bool(t.size > 1 and not touching[1:].all())
    retouch_time = None
    retouch_speed = None
    if lost:
        off = int(np.argmin(touching[1:])) + 1
        again = np.flatnonzero(touching[off:])
        if again.size:
            i = off + int(again[0])
            retouch_time = float(t[i])
            # descent speed (paper sign, positive down) just before the second touchdown
            retouch_speed = float(traj.vertical_velocity[max(i - 1, 0)])
    fn = np.asarray(traj.normal_force)
    return {
        "peak_normal_force_n": fn.max(axis=0).tolist(),
        "final_roll_deg": float(traj.roll_deg[-1]),
        "lost_contact_at_start": lost,
        "retouch_time_s": retouch_time,
        "retouch_descent_speed_mps": retouch_speed,
    }
