"""One landing: what it is (:class:`LandingSpec`), how it starts, its verdict (:func:`classify`).

Every stability verdict of uavland comes from here: the calibration's fitted boundary
(:func:`uavland.calibration.boundary_at_slope`), the sensitivity study, and every point of a
stability map (:mod:`uavland.sweep`). A landing is a :class:`LandingSpec` (the vehicle's
parameters, the physics, the gear, the descent speed vz, the step, the duration and the stop
rules) at a point (slope, vy); :func:`classify` answers the question they all ask: does the
paper's UAV, touching down at (slope, vy) with the descent speed vz, stay up? It runs the
scenario of :func:`uavland.scenarios.landing_case` (``start="touchdown"``, the gear adapted to
the slope at the touchdown point, the paper's stability criterion checked at every logged
sample) with two early stops, which are what make a sweep affordable. Each ends a landing only
when its verdict is the verdict of the full run (docs/boundary.rst derives them;
``benchmarks/bench_boundary.py`` checks them against full runs):

* **overturned**: the first logged sample whose stability distance (paper eq. 5) is negative
  (:func:`uavland.stability.is_overturned`), checked by the run itself at every sample,
  compiled, from the placements the step computed (:meth:`Simulation.run
  <uavland.simulation.Simulation.run>`'s ``stop_on_overturn``, also what
  :func:`uavland.scenarios.land`'s ``stop_on_overturn`` asks). A landing is overturned when
  that distance is negative at any sample, so the first one decides it.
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

This module was ``uavland.sweep.landing``, which still re-exports its names.
"""

from __future__ import annotations

import functools
import math
import time
import warnings
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from uavland import kernel
from uavland.constants import STANDARD_GRAVITY
from uavland.contact_step import MODE_STICK
from uavland.errors import (
    AdaptationError,
    ParameterError,
    SimulationDiverged,
    StableStepWarning,
    TaskTimeout,
)
from uavland.gear import adapt, rest_on_terrain
from uavland.physics import Physics
from uavland.simulation import (
    DEFAULT_DT,
    Settling,
    Simulation,
    State,
    check_run_size,
    log_sample_bytes,
    steps_per_period,
)
from uavland.stability import is_overturned
from uavland.terrain import Flat, Slope, Terrain
from uavland.vehicle.model import Vehicle
from uavland.vehicle.params import GEARS, N_LEGS, GearName, VehicleParams, check_gear

Start = Literal["drop", "touchdown"]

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
#: Coarse scan step of a boundary search at one slope [m/s]: narrower than any stable island
#: seen on the paper's UAV (the one constant of the calibration, the sensitivity study and
#: :mod:`uavland.sweep`).
SCAN_MPS = 0.25
#: Gravity used for the drop height and time [m/s^2] when the physics does not say.
G = STANDARD_GRAVITY
#: Longest time step of a landing [s] (the engine's stable step is far below it).
MAX_DT_S = 0.01


def check_landing_settings(
    *,
    vz: float,
    dt: float,
    duration: float,
    settle_speed: float,
    settle_time: float,
    certify: bool,
) -> dict[str, float]:
    """The numbers of a landing, validated and as floats (-0.0 made 0.0).

    The one validation of :class:`LandingSpec` and :class:`~uavland.sweep.tasks.LandingTask`.

    Raises:
        ParameterError: A number that is not finite or out of its range, a run too large to log.
    """
    values = {
        "vz": vz,
        "dt": dt,
        "duration": duration,
        "settle_speed": settle_speed,
        "settle_time": settle_time,
    }
    out: dict[str, float] = {}
    for name, value in values.items():
        if isinstance(value, bool) or not math.isfinite(float(value)):
            raise ParameterError(name, f"must be a finite number, got {value!r}")
        out[name] = float(value) + 0.0
    if not isinstance(certify, bool):
        raise ParameterError("certify", f"must be True or False, got {certify!r}")
    if out["vz"] < 0.0:
        raise ParameterError("vz", f"must be a descent speed >= 0 [m/s], got {vz!r}")
    if not 0.0 < out["dt"] <= MAX_DT_S:
        raise ParameterError("dt", f"must be in (0, {MAX_DT_S:g}] [s], got {dt!r}")
    if out["duration"] <= 0.0:
        raise ParameterError("duration", f"must be > 0 [s], got {duration!r}")
    # An absurd duration is refused here, in the driver, not by every task in a worker:
    # the log of a landing of the adaptive gear (per leg 4 joints, 3 servos, 1 absorber).
    check_run_size(
        out["duration"],
        out["dt"],
        steps_per_period("log_rate", CHECK_RATE_HZ, out["dt"]) * out["dt"],
        log_sample_bytes(7 + 4 * N_LEGS, 6 + 4 * N_LEGS, N_LEGS, N_LEGS, 3 * N_LEGS),
    )
    return out


@dataclass(frozen=True, kw_only=True, slots=True)
class LandingSpec:
    """Everything about a landing but its point (slope, vy): what :func:`classify` lands.

    Attributes:
        vehicle: The paper-style vehicle's parameters (None: the paper's UAV).
        physics: The physics (None: :meth:`Physics.paper`).
        gear: ``"adaptive"`` or ``"conventional"``.
        vz: Descent speed at touchdown [m/s], positive down (the paper's V_Z).
        dt: Time step [s], in (0, 0.01].
        duration: Longest simulated time [s] (:data:`DURATION_S`).
        settle_speed: Stop once every velocity stays below this [m/s or rad/s]; 0 (the
            default) disables the settling stop.
        settle_time: ... for this long [s].
        certify: Also stop as stable as soon as the energy certificate holds
            (:meth:`_Watch.certified`, docs/boundary.rst).

    Raises:
        ParameterError: A gear, a number or a parameter object out of its range.
    """

    vehicle: VehicleParams | None = None
    physics: Physics | None = None
    gear: GearName = "adaptive"
    vz: float = 1.5
    dt: float = DEFAULT_DT
    duration: float = DURATION_S
    settle_speed: float = SETTLE_SPEED
    settle_time: float = SETTLE_TIME_S
    certify: bool = True

    def __post_init__(self) -> None:
        check_gear(self.gear)
        if self.vehicle is not None and not isinstance(self.vehicle, VehicleParams):
            raise ParameterError(
                "vehicle", f"must be VehicleParams or None, got {type(self.vehicle).__name__}"
            )
        if self.physics is not None and not isinstance(self.physics, Physics):
            raise ParameterError(
                "physics", f"must be a Physics or None, got {type(self.physics).__name__}"
            )
        numbers = check_landing_settings(
            vz=self.vz,
            dt=self.dt,
            duration=self.duration,
            settle_speed=self.settle_speed,
            settle_time=self.settle_time,
            certify=self.certify,
        )
        for name, value in numbers.items():
            object.__setattr__(self, name, value)

    @classmethod
    def of(cls, vehicle: Vehicle | VehicleParams | None = None, **kwargs: Any) -> LandingSpec:
        """A spec from a paper-style :class:`Vehicle` (its parameters) or VehicleParams.

        Raises:
            ParameterError: A vehicle without :class:`VehicleParams` (it could not be rebuilt
                in a worker).
        """
        return cls(vehicle=vehicle_params(vehicle), **kwargs)

    def built_vehicle(self) -> Vehicle:
        """The vehicle with the gear (built once per process)."""
        return _spec_vehicle(self.gear, self.vehicle)

    def built_physics(self) -> Physics:
        """The physics (:meth:`Physics.paper` when None)."""
        return self.physics if self.physics is not None else _paper_physics()


def vehicle_params(vehicle: Vehicle | VehicleParams | None) -> VehicleParams | None:
    """The parameters of a paper-style vehicle (None stays None: the paper's UAV).

    Raises:
        ParameterError: A :class:`Vehicle` without VehicleParams (a URDF of its own).
    """
    if vehicle is None or isinstance(vehicle, VehicleParams):
        return vehicle
    if isinstance(vehicle, Vehicle):
        if vehicle.params is None:
            raise ParameterError(
                "vehicle",
                f"{vehicle.name!r} has no VehicleParams: a landing spec rebuilds the vehicle "
                "from its parameters (use Vehicle.paper(params=...))",
            )
        return vehicle.params
    raise ParameterError("vehicle", f"must be a Vehicle or VehicleParams, got {vehicle!r}")


def touchdown_state(
    vehicle: Vehicle,
    terrain: Terrain,
    *,
    vz: float = 1.5,
    vy: float = 0.0,
    start: Start = "drop",
    touchdown_xy: tuple[float, float] = (0.0, 0.0),
    gravity: float = G,
) -> tuple[State, NDArray[np.float64] | None]:
    """Initial state of a landing and the motor targets (None for a gear without motors).

    Args:
        vehicle: Any vehicle; the adaptive one is adapted to the terrain at the touchdown point.
        terrain: The terrain.
        vz: Descent speed at touchdown [m/s] (the paper's V_Z, positive down), >= 0.
        vy: Horizontal speed along +y [m/s] (the paper's V_Y).
        start: ``"drop"`` (free fall from h = vz^2 / (2 g)) or ``"touchdown"``.
        touchdown_xy: World (x, y) of the body origin at touchdown [m].
        gravity: g [m/s^2], for the drop height and time.
    """
    if not (math.isfinite(vz) and vz >= 0.0):
        raise ParameterError("vz", f"must be a descent speed >= 0 [m/s], got {vz!r}")
    if not math.isfinite(vy):
        raise ParameterError("vy", f"must be finite [m/s], got {vy!r}")
    if start not in ("drop", "touchdown"):
        raise ParameterError("start", f"must be 'drop' or 'touchdown', got {start!r}")
    targets = None
    if vehicle.legs and vehicle.params is not None:
        adaptation = adapt(vehicle, terrain, touchdown_xy)
        q = adaptation.configuration(vehicle)
        targets = adaptation.motor_targets(vehicle)
    else:
        q = rest_on_terrain(vehicle, terrain, touchdown_xy)
    v = np.zeros(vehicle.nv)
    # The base is level, so its local frame is the world's: v[0:3] is the world velocity.
    v[1] = vy
    if start == "touchdown":
        v[2] = -vz
    else:
        fall = vz / gravity if gravity > 0.0 else 0.0
        q[1] -= vy * fall
        q[2] += 0.5 * gravity * fall * fall
    return State(0.0, q, v), targets


class OverturnProbe:
    """The stability distance (paper eq. 5) of any configuration, and the overturn test on it.

    The distance the run checks at every sample (``stop_on_overturn``) for a configuration
    given apart from a run: the certificate asks it, and a user's own stop condition may be
    one (``probe(t, q, v)`` is True once the vehicle has overturned, :meth:`overturned`).

    The distance is computed compiled (:func:`uavland.kernel.stability_at`: the engine's
    kinematics on a scratch copy of the simulation's arrays, its centre of mass, the stability
    distance), about 2 us where Pinocchio's calls from Python took 6; it equals the distance
    from Pinocchio's placements to round-off (tests/unit/test_kernel.py).

    Args:
        sim: The simulation whose vehicle it watches.
    """

    def __init__(self, sim: Simulation) -> None:
        self.model = sim.model
        self.data = sim.model.createData()
        self._engine = sim.engine_arrays()
        self._zero_v = np.zeros(sim.model.nv)
        #: Footpad positions of the last :meth:`distance`, world frame [m].
        self.feet = np.empty((sim.n_contacts, 3))
        #: Centre of mass of the last :meth:`distance`, world frame [m].
        self.com = np.zeros(3)

    @classmethod
    def of(cls, sim: Simulation) -> OverturnProbe:
        """The probe of a simulation's vehicle."""
        return cls(sim)

    def distance(self, q: NDArray[np.float64]) -> float:
        """The stability distance d_min at the configuration ``q`` [m] (negative: overturned).

        ``q`` is a configuration of the simulation's model (as the run hands it to a stop).
        """
        return float(
            kernel.stability_at(
                np.asarray(q, dtype=float), self._zero_v, *self._engine.arrays, self.feet, self.com
            )
        )

    @staticmethod
    def is_overturned(distance: float) -> bool:
        """Whether a distance [m] says overturned (:func:`uavland.stability.is_overturned`)."""
        return is_overturned(distance)

    def overturned(self, q: NDArray[np.float64]) -> bool:
        """Whether the vehicle has overturned at ``q``."""
        return self.is_overturned(self.distance(q))

    def __call__(self, t: float, q: NDArray[np.float64], v: NDArray[np.float64]) -> bool:
        """The stop condition: whether the vehicle has overturned at ``q`` (t and v unused)."""
        return self.overturned(q)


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
    """The stop condition: the certificate, settling and the wall-clock budget.

    The overturn the run checks itself (:meth:`Simulation.run`'s ``stop_on_overturn``, at every
    logged sample); this is asked every :attr:`every` samples.
    """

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
        self.probe = OverturnProbe.of(sim)
        self.data = self.probe.data
        self.feet = self.probe.feet
        self.com = self.probe.com
        self.weight = float(pin.computeTotalMass(sim.model)) * float(sim.physics.gravity)
        self.reset(settle_speed, settle_time, deadline, certify)

    def reset(
        self, settle_speed: float, settle_time: float, deadline: float | None, certify: bool
    ) -> None:
        """Ready for a new run (the simulation's model, data and frames are kept)."""
        self.certify = certify
        self.certified_at: float | None = None
        self.margin_j: float | None = None
        self.calm = Settling(settle_speed, settle_time)
        #: Samples between two questions: every one while a settling rule runs, else the
        #: certificate's period.
        self.every = 1 if settle_speed > 0.0 else CERTIFICATE_EVERY
        self.deadline = deadline
        self.reason = "duration"
        self.d_min = math.inf
        self.overturn_time: float | None = None
        self.checks = 0
        self.check_time_s = 0.0

    def distance(self, q: NDArray[np.float64]) -> float:
        """The stability distance at ``q`` [m] (the probe's; its com and feet are kept)."""
        return self.probe.distance(q)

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
        # The run asks every `every`-th sample (the overturn it checks itself, compiled, at
        # every sample: Simulation.run(stop_on_overturn=True)); `checks` counts the samples.
        self.checks += self.every
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise TaskTimeout(f"the simulation ran past its wall-clock budget at t = {t:.4g} s")
        if (
            self.certify
            and self.checks % CERTIFICATE_EVERY == 0
            and self.certified(t, q, v, self.distance(q))
        ):
            self.reason = "certified"
            return True
        if self.calm.settled(t, v):
            self.reason = "settled"
            return True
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


@functools.lru_cache(maxsize=SIMULATIONS_KEPT)
def _spec_vehicle(gear: GearName, params: VehicleParams | None) -> Vehicle:
    """A paper-style vehicle with a gear, built once per process (its simulations are kept)."""
    if params is None:
        return Vehicle.paper(gear=gear)
    return Vehicle.paper(gear=gear, params=params)


@functools.lru_cache(maxsize=1)
def _paper_physics() -> Physics:
    return Physics.paper()


def classify(
    spec: LandingSpec,
    slope_deg: float,
    vy: float,
    *,
    timeout: float | None = None,
    profile: dict[str, float] | None = None,
) -> tuple[str, dict[str, Any]]:
    """Land ``spec`` at (slope, vy) from touchdown and classify it (see the module docstring).

    The one landing classifier of uavland: the sweep's tasks, the calibration and the
    sensitivity study call it.

    Args:
        spec: The landing.
        slope_deg: Slope angle [deg], rising towards +y.
        vy: Horizontal speed along +y [m/s] (the paper's V_Y).
        timeout: Wall-clock budget of the run [s] (None: unlimited).
        profile: If given, where the wall time went is added to it [s], by piece
            (``set_up``; ``stepping``: the steps;
            ``logging``: the run's loop around them; ``stop_checks``; ``trajectory``: the
            run's preparation and its Trajectory; ``result``): kept out of the metrics, which
            are the same on every executor.

    Returns:
        The outcome (one of :data:`OUTCOMES`) and a dictionary of metrics (plain values):
        ``excluded``, ``overturned``, ``overturn_time_s``, ``stop_reason``,
        ``min_stability_distance_m``, ``certified_at_s``, ``certificate_margin_j``,
        ``simulated_time_s``, ``steps``, the peak normal forces, the final roll and the
        airborne phase at the start, if any (or ``message`` for a landing that failed).
    """
    return _land(
        spec.built_vehicle,
        spec.built_physics,
        slope_deg,
        vy,
        vz=spec.vz,
        dt=spec.dt,
        duration=spec.duration,
        settle_speed=spec.settle_speed,
        settle_time=spec.settle_time,
        certify=spec.certify,
        timeout=timeout,
        profile=profile,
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
    certify: bool = True,
    profile: dict[str, float] | None = None,
) -> tuple[str, dict[str, Any]]:
    """:func:`classify` with the landing as keywords, and any vehicle (even a custom URDF).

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
        certify: Also stop as stable as soon as the energy certificate holds.
        profile: Where the wall time went (see :func:`classify`).

    Returns:
        The outcome (one of :data:`OUTCOMES`) and a dictionary of metrics (plain values).
    """
    checked = check_gear(gear)
    return _land(
        (lambda: vehicle) if vehicle is not None else (lambda: _spec_vehicle(checked, None)),
        (lambda: physics) if physics is not None else _paper_physics,
        slope_deg,
        vy,
        vz=vz,
        dt=dt,
        duration=duration,
        settle_speed=settle_speed,
        settle_time=settle_time,
        certify=certify,
        timeout=timeout,
        profile=profile,
    )


def _land(
    build_vehicle: Any,
    build_physics: Any,
    slope_deg: float,
    vy: float,
    *,
    vz: float,
    dt: float,
    duration: float,
    settle_speed: float,
    settle_time: float,
    certify: bool,
    timeout: float | None,
    profile: dict[str, float] | None,
) -> tuple[str, dict[str, Any]]:
    """The classifier; the vehicle and physics are built inside (a failure is an outcome)."""
    start = time.perf_counter()
    deadline = None if timeout is None else start + timeout
    metrics: dict[str, Any] = {"excluded": is_excluded(slope_deg, vy, vz)}
    try:
        sim, watch, state = _landing_setup(build_vehicle(), build_physics(), slope_deg, vz, vy, dt)
        watch.reset(settle_speed, settle_time, deadline, certify)
        set_up = time.perf_counter()
        traj = sim.run(
            state,
            duration,
            log_rate=CHECK_RATE_HZ,
            stop=watch,
            stop_on_overturn=True,
            stop_every=watch.every,
        )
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
    # The overturn check ran at every logged sample, the last one too.
    watch.d_min = float(traj.meta["min_stability_distance_m"])
    if traj.meta["stop_reason"] == "overturned":
        watch.reason = OVERTURNED
        watch.overturn_time = traj.meta["overturn_time_s"]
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


__all__ = [
    "BEYOND_LIMIT",
    "CERTIFICATE_EVERY",
    "CERTIFICATE_MARGIN",
    "CHECK_RATE_HZ",
    "DIVERGED",
    "DURATION_S",
    "ERROR",
    "FAILED",
    "GEARS",
    "OUTCOMES",
    "OVERTURNED",
    "SCAN_MPS",
    "SETTLE_SPEED",
    "SETTLE_TIME_S",
    "STABLE",
    "TIMEOUT",
    "GearName",
    "LandingSpec",
    "OverturnProbe",
    "check_gear",
    "check_landing_settings",
    "classify",
    "exclusion_edge",
    "is_excluded",
    "simulate_landing",
    "terrain_for",
    "tipping_barrier",
    "touchdown_state",
    "upslope_trend_vy",
    "vehicle_params",
]
