"""One point of a stability map: a landing from touchdown, stopped early, classified.

The boundary search asks one question many thousand times: does the paper's UAV, touching
down at (slope, vy) with the descent speed vz, stay up? :func:`simulate_landing` answers it
with the same scenario as :func:`uavland.scenarios.landing_case` (``start="touchdown"``, the
gear adapted to the slope at the touchdown point, the paper's stability criterion checked at
every logged sample) and two early stops, which are what make a sweep affordable. Each ends a
landing only when its verdict is the verdict of the full run (docs/boundary.rst derives them;
``benchmarks/bench_boundary.py`` checks them against full runs):

* **overturned**: the first logged sample whose stability distance (paper eq. 5) is negative;
  the criterion of :mod:`uavland.stability`, evaluated by a compiled copy of it. A landing is
  overturned when that distance is negative at any sample, so the first one decides it.
* **certified** stable (``certify``, on by default): every footpad sticks and the kinetic
  energy plus the energy stored in the springs (contacts, absorbers, servos) is below the
  energy that tipping over the nearest edge of the footprint needs, over a margin
  (:data:`CERTIFICATE_MARGIN`). The vehicle is passive, so its mechanical energy never grows:
  it cannot climb that barrier (:meth:`_Watch.certified`, :func:`tipping_barrier`).

A third stop, **settled** (every generalized velocity below ``settle_speed`` [m/s, rad/s] for
``settle_time`` [s]), is off by default (``settle_speed = 0``): a vehicle balancing on two legs
just past the boundary can tip slowly enough to pass it (at 14 deg, vy = 3.056 m/s it ended a
landing that overturns later), which the certificate's energy margin rules out.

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

import functools
import math
import time
import warnings
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from uavland.constants import STANDARD_GRAVITY
from uavland.contact_step import MODE_STICK
from uavland.errors import (
    AdaptationError,
    SimulationDiverged,
    StableStepWarning,
    TaskTimeout,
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
#: Settling speed of the settling stop [m/s or rad/s]: 0, off (see the module docstring; 0.02
#: was the default before the certificate).
SETTLE_SPEED = 0.0
#: How long every velocity must stay below it [s]: longer than a rocking motion's turning
#: point lingers there (an angular speed below 0.02 rad/s lasts about 0.04 s / alpha_dot).
SETTLE_TIME_S = 0.1
#: Rate at which the stability criterion is checked [Hz]: the rate of landing_case's log (None:
#: 1 kHz, or the nearest exact rate below it, see Simulation.run).
CHECK_RATE_HZ: float | None = None


#: The stable certificate's margin [-]: the stored and kinetic energy must be below the tipping
#: barrier divided by this. The barrier is that of the vehicle tipping as a rigid body about
#: an edge of its footprint; its legs flex, and the engine's energy balance drifts by up to
#: about 0.4 J in a landing (docs/convergence.rst), both small beside a factor 2 of a barrier
#: of tens of joules. The benchmark checks every certified landing against its full run.
CERTIFICATE_MARGIN = 2.0
#: The certificate is tried every this many checks of the criterion (10 ms at 1 kHz): it costs
#: more than the criterion, and a landing it ends is decided to within that time.
CERTIFICATE_EVERY = 10


def tipping_barrier(com: NDArray[np.float64], feet: NDArray[np.float64]) -> float:
    """Least rise of the centre of mass that tips the vehicle over an edge of its footprint [m].

    The footprint is the convex hull of the footpads (their projection on the horizontal
    plane, paper eq. 5). Tipping about the edge through the footpads ``p`` and ``p'`` as a rigid
    body turns the centre of mass on a circle about that line, of radius ``r`` (its distance
    from the line); the highest point of the circle, which it must pass to tip over, lies
    ``r sqrt(1 - e_z^2)`` above the circle's centre (``e``: the edge's unit direction). The
    barrier is the smallest rise over the hull's edges.

    Args:
        com: Centre of mass, world frame [m], shape (3,).
        feet: Footpad positions, world frame [m], shape (n, 3), n >= 3.
    """
    hull = _hull_order(feet[:, :2])
    best = math.inf
    for a, b in zip(hull, hull[1:] + hull[:1], strict=True):
        p, edge = feet[a], feet[b] - feet[a]
        length = float(np.linalg.norm(edge))
        if length <= 0.0:
            continue
        e = edge / length
        w = (com - p) - float(np.dot(com - p, e)) * e
        r = float(np.linalg.norm(w))
        centre_z = float(com[2] - w[2])
        rise = centre_z + r * math.sqrt(max(0.0, 1.0 - e[2] * e[2])) - float(com[2])
        best = min(best, rise)
    return best


def _hull_order(points: NDArray[np.float64]) -> list[int]:
    """Indices of the convex hull of 2-D points, counter-clockwise (monotone chain)."""
    order = sorted(range(len(points)), key=lambda i: (points[i, 0], points[i, 1]))

    def cross(o: int, a: int, b: int) -> float:
        return float(
            (points[a, 0] - points[o, 0]) * (points[b, 1] - points[o, 1])
            - (points[a, 1] - points[o, 1]) * (points[b, 0] - points[o, 0])
        )

    lower: list[int] = []
    for i in order:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], i) <= 0.0:
            lower.pop()
        lower.append(i)
    upper: list[int] = []
    for i in reversed(order):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], i) <= 0.0:
            upper.pop()
        upper.append(i)
    return lower[:-1] + upper[:-1]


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
        certify: bool = False,
    ) -> None:
        self.sim = sim
        self.model = sim.model
        self.data = sim.model.createData()
        self.frames = [sim.model.getFrameId(f.name) for f in sim.vehicle.footpads]
        self.feet = np.empty((len(self.frames), 3))
        self.com = np.zeros(3)
        self.weight = float(pin.computeTotalMass(sim.model)) * float(sim.physics.gravity)
        self.reset(settle_speed, settle_time, deadline, certify)

    def reset(
        self, settle_speed: float, settle_time: float, deadline: float | None, certify: bool
    ) -> None:
        """Ready for a new run (the simulation's model, data and frames are kept)."""
        self.certify = certify
        self.certified_at: float | None = None
        self.margin_j: float | None = None
        self.settle_speed = settle_speed
        self.settle_time = settle_time
        self.deadline = deadline
        self.calm_since: float | None = None
        self.reason = "duration"
        self.d_min = math.inf
        self.overturn_time: float | None = None
        self.checks = 0
        self.check_time_s = 0.0

    def distance(self, q: NDArray[np.float64]) -> float:
        self.com[:] = pin.centerOfMass(self.model, self.data, q, False)
        for i, f in enumerate(self.frames):
            self.feet[i] = pin.updateFramePlacement(self.model, self.data, f).translation
        return float(
            stability_distance_fast(self.feet[:, :2], float(self.com[0]), float(self.com[1]))
        )

    def certified(
        self, t: float, q: NDArray[np.float64], v: NDArray[np.float64], distance: float
    ) -> bool:
        """Whether the landing is certainly stable now (see docs/boundary.rst).

        Every footpad sticks, and the kinetic and stored energy are below the tipping barrier
        over :data:`CERTIFICATE_MARGIN`. The mechanical energy (kinetic, gravity, springs) of
        the passive vehicle never grows, so its centre of mass can never rise by more than
        (kinetic + stored) / weight: short of every edge's barrier, it cannot tip over one.
        Uses the state of :meth:`distance`, and its value ``distance`` [m].
        """
        if not np.all(self.sim.footpad_modes() == MODE_STICK):
            return False
        free = float(pin.computeKineticEnergy(self.model, self.data, q, v))
        free += self.sim.stored_energy(q)
        # A quick refusal, before the hull: tipping over the nearest edge raises the centre of
        # mass by about the stability distance or less (exactly at most that over a level
        # edge). Refusing can only delay a certificate, never give a wrong one.
        if free * CERTIFICATE_MARGIN >= 2.0 * self.weight * distance:
            return False
        barrier = self.weight * tipping_barrier(self.com, self.feet)
        if free * CERTIFICATE_MARGIN < barrier:
            self.certified_at = t
            self.margin_j = barrier / CERTIFICATE_MARGIN - free
            return True
        return False

    def __call__(self, t: float, q: NDArray[np.float64], v: NDArray[np.float64]) -> bool:
        start = time.perf_counter()
        try:
            return self._check(t, q, v)
        finally:
            self.check_time_s += time.perf_counter() - start

    def _check(self, t: float, q: NDArray[np.float64], v: NDArray[np.float64]) -> bool:
        self.checks += 1
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise TaskTimeout(f"the simulation ran past its wall-clock budget at t = {t:.4g} s")
        d = self.distance(q)
        self.d_min = min(self.d_min, d)
        if d < 0.0:
            self.reason = OVERTURNED
            self.overturn_time = t
            return True
        if self.certify and self.checks % CERTIFICATE_EVERY == 0 and self.certified(t, q, v, d):
            self.reason = "certified"
            return True
        if self.settle_speed > 0.0 and float(np.max(np.abs(v))) < self.settle_speed:
            if self.calm_since is None:
                self.calm_since = t
            elif t - self.calm_since >= self.settle_time - 1e-12:
                self.reason = "settled"
                return True
        else:
            self.calm_since = None
        return False


#: Simulations kept per worker process, one per (vehicle, physics, slope, gear, step): a
#: sweep lands each slope many times, and building the simulation and adapting the gear cost
#: a sixth of a landing (benchmarks/bench_boundary.py's profile). A run resets everything it
#: reads (Simulation.run), so a reused simulation gives the bit-identical result.
_SIMULATIONS: dict[tuple[int, int, float, float], tuple[Any, ...]] = {}
#: Most simulations kept (the paper's map has 41 slopes).
SIMULATIONS_KEPT = 64


def _landing_setup(
    vehicle: Vehicle, physics: Physics, slope_deg: float, vz: float, vy: float, dt: float
) -> tuple[Simulation, _Watch, Any]:
    """The simulation of a slope (kept), its watch, and the touchdown state for (vz, vy)."""
    key = (id(vehicle), id(physics), float(slope_deg), float(dt))
    kept = _SIMULATIONS.get(key)
    if kept is None or kept[0] is not vehicle or kept[1] is not physics:
        terrain = terrain_for(slope_deg)
        gravity = physics.gravity or STANDARD_GRAVITY
        state, targets = touchdown_state(
            vehicle, terrain, vz=0.0, start="touchdown", gravity=gravity
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StableStepWarning)
            sim = Simulation(vehicle, terrain, physics, dt=dt, targets=targets)
        watch = _Watch(sim, 0.0, 0.0, None)
        if len(_SIMULATIONS) >= SIMULATIONS_KEPT:
            _SIMULATIONS.pop(next(iter(_SIMULATIONS)))
        # vehicle and physics are kept in the value too: their ids cannot be reused meanwhile
        kept = (vehicle, physics, sim, watch, state)
        _SIMULATIONS[key] = kept
    _, _, sim, watch, state = kept
    v = state.v.copy()
    # touchdown_state's velocity: vy along +y, vz down (the base is level at touchdown)
    v[1] = vy
    v[2] = -vz
    return sim, watch, type(state)(state.t, state.q.copy(), v)


def _vehicle(params: dict[str, Any] | None, gear: str) -> Vehicle:
    from uavland.vehicle.params import VehicleParams

    if params is None:
        return _paper_vehicle(gear)
    return Vehicle.paper(
        gear=gear,  # type: ignore[arg-type]
        params=VehicleParams.from_dict(params),
    )


@functools.lru_cache(maxsize=2)
def _paper_vehicle(gear: str) -> Vehicle:
    """The paper's vehicle with a gear, built once per process (its simulations are kept)."""
    return Vehicle.paper(gear=gear)  # type: ignore[arg-type]


@functools.lru_cache(maxsize=1)
def _paper_physics() -> Physics:
    return Physics.paper()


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
    certify: bool = True,
    profile: dict[str, float] | None = None,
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
        settle_speed: Stop once every velocity stays below this [m/s or rad/s]; 0 (the
            default) disables the settling stop.
        settle_time: ... for this long [s].
        timeout: Wall-clock budget of the run [s] (None: unlimited).
        certify: Also stop as stable as soon as the energy certificate holds
            (:meth:`_Watch.certified`, docs/boundary.rst).
        profile: If given, where the wall time went is added to it [s], by piece
            (``set_up``; ``stepping``: the compiled steps and the effective-mass refreshes;
            ``logging``: the run's loop around them; ``stop_checks``; ``trajectory``: the
            run's preparation and its Trajectory; ``result``): kept out of the metrics, which
            are the same on every executor.

    Returns:
        The outcome (one of :data:`OUTCOMES`) and a dictionary of metrics (plain values).
    """
    start = time.perf_counter()
    deadline = None if timeout is None else start + timeout
    metrics: dict[str, Any] = {"excluded": is_excluded(slope_deg, vy, vz)}
    try:
        v = vehicle if vehicle is not None else _vehicle(None, gear)
        physics = physics or _paper_physics()
        sim, watch, state = _landing_setup(v, physics, slope_deg, vz, vy, dt)
        watch.reset(settle_speed, settle_time, deadline, certify)
        set_up = time.perf_counter()
        traj = sim.run(state, duration, log_rate=CHECK_RATE_HZ, stop=watch)
        ran = time.perf_counter()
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
    # Where the landing's wall time went (benchmarks/bench_boundary.py's profile) [s]: the
    # run's wall time beyond the engine's own (its meta) is building the Trajectory.
    run_s = ran - set_up
    engine_s = float(traj.meta.get("wall_time_s", run_s))
    stepping_s = float(traj.meta.get("stepping_time_s", engine_s))
    if profile is not None:
        for piece, seconds in (
            ("set_up", set_up - start),
            ("stepping", stepping_s),
            ("logging", max(0.0, engine_s - stepping_s - watch.check_time_s)),
            ("stop_checks", watch.check_time_s),
            ("trajectory", max(0.0, run_s - engine_s)),
            ("result", time.perf_counter() - ran),
        ):
            profile[piece] = profile.get(piece, 0.0) + seconds
    metrics.update(
        {
            "overturned": outcome == OVERTURNED,
            "overturn_time_s": watch.overturn_time,
            "stop_reason": watch.reason,
            "min_stability_distance_m": float(watch.d_min),
            "certified_at_s": watch.certified_at,
            "certificate_margin_j": watch.margin_j,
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
