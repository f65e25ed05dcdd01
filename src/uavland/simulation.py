"""Simulation: a vehicle on a terrain under the physics, advanced by semi-implicit Euler.

One step (the design's choice, on the Lie group of the configuration)::

    tau = contact + absorber + servo forces at (q, v)     (compiled kernel, J^T f by a tree pass)
    a   = ABA(q, v, tau)                                  (Pinocchio, gravity included)
    v  += dt a ;  q = q (+) dt v                          (pin.integrate's SE(3) exponential)

The stiff linear dampers are integrated implicitly so that large steps stay clean:

* the servos' derivative gain Kd enters the joint armature as dt Kd, so ABA solves
  (M + dt Kd) a = tau - C - Kd v: exactly backward Euler of the damping torque;
* the footpads' contacts (Hertz normal force, elasto-plastic Stribeck friction) are integrated
  on sub-steps of each step (:mod:`uavland.contact_step`) with the footpads' Delassus matrix
  J M^-1 J^T, which the step computes from its own articulated-body factorization
  (:func:`uavland.aba.delassus`) whenever a joint or the base turned by more than
  ``DELASSUS_ANGLE_TOLERANCE_RAD`` since the last time, near contact; the reference path
  computes the same matrix at the same steps from ``pin.computeMinverse``.

Guards: NaN/Inf or a runaway velocity raise :class:`~uavland.errors.SimulationDiverged` with the
time, the step and the offending coordinate (in the message and as fields), on both dynamics
paths alike; an initial state with a non-finite entry or a quaternion not of unit norm is bad
input, a :class:`~uavland.errors.ParameterError`; a footpad deeper than its radius raises
:class:`~uavland.errors.ContactError` (tunnelling); a footpad inside the terrain at the start
raises :class:`~uavland.errors.InitialPenetrationError`; a step beyond the estimated stable step
warns with :class:`~uavland.errors.StableStepWarning`.
"""

from __future__ import annotations

import json
import math
import numbers
import os
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from uavland import _jitcache, contact_step, kernel
from uavland.aba import advance as compiled_advance
from uavland.aba import advance_logged as compiled_advance_logged
from uavland.aba import compute as compiled_compute
from uavland.aba import (
    delassus_computed,
    delassus_due,
    delassus_forget,
    delassus_size,
    spatial_accelerations,
)
from uavland.constants import DEFAULT_DT, STANDARD_GRAVITY
from uavland.errors import (
    ContactError,
    InitialPenetrationError,
    ModelError,
    ParameterError,
    SimulationDiverged,
    StableStepWarning,
)
from uavland.layout import (
    ABSORBER_OUT_WIDTH,
    CLOCK_WIDTH,
    CONTACT_OUT_WIDTH,
    ENERGY_WIDTH,
    FRICTION_STATE_WIDTH,
    HEADER_SIZE,
    N_CONTACT_PARAMS,
    N_PARAMS,
    PEAK_WIDTH,
    TOUCH_WIDTH,
    ContactOut,
    ContactParam,
    Energy,
    EngineArrays,
    Header,
    Param,
)
from uavland.physics import Physics
from uavland.stability import is_overturned
from uavland.state import State
from uavland.terrain import (
    Compound,
    Flat,
    Heightfield,
    SamplingReport,
    Slope,
    Step,
    Terrain,
    TerrainSampling,
    TerrainSamplingWarning,
    sample_terrain,
)
from uavland.trajectory import Trajectory
from uavland.vehicle.model import Vehicle

#: A footpad may start this far inside the terrain [m] (round-off of a placement on the surface).
INITIAL_PENETRATION_TOLERANCE_M = 1e-7
#: The footpads' Delassus matrix is recomputed while a footpad is within this of the terrain
#: [m] (the step before's depth): farther than a footpad travels in two steps of the default
#: dt below 500 m/s; the first step of a run computes one wherever the vehicle is.
CONTACT_PROXIMITY_M = 0.1
#: The servos' damping is integrated by the theta-method with this theta: the derivative gain
#: enters the joint armature as theta dt Kd, so ABA solves (M + theta dt Kd) a = tau - Kd v,
#: the damping torque at v + theta dt a. 1/2 is the implicit midpoint rule (second order,
#: A-stable); 1 was backward Euler (first order).
SERVO_IMPLICIT = 0.5
#: Safety factor on the explicit stability limit 2 / omega for the stable-step estimate.
STABLE_STEP_SAFETY = 0.5

StopCondition = Callable[[float, NDArray[np.float64], NDArray[np.float64]], bool]


@dataclass(frozen=True, slots=True)
class ServoCommand:
    """What a controller returns: new servo targets, feedforward torques, or both.

    Either field is a mapping by joint name (``{"FL_KFE": 0.8}``: the joints named change,
    the others keep their current values) or an array over all servos in the order of
    ``Simulation.servo_joint_names``.

    Attributes:
        targets: Joint targets [rad or m], or None to keep the current ones.
        torques: Feedforward torques [N m] added to each servo's PD torque before its torque
            limit, or None to keep the current ones (zero at the start of a run).
    """

    targets: Mapping[str, float] | ArrayLike | None = None
    torques: Mapping[str, float] | ArrayLike | None = None


#: A landing controller: ``f(t, q, v)`` at the control rate, returning a :class:`ServoCommand`,
#: an array (new targets), or None (no change).
Controller = Callable[
    [float, NDArray[np.float64], NDArray[np.float64]], "ServoCommand | ArrayLike | None"
]


def _joint_code(joint: pin.JointModel) -> tuple[int, NDArray[np.float64]]:
    name = joint.shortname()
    axes = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
    if name == "JointModelFreeFlyer":
        return kernel.J_FREEFLYER, np.zeros(3)
    if name.startswith("JointModelR") and name[-1] in axes and len(name) == len("JointModelRX"):
        return kernel.J_REVOLUTE, np.array(axes[name[-1]])
    if name == "JointModelRevoluteUnaligned":
        return kernel.J_REVOLUTE, np.array(joint.extract().axis, dtype=float)
    if name.startswith("JointModelP") and name[-1] in axes and len(name) == len("JointModelPX"):
        return kernel.J_PRISMATIC, np.array(axes[name[-1]])
    if name == "JointModelPrismaticUnaligned":
        return kernel.J_PRISMATIC, np.array(joint.extract().axis, dtype=float)
    raise ModelError(
        f"joint type {name} is not supported by the step kernel (free flyer, revolute and "
        "prismatic joints are)"
    )


#: Samples a terrain without a compiled form into the kernel's heightfield, with a report.
TerrainSampler = Callable[[Terrain], tuple[Heightfield, SamplingReport]]


def pack_terrain(
    terrain: Terrain, sample: TerrainSampler | None = None
) -> tuple[NDArray[np.float64], Heightfield | None, SamplingReport | None]:
    """Primitive rows (n, 8) of a terrain for the kernel, its heightfield, the sampling report.

    Flat, Step and Slope parts (of a Compound too) become exact primitives. A single
    Heightfield is the kernel's heightfield as it is. Every other part (a user's Terrain
    subclass) and a second heightfield have no compiled form: their sum is sampled into one
    heightfield by ``sample`` (the report says how well), or refused when ``sample`` is None.
    """
    rows: list[list[float]] = []
    rest: list[Terrain] = []

    def visit(t: Terrain) -> None:
        if isinstance(t, Flat):
            rows.append([kernel.T_FLAT, t.base_height])
        elif isinstance(t, Step):
            ux, uy = t.direction
            rows.append([kernel.T_STEP, ux, uy, t.edge, t.step_height, t.base_height])
        elif isinstance(t, Slope):
            ux, uy = t.direction
            rows.append(
                [
                    kernel.T_SLOPE,
                    ux,
                    uy,
                    t.origin[0],
                    t.origin[1],
                    math.tan(math.radians(t.angle_deg)),
                    t.base_height,
                ]
            )
        elif isinstance(t, Compound):
            for part in t.terrains:
                visit(part)
        else:
            rest.append(t)

    visit(terrain)
    field: Heightfield | None = None
    report: SamplingReport | None = None
    if len(rest) == 1 and isinstance(rest[0], Heightfield):
        field = rest[0]
    elif rest:
        if sample is None:
            names = ", ".join(sorted({type(t).__name__ for t in rest}))
            raise ParameterError(
                "terrain",
                f"{names} has no compiled form (supported: Flat, Step, Slope, Compound, one "
                "Heightfield) and no sampler was given",
            )
        field, report = sample(rest[0] if len(rest) == 1 else Compound(*rest))
    if field is not None:
        rows.append([kernel.T_HEIGHTFIELD])
    out = np.zeros((len(rows), kernel.PRIM_WIDTH))
    for i, row in enumerate(rows):
        out[i, : len(row)] = row
    return out, field, report


#: The Delassus matrix depends on the joint angles and the base's orientation only (not on
#: its position): a step recomputes it (:func:`uavland.aba.delassus`, from the step's own
#: articulated-body factorization) once one of them turned by more than this [rad] since its
#: last computation, a relative change of the matrix of the same order. Moving, a step
#: recomputes it; at rest, never.
DELASSUS_ANGLE_TOLERANCE_RAD = 1e-5
#: The forward-dynamics paths of :meth:`Simulation.run` (see :class:`Simulation`).
DYNAMICS = ("compiled", "pinocchio")


#: A rate is exact when 1 / (rate dt) is within this of a whole number (relative) [-].
RATE_TOLERANCE = 1e-9
#: The default logging and control rate, or the nearest exact rate below it [Hz].
DEFAULT_RATE_HZ = 1000.0


#: Round-off allowed on a settling time [s]: t is a sum of steps, so a calm spell of exactly
#: ``settle_time`` may measure a few ulps short.
SETTLE_ROUNDOFF_S = 1e-12


class Settling:
    """The one settling rule: every generalized velocity below ``speed`` for ``duration``.

    :meth:`Simulation.run`'s ``settle`` stop and the landing classifier's
    (:class:`uavland.landing.LandingSpec`'s ``settle_speed``) both ask it.

    Args:
        speed: The threshold [m/s or rad/s]; 0 never settles.
        duration: How long every velocity must stay below it [s].
    """

    __slots__ = ("calm_since", "duration", "speed")

    def __init__(self, speed: float, duration: float) -> None:
        self.speed = float(speed)
        self.duration = float(duration)
        self.calm_since: float | None = None

    def reset(self) -> None:
        """Forget the calm spell (a new run)."""
        self.calm_since = None

    def settled(self, t: float, v: NDArray[np.float64]) -> bool:
        """Whether the vehicle has settled at time t [s] with velocity v (called in order)."""
        if self.speed > 0.0 and float(np.max(np.abs(v))) < self.speed:
            if self.calm_since is None:
                self.calm_since = t
            return t - self.calm_since >= self.duration - SETTLE_ROUNDOFF_S
        self.calm_since = None
        return False


def steps_per_period(name: str, rate: float | None, dt: float) -> int:
    """Steps between two samples of a rate that the step ``dt`` must divide exactly.

    ``None`` takes 1 kHz, or the nearest exact rate below it (every ceil(1 / (1000 dt)) steps).

    Raises:
        ParameterError: A rate that is not positive and finite, or whose period is not a
            whole number of steps; the message names the nearest rates the step can honour.
    """
    if rate is None:
        return max(1, math.ceil(1.0 / (DEFAULT_RATE_HZ * dt) - RATE_TOLERANCE))
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not math.isfinite(rate):
        raise ParameterError(name, f"must be > 0 [Hz], got {rate!r}")
    if rate <= 0.0:
        raise ParameterError(name, f"must be > 0 [Hz], got {rate!r}")
    period = 1.0 / (rate * dt)
    n = max(1, int(round(period)))
    if abs(period - n) > RATE_TOLERANCE * max(period, 1.0):
        lo, hi = max(1, math.floor(period)), math.ceil(period)
        options = sorted({1.0 / (hi * dt), 1.0 / (lo * dt)})
        raise ParameterError(
            name,
            f"{rate:g} Hz is not a whole number of steps of dt = {dt:g} s ({period:.6g} steps); "
            f"the nearest exact rates are {' and '.join(f'{r:.6g} Hz' for r in options)}",
        )
    return n


class _Packer:
    """Builds the kernel's flat integer / real / work arrays and records the offsets."""

    def __init__(self) -> None:
        self.header = np.zeros(HEADER_SIZE, dtype=np.int64)
        self.int_parts: list[NDArray[np.int64]] = []
        self.real_parts: list[NDArray[np.float64]] = []
        self.n_int = HEADER_SIZE
        self.n_real = 0
        self.n_work = 0

    def ints(self, slot: int, values: ArrayLike) -> None:
        arr = np.asarray(values, dtype=np.int64).ravel()
        self.header[slot] = self.n_int
        self.int_parts.append(arr)
        self.n_int += arr.size

    def reals(self, slot: int, values: ArrayLike) -> None:
        arr = np.asarray(values, dtype=np.float64).ravel()
        self.header[slot] = self.n_real
        self.real_parts.append(arr)
        self.n_real += arr.size

    def work(self, slot: int, size: int) -> None:
        self.header[slot] = self.n_work
        self.n_work += size

    def build(self) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
        ints = np.concatenate([self.header, *self.int_parts]) if self.int_parts else self.header
        reals = np.concatenate(self.real_parts) if self.real_parts else np.zeros(0)
        return ints, reals, np.zeros(max(self.n_work, 1))


#: An initial base quaternion is taken (and normalised) while |q|^2 is within this of 1 [-]:
#: a unit quaternion whose components were rounded to four decimals is off by up to about
#: 4e-4; an all-zero or a doubled quaternion is no orientation and is refused.
INPUT_QUATERNION_NORM2_TOLERANCE = 1e-3


#: A run is refused when its log would take more than this share of the machine's memory:
#: the rest is for the interpreter, Pinocchio and the other processes of a sweep.
LOG_MEMORY_SHARE = 0.5
#: A run is refused beyond this many steps: about a day at this engine's 7 us a step, so a
#: duration typed in the wrong unit (or 1e9 s) is an error at once, not a day-long wait.
MAX_STEPS = 10_000_000_000


def machine_memory_bytes() -> int:
    """This machine's physical memory [bytes] (Linux ``sysconf``; 16 GiB where unknown)."""
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX
        return 16 * 2**30


def log_sample_bytes(nq: int, nv: int, n_contacts: int, n_absorbers: int, n_servos: int) -> int:
    """Bytes of one logged sample of a run (the arrays :meth:`Simulation.run` allocates)."""
    per_contact = CONTACT_OUT_WIDTH + 3 + FRICTION_STATE_WIDTH
    floats = (
        1 + nq + nv + n_contacts * per_contact + n_absorbers * ABSORBER_OUT_WIDTH + ENERGY_WIDTH
    )
    return 8 * (floats + 2 * n_servos)


def check_run_size(duration: float, dt: float, log_period: float, sample_bytes: int) -> None:
    """Refuse a run whose step count or log is absurd, before anything is allocated.

    Args:
        duration: Simulated time [s].
        dt: Time step [s].
        log_period: Time between logged samples [s].
        sample_bytes: Bytes of one logged sample (:func:`log_sample_bytes`).

    Raises:
        ParameterError: More than :data:`MAX_STEPS` steps, or a log larger than
            :data:`LOG_MEMORY_SHARE` of this machine's memory; the message gives the figure.
    """
    steps = duration / dt
    if steps > MAX_STEPS:
        raise ParameterError(
            "duration",
            f"{duration:g} s at dt = {dt:g} s is {steps:.3g} steps, more than the {MAX_STEPS:.0e} "
            "allowed (about a day of computing); shorten the run",
        )
    need = (duration / log_period + 2) * sample_bytes
    have = LOG_MEMORY_SHARE * machine_memory_bytes()
    if need > have:
        raise ParameterError(
            "duration",
            f"{duration:g} s logged every {log_period:g} s needs {_bytes(need)} of memory, more "
            f"than {LOG_MEMORY_SHARE:.0%} of this machine's {_bytes(machine_memory_bytes())}; "
            "shorten the run or lower the log rate",
        )


def _bytes(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if n < 1024.0 or unit == "TiB":
            return f"{n:.3g} {unit}"
        n /= 1024.0
    return f"{n:.3g} TiB"  # pragma: no cover - the loop returns


class Simulation:
    """A vehicle on a terrain under given physics, with a fixed time step.

    Args:
        vehicle: The vehicle.
        terrain: The terrain.
        physics: Physical parameters; default :meth:`Physics.paper`.
        dt: Time step [s].
        targets: Servo targets: a vector over the vehicle's joints (``nq - 7`` values,
            e.g. ``Adaptation.motor_targets(vehicle)``) or a mapping of some joints' values by
            name [rad or m] (the others at the nominal pose); default the nominal pose.
        warn_stable_step: Warn when dt exceeds the estimated stable step.
        dynamics: ``"compiled"`` (default): the forward dynamics by uavland's compiled ABA
            (:mod:`uavland.aba`, tested against Pinocchio's), whole blocks of steps per call;
            ``"pinocchio"``: ``pin.aba`` from Python at every step, the reference path.
        terrain_sampling: How the parts of the terrain without a compiled form (a user's
            :class:`~uavland.terrain.Terrain` subclass) are sampled into the kernel's
            heightfield; default :class:`~uavland.terrain.TerrainSampling` () (1 cm over the
            footprint plus 1 m). The report is :attr:`terrain_sampling_report` and the
            trajectories' ``meta["terrain_sampling"]``.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        terrain: Terrain,
        physics: Physics | None = None,
        dt: float = DEFAULT_DT,
        targets: ArrayLike | Mapping[str, float] | None = None,
        warn_stable_step: bool = True,
        dynamics: str = "compiled",
        terrain_sampling: TerrainSampling | None = None,
    ) -> None:
        """Set up the compiled model (see the class docstring for the arguments)."""
        if dynamics not in DYNAMICS:
            raise ParameterError("dynamics", f"must be one of {DYNAMICS}, got {dynamics!r}")
        self.dynamics = dynamics
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 0.0 < dt <= 0.01):
            raise ParameterError("dt", f"must be in (0, 0.01] [s], got {dt!r}")
        self.vehicle = vehicle
        self.terrain = terrain
        self.terrain_sampling = terrain_sampling or TerrainSampling()
        self.physics = physics or Physics.paper()
        self.physics.check_fits(vehicle)
        self.dt = float(dt)
        full_targets = vehicle.nominal_configuration()
        if isinstance(targets, Mapping):
            named = vehicle.joint_positions(full_targets)
            unknown = [joint for joint in targets if joint not in named]
            if unknown:
                raise ParameterError(
                    "targets", f"unknown joint(s) {unknown} (joints: {list(named)})"
                )
            vector = full_targets[7:].copy()
            for joint, value in targets.items():
                vector[vehicle.model.joints[vehicle.model.getJointId(joint)].idx_q - 7] = value
            targets = vector
        if targets is not None:
            t = np.asarray(targets, dtype=float).ravel()
            if t.shape != (vehicle.nq - 7,):
                raise ParameterError(
                    "targets", f"must hold {vehicle.nq - 7} joint values, got {t.shape}"
                )
            bad_target = np.flatnonzero(~np.isfinite(t))
            if bad_target.size:
                i = int(bad_target[0])
                joint = next(
                    (
                        str(vehicle.model.names[j])
                        for j in range(2, vehicle.model.njoints)
                        if vehicle.model.joints[j].idx_q == 7 + i
                    ),
                    "?",
                )
                raise ParameterError(
                    "targets",
                    f"must be finite joint values [rad or m], got {float(t[i])!r} at index {i} "
                    f"({joint})",
                )
            full_targets[7:] = t
        self.targets = full_targets
        _jitcache.announce_if_cold()  # the first compiled call follows (about 20 s when cold)
        self._build_model()
        self._pack()
        self.stable_step = self.estimate_stable_step()
        if warn_stable_step and self.dt > self.stable_step:
            warnings.warn(
                f"dt = {self.dt:g} s exceeds the estimated stable step {self.stable_step:.3g} s "
                f"({self._stable_step_cause}); expect divergence or inaccuracy",
                StableStepWarning,
                stacklevel=2,
            )

    # ------------------------------------------------------------------------ setup
    def _build_model(self) -> None:
        vehicle = self.vehicle
        servo = self.physics.servo
        base = vehicle.model
        # Each servo's parameters: the vehicle's own (a URDF robot's), else Physics.servo (the
        # paper's UAV); Physics.servo.mode="locked" locks them all.
        own = {name: p or servo for name, p in vehicle.servos.items()}
        if servo.mode == "locked":
            own = {name: servo for name in own}
        locked_names = [name for name, p in own.items() if p.mode == "locked"]
        motor_names = [name for name, p in own.items() if p.mode == "servo"]
        locked_ids = [base.getJointId(n) for n in locked_names]
        motor_joint_ids = [base.getJointId(n) for n in motor_names]
        self.locked = bool(locked_ids)
        if self.locked:
            model = pin.buildReducedModel(base, locked_ids, self.targets)
        else:
            model = base.copy()
        model.gravity.linear = np.array([0.0, 0.0, -self.physics.gravity])
        # Map the full configuration's joints to this model's (by name).
        self._q_map: list[tuple[int, int, int]] = []  # (full idx_q, model idx_q, nq)
        self._v_map: list[tuple[int, int, int]] = []
        for j in range(1, model.njoints):
            name = model.names[j]
            fj = base.getJointId(name)
            self._q_map.append((base.joints[fj].idx_q, model.joints[j].idx_q, model.joints[j].nq))
            self._v_map.append((base.joints[fj].idx_v, model.joints[j].idx_v, model.joints[j].nv))
        self.servo_idx: list[tuple[int, int, float]] = []  # (model idx_q, model idx_v, target)
        tmax = servo.torque_limit
        if tmax is None:
            tmax = vehicle.params.motor_torque_limit if vehicle.params else 1e9
        #: Torque limit of the servos without their own [N m] (the paper's motors: 60).
        self.torque_limit = float(tmax)
        kp, kd, limits = [], [], []
        for jid, name in zip(motor_joint_ids, motor_names, strict=True):
            params = own[name]
            mj = model.getJointId(name)
            self.servo_idx.append(
                (
                    model.joints[mj].idx_q,
                    model.joints[mj].idx_v,
                    float(self.targets[base.joints[jid].idx_q]),
                )
            )
            kp.append(params.kp)
            kd.append(params.kd)
            limits.append(self.torque_limit if params.torque_limit is None else params.torque_limit)
            # Implicit servo damping: backward Euler of -Kd v through the armature.
            model.armature[model.joints[mj].idx_v] += SERVO_IMPLICIT * self.dt * params.kd
        #: Joints driven by a servo, in the order of every servo array (commands, logs).
        self.servo_joint_names: tuple[str, ...] = tuple(motor_names)
        self._servo_index = {name: i for i, name in enumerate(motor_names)}
        #: Each servo's gains [N m/rad], [N m s/rad] and torque limit [N m], read-only.
        self.servo_kp = np.array(kp, dtype=float)
        self.servo_kd = np.array(kd, dtype=float)
        self.servo_torque_limit = np.array(limits, dtype=float)
        for array in (self.servo_kp, self.servo_kd, self.servo_torque_limit):
            array.setflags(write=False)
        self.model = model
        self.data = model.createData()

    def _frame(self, frame_id: int) -> tuple[int, NDArray[np.float64]]:
        """(model joint id, translation in the joint frame) of a vehicle frame."""
        name = self.vehicle.model.frames[frame_id].name
        if not self.model.existFrame(name):
            raise ModelError(f"frame {name!r} lost in the reduced model")
        f = self.model.frames[self.model.getFrameId(name)]
        return int(f.parentJoint), np.array(f.placement.translation)

    def _sample_terrain(self, terrain: Terrain) -> tuple[Heightfield, SamplingReport]:
        """Sample a terrain without compiled form as :attr:`terrain_sampling` says."""
        sampling = self.terrain_sampling
        base = self.targets[:2]
        center = (
            (float(base[0]), float(base[1])) if sampling.center_xy is None else sampling.center_xy
        )
        half = sampling.half_extent_m
        if half is None:
            data = self.vehicle.model.createData()
            pin.framesForwardKinematics(self.vehicle.model, data, self.targets)
            reach = max(
                (
                    float(np.hypot(*(data.oMf[fp.frame_id].translation[:2] - base))) + fp.radius
                    for fp in self.vehicle.footpads
                ),
                default=0.0,
            )
            half = reach + sampling.travel_margin_m
        return sample_terrain(
            terrain,
            half_extent_m=half,
            center_xy=center,
            resolution_m=sampling.resolution_m,
            tolerance_m=sampling.tolerance_m,
        )

    def _note_terrain_sampling(self, trajectory: Trajectory) -> Trajectory:
        """Record the sampling report in the trajectory; warn if a footpad left the square."""
        report = self.terrain_sampling_report
        if report is None:
            return trajectory
        trajectory.meta["terrain_sampling"] = report.to_dict()
        xy = trajectory.footpad_positions[..., :2]
        (x0, x1), (y0, y1) = report.bounds
        outside = (xy[..., 0] < x0) | (xy[..., 0] > x1) | (xy[..., 1] < y0) | (xy[..., 1] > y1)
        if np.any(outside):
            sample, pad = (int(k) for k in np.argwhere(outside)[0])
            warnings.warn(
                f"footpad {self.vehicle.footpads[pad].name} left the sampled square x [{x0:g}, "
                f"{x1:g}] m, y [{y0:g}, {y1:g}] m of {report.terrain} at t = "
                f"{float(trajectory.time[sample]):.4g} s: beyond it the ground continues at the "
                "border's heights; widen TerrainSampling(half_extent_m=...)",
                TerrainSamplingWarning,
                stacklevel=3,
            )
        return trajectory

    def _pack(self) -> None:
        model = self.model
        nj = model.njoints
        parent = np.zeros(nj, dtype=np.int64)
        jtype = np.zeros(nj, dtype=np.int64)
        idxq = np.zeros(nj, dtype=np.int64)
        idxv = np.zeros(nj, dtype=np.int64)
        axis = np.zeros((nj, 3))
        prot = np.tile(np.eye(3).ravel(), (nj, 1))
        ptr = np.zeros((nj, 3))
        for j in range(1, nj):
            code, ax = _joint_code(model.joints[j])
            if code == kernel.J_FREEFLYER and j != 1:
                raise ModelError("only the root joint may be a free flyer")
            parent[j] = model.parents[j]
            jtype[j] = code
            idxq[j] = model.joints[j].idx_q
            idxv[j] = model.joints[j].idx_v
            axis[j] = ax / np.linalg.norm(ax) if code != kernel.J_FREEFLYER else 0.0
            placement = model.jointPlacements[j]
            prot[j] = placement.rotation.ravel()
            ptr[j] = placement.translation
        if jtype[1] != kernel.J_FREEFLYER:
            raise ModelError("the root joint must be a free flyer")
        points: list[tuple[int, NDArray[np.float64]]] = []
        contact_pts = []
        for fp in self.vehicle.footpads:
            contact_pts.append(len(points))
            points.append(self._frame(fp.frame_id))
        abs_up, abs_lo, rest, smax = [], [], [], []
        for ab in self.vehicle.absorbers:
            abs_up.append(len(points))
            points.append(self._frame(ab.upper_frame_id))
            abs_lo.append(len(points))
            points.append(self._frame(ab.lower_frame_id))
            rest.append(ab.rest_length)
            smax.append(ab.max_stroke)
        prims, hf, self.terrain_sampling_report = pack_terrain(self.terrain, self._sample_terrain)
        ph = self.physics
        c, f, a = ph.contact, ph.friction, ph.absorber
        cparams = np.zeros(N_CONTACT_PARAMS)
        cparams[
            [
                ContactParam.STIFFNESS,
                ContactParam.DAMPING,
                ContactParam.HUNT_CROSSLEY,
                ContactParam.LAW,
            ]
        ] = (
            c.stiffness,
            c.damping,
            c.hc_damping,
            c.law_code,
        )
        cparams[
            [
                ContactParam.MU_STATIC,
                ContactParam.MU_SLIDING,
                ContactParam.STRIBECK_SPEED,
                ContactParam.TANGENTIAL_STIFFNESS,
                ContactParam.TANGENTIAL_DAMPING,
            ]
        ] = (
            f.mu_s,
            f.mu_m,
            f.v_m,
            f.stiffness,
            f.damping,
        )
        cparams[ContactParam.SUBSTEP_RATE] = contact_step.SUBSTEP_RATE
        cparams[ContactParam.SETTLED_SUBSTEP_RATE] = contact_step.SETTLED_SUBSTEP_RATE
        cparams[ContactParam.TRANSIENT_TIME_CONSTANTS] = contact_step.TRANSIENT_TIME_CONSTANTS
        n_feet = max(1, len(self.vehicle.footpads))
        weight_share = self.vehicle.total_mass * self.physics.gravity / n_feet
        cparams[ContactParam.LIGHT_LOAD] = contact_step.LIGHT_LOAD_FRACTION * weight_share
        params = np.zeros(N_PARAMS)
        params[
            [
                Param.ABSORBER_STIFFNESS,
                Param.ABSORBER_DAMPING,
                Param.ABSORBER_PRELOAD,
                Param.STOP_STIFFNESS,
                Param.STOP_DAMPING,
            ]
        ] = (
            a.stiffness,
            a.damping,
            a.preload,
            a.stop_stiffness,
            a.stop_damping,
        )
        params[Param.MAX_SPEED] = ph.max_speed
        params[Param.DT] = self.dt
        params[Param.SERVO_THETA] = SERVO_IMPLICIT
        params[Param.DELASSUS_TOLERANCE] = DELASSUS_ANGLE_TOLERANCE_RAD
        params[Param.CONTACT_PROXIMITY] = CONTACT_PROXIMITY_M
        ns = len(self.servo_idx)
        nc = len(contact_pts)
        na = len(abs_up)
        npt = len(points)
        pk = _Packer()
        h = pk.header
        h[
            [
                Header.N_JOINTS,
                Header.N_POINTS,
                Header.N_CONTACTS,
                Header.N_ABSORBERS,
                Header.N_SERVOS,
                Header.N_TERRAIN_PRIMITIVES,
            ]
        ] = (nj, npt, nc, na, ns, len(prims))
        h[Header.NQ], h[Header.NV] = model.nq, model.nv
        pk.ints(Header.I_PARENT, parent)
        pk.ints(Header.I_JOINT_TYPE, jtype)
        pk.ints(Header.I_IDX_Q, idxq)
        pk.ints(Header.I_IDX_V, idxv)
        # Per joint: 0/1/2 for a revolute/prismatic axis along +x/+y/+z (3 otherwise), plus 4
        # when the placement rotation is the identity (the kernel's fast paths).
        jflags = np.zeros(nj, dtype=np.int64)
        for j in range(1, nj):
            code = 3
            for k in range(3):
                if np.array_equal(axis[j], np.eye(3)[k]):
                    code = k
            jflags[j] = code + (4 if np.array_equal(prot[j], np.eye(3).ravel()) else 0)
        pk.ints(Header.I_JOINT_FLAGS, jflags)
        pk.ints(Header.I_POINT_JOINT, [p[0] for p in points])
        pk.ints(Header.I_CONTACT_POINT, contact_pts)
        pk.ints(Header.I_ABSORBER_UPPER_POINT, abs_up)
        pk.ints(Header.I_ABSORBER_LOWER_POINT, abs_lo)
        pk.ints(Header.I_SERVO_IDX_Q, [s[0] for s in self.servo_idx])
        pk.ints(Header.I_SERVO_IDX_V, [s[1] for s in self.servo_idx])
        pk.reals(Header.R_JOINT_AXIS, axis)
        pk.reals(Header.R_JOINT_PLACEMENT_ROT, prot)
        pk.reals(Header.R_JOINT_PLACEMENT_TRANS, ptr)
        pk.reals(Header.R_POINT_LOCAL, np.array([p[1] for p in points]))
        pk.reals(Header.R_FOOTPAD_RADIUS, [fp.radius for fp in self.vehicle.footpads])
        pk.reals(Header.R_ABSORBER_REST_LENGTH, rest)
        pk.reals(Header.R_ABSORBER_MAX_STROKE, smax)
        pk.reals(Header.R_SERVO_TARGET, [s[2] for s in self.servo_idx])
        pk.reals(Header.R_SERVO_KP, self.servo_kp)
        pk.reals(Header.R_SERVO_KD, self.servo_kd)
        pk.reals(Header.R_SERVO_TORQUE_LIMIT, self.servo_torque_limit)
        pk.reals(Header.R_SERVO_FEEDFORWARD, np.zeros(ns))
        pk.reals(Header.R_TERRAIN_PRIMITIVES, prims)
        if hf is not None:
            h[Header.N_HEIGHTFIELD_X], h[Header.N_HEIGHTFIELD_Y] = hf.x.size, hf.y.size
            pk.reals(Header.R_HEIGHTFIELD_X, hf.x)
            pk.reals(Header.R_HEIGHTFIELD_Y, hf.y)
            pk.reals(Header.R_HEIGHTFIELD_Z, np.ascontiguousarray(hf.z))
        else:
            pk.reals(Header.R_HEIGHTFIELD_X, [])
            pk.reals(Header.R_HEIGHTFIELD_Y, [])
            pk.reals(Header.R_HEIGHTFIELD_Z, [])
        pk.reals(Header.R_PARAMS, params)
        pk.reals(Header.R_CONTACT_PARAMS, cparams)
        pk.reals(Header.R_CONTACT_INVERSE_MASS, np.zeros(9 * nc * nc))
        # The compiled ABA (uavland.aba): body inertias (mass, centre of mass and rotational
        # inertia about it, in the joint frame), the armature (with the servo damping's
        # implicit part) and gravity; its scratch.
        inertias = np.zeros((nj, 13))
        for j in range(1, nj):
            body = model.inertias[j]
            inertias[j, 0] = body.mass
            inertias[j, 1:4] = body.lever
            inertias[j, 4:] = np.asarray(body.inertia).ravel()
        pk.reals(Header.R_INERTIA, inertias)
        pk.reals(Header.R_ARMATURE, np.asarray(model.armature, dtype=float))
        pk.reals(Header.R_GRAVITY, np.asarray(model.gravity.linear, dtype=float))
        for slot, size in (
            (Header.W_ABA_IA, 36 * nj),
            (Header.W_ABA_PA, 6 * nj),
            (Header.W_SPATIAL_VEL, 6 * nj),
            (Header.W_SPATIAL_BIAS_ACC, 6 * nj),
            (Header.W_SPATIAL_ACC, 6 * nj),
            (Header.W_ABA_S, 6 * model.nv),
            (Header.W_ABA_U, 6 * model.nv),
            (Header.W_ABA_DINV, model.nv),
            (Header.W_ABA_UU, model.nv),
            (Header.W_ABA_DROOT, 36),
            (Header.W_SOLVE_PA, 6 * nj),
            (Header.W_SOLVE_SPATIAL_ACC, 6 * nj),
            (Header.W_SOLVE_UU, model.nv),
            (Header.W_SOLVE_ACC, model.nv),
            (Header.W_FOOT_ACC, 3 * nc),
            (Header.W_FRICTION_STATE, FRICTION_STATE_WIDTH * nc),
            (Header.W_FRICTION_NEXT, FRICTION_STATE_WIDTH * nc),
            (Header.W_CONTACT_PEAKS, PEAK_WIDTH * nc),
            (Header.W_CONTACT_TOUCH, TOUCH_WIDTH * nc),
            (Header.W_CONTACT_IMPULSE, 3 * nc),
            (Header.W_NORMAL_LAW_START, nc),
            (Header.W_CONTACT_SCRATCH, kernel.contact_scratch_size(nc)),
            (Header.W_CLOCK, CLOCK_WIDTH),
            (Header.W_POSITION_CORRECTION, model.nv),
            (Header.W_CONTACT_FORCE, 3 * nc),
            (Header.W_CORRECTION_FORCE, 3 * nc),
            (Header.W_SCRATCH, kernel.tmp_size(nj)),
            (Header.W_DELASSUS_SCRATCH, delassus_size(nc, model.nv, model.nq)),
        ):
            pk.work(slot, size)
        pk.work(Header.W_JOINT_ROT, 9 * nj)
        pk.work(Header.W_JOINT_POS, 3 * nj)
        pk.work(Header.W_JOINT_OMEGA, 3 * nj)
        pk.work(Header.W_JOINT_VEL, 3 * nj)
        pk.work(Header.W_JOINT_FORCE, 3 * nj)
        pk.work(Header.W_JOINT_MOMENT, 3 * nj)
        pk.work(Header.W_POINT_POS, 3 * npt)
        pk.work(Header.W_POINT_VEL, 3 * npt)
        pk.work(Header.W_POINT_FORCE, 3 * npt)
        pk.work(Header.W_POINT_DISSIPATIVE_FORCE, 3 * npt)
        pk.work(Header.W_CONTACT_OUT, CONTACT_OUT_WIDTH * nc)
        pk.work(Header.W_ABSORBER_OUT, ABSORBER_OUT_WIDTH * na)
        pk.work(Header.W_ENERGY, ENERGY_WIDTH)
        pk.work(Header.W_SERVO_TORQUE, ns)
        self._ints, self._reals, self._work = pk.build()
        self._contact_points = np.array(contact_pts, dtype=np.int64)
        self.n_contacts, self.n_absorbers = nc, na
        w = self._work
        hi = self._ints
        self._cout = w[
            hi[Header.W_CONTACT_OUT] : hi[Header.W_CONTACT_OUT] + CONTACT_OUT_WIDTH * nc
        ].reshape(nc, CONTACT_OUT_WIDTH)
        self._aout = w[
            hi[Header.W_ABSORBER_OUT] : hi[Header.W_ABSORBER_OUT] + ABSORBER_OUT_WIDTH * na
        ].reshape(na, ABSORBER_OUT_WIDTH)
        self._energy = w[hi[Header.W_ENERGY] : hi[Header.W_ENERGY] + ENERGY_WIDTH]
        self._ptpos = w[hi[Header.W_POINT_POS] : hi[Header.W_POINT_POS] + 3 * npt].reshape(npt, 3)
        self._ptvel = w[hi[Header.W_POINT_VEL] : hi[Header.W_POINT_VEL] + 3 * npt].reshape(npt, 3)
        self._ginv = self._reals[
            hi[Header.R_CONTACT_INVERSE_MASS] : hi[Header.R_CONTACT_INVERSE_MASS] + 9 * nc * nc
        ].reshape(3 * nc, 3 * nc)
        # The servo targets and feedforward torques a controller writes, and the torques.
        self._starget = self._reals[hi[Header.R_SERVO_TARGET] : hi[Header.R_SERVO_TARGET] + ns]
        self._sff = self._reals[
            hi[Header.R_SERVO_FEEDFORWARD] : hi[Header.R_SERVO_FEEDFORWARD] + ns
        ]
        self._stau = w[hi[Header.W_SERVO_TORQUE] : hi[Header.W_SERVO_TORQUE] + ns]
        self._default_starget = self._starget.copy()
        self._log_layout = self._log_row_layout()
        self._static_meta_json: str | None = None
        self._jac = np.zeros((nc, 3, model.nv))
        self._cstate = w[
            hi[Header.W_FRICTION_STATE] : hi[Header.W_FRICTION_STATE] + FRICTION_STATE_WIDTH * nc
        ].reshape(nc, FRICTION_STATE_WIDTH)
        self._peak = w[
            hi[Header.W_CONTACT_PEAKS] : hi[Header.W_CONTACT_PEAKS] + PEAK_WIDTH * nc
        ].reshape(nc, PEAK_WIDTH)
        self._touch = w[
            hi[Header.W_CONTACT_TOUCH] : hi[Header.W_CONTACT_TOUCH] + TOUCH_WIDTH * nc
        ].reshape(nc, TOUCH_WIDTH)

    # ------------------------------------------------------------------------ helpers
    def servo_targets(self) -> NDArray[np.float64]:
        """The servos' targets at the start of every run [rad] (order :attr:`servo_joint_names`)."""
        return np.array(self._default_starget)

    def static_meta(self) -> dict[str, Any]:
        """What every trajectory of this simulation says of its setup (a fresh copy each call).

        The vehicle, its gear, the terrain, the joints and the footpads, the targets: JSON
        values, built once (a run's trajectory took 150 us to build them from the model).
        """
        if self._static_meta_json is None:
            meta = {
                "vehicle": self.vehicle.name,
                "gear": self.vehicle.gear,
                "terrain": self.terrain.describe(),
                "terrain_spec": self.terrain.spec,
                "total_mass_kg": self.vehicle.total_mass,
                "footpads": [f.name for f in self.vehicle.footpads],
                "joint_names": list(self.model.names[2:]),
                # every joint of the logged q and v (the root's too): name, Pinocchio type, nq, nv
                "joints": [
                    [
                        str(self.model.names[j]),
                        self.model.joints[j].shortname(),
                        self.model.joints[j].nq,
                        self.model.joints[j].nv,
                    ]
                    for j in range(1, self.model.njoints)
                ],
                "footpad_legs": [int(f.leg) for f in self.vehicle.footpads],
                "absorber_legs": [int(a.leg) for a in self.vehicle.absorbers],
                "servo_joints": list(self.servo_joint_names),
                "nq": int(self.model.nq),
                "nv": int(self.model.nv),
                "locked": bool(self.locked),
                # enough to rebuild the model for a replay: the full vehicle's joint targets (the
                # locked joints' angles) and its parameters when it is the paper's
                "joint_targets": [float(x) for x in self.targets[7:]],
                "vehicle_params": (
                    None if self.vehicle.params is None else self.vehicle.params.to_dict()
                ),
            }
            self._static_meta_json = json.dumps(meta)
        result: dict[str, Any] = json.loads(self._static_meta_json)
        return result

    def _log_row_layout(self) -> tuple[tuple[NDArray[np.int64], ...], dict[str, Any]]:
        """Where a logged sample's tables live, for :func:`uavland.kernel.gather`.

        Returns the index arrays into the packed state (q, v), the work array and the reals,
        and each table's (first column, shape of one sample) in the gathered row.
        """
        hi = self._ints
        nq, nv = self.model.nq, self.model.nv
        nc, na, ns = self.n_contacts, self.n_absorbers, len(self.servo_idx)

        def run(slot: int, size: int) -> NDArray[np.int64]:
            return np.arange(hi[slot], hi[slot] + size, dtype=np.int64)

        points = hi[Header.W_POINT_POS] + 3 * self._contact_points
        from_work = [
            ("contact", run(Header.W_CONTACT_OUT, CONTACT_OUT_WIDTH * nc), (nc, CONTACT_OUT_WIDTH)),
            (
                "absorber",
                run(Header.W_ABSORBER_OUT, ABSORBER_OUT_WIDTH * na),
                (na, ABSORBER_OUT_WIDTH),
            ),
            ("energy", run(Header.W_ENERGY, ENERGY_WIDTH), (ENERGY_WIDTH,)),
            ("footpad_positions", (points[:, None] + np.arange(3)).ravel(), (nc, 3)),
            (
                "contact_state",
                run(Header.W_FRICTION_STATE, FRICTION_STATE_WIDTH * nc),
                (nc, FRICTION_STATE_WIDTH),
            ),
            ("servo_torque", run(Header.W_SERVO_TORQUE, ns), (ns,)),
        ]
        columns: dict[str, Any] = {"q": (0, (nq,)), "v": (nq, (nv,))}
        first = nq + nv
        for name, index, shape in from_work:
            columns[name] = (first, shape)
            first += index.size
        columns["servo_target"] = (first, (ns,))
        indices = (
            np.arange(nq + nv, dtype=np.int64),
            np.concatenate([index for _, index, _ in from_work]).astype(np.int64),
            run(Header.R_SERVO_TARGET, ns),
        )
        return indices, {"columns": columns, "width": first + ns}

    def to_model_q(self, q_full: ArrayLike) -> NDArray[np.float64]:
        """A configuration of the vehicle's full model as one of this simulation's model."""
        return self._to_model("q", q_full, self.vehicle.nq, self.model.nq, self._q_map)

    def to_model_v(self, v_full: ArrayLike) -> NDArray[np.float64]:
        """A velocity of the vehicle's full model as one of this simulation's model."""
        return self._to_model("v", v_full, self.vehicle.nv, self.model.nv, self._v_map)

    def _to_model(
        self,
        name: str,
        values: ArrayLike,
        n_full: int,
        n_model: int,
        index_map: list[tuple[int, int, int]],
    ) -> NDArray[np.float64]:
        array = np.asarray(values, dtype=float)
        if array.shape == (n_model,) and (not self.locked or n_model != n_full):
            return array.copy()  # already this simulation's model (a logged state, say)
        if array.shape != (n_full,):
            raise ParameterError(name, f"must have {n_full} entries, got {array.shape}")
        out = np.empty(n_model)
        for fi, mi, n in index_map:
            out[mi : mi + n] = array[fi : fi + n]
        return out

    def _coordinate_name(self, index: int) -> str:
        nq = self.model.nq
        names = ["x", "y", "z", "qx", "qy", "qz", "qw"]
        vnames = ["vx", "vy", "vz", "wx", "wy", "wz"]
        if index < nq:
            if index < 7:
                return f"q[{index}] (base {names[index]})"
            for j in range(2, self.model.njoints):
                if self.model.joints[j].idx_q == index:
                    return f"q[{index}] ({self.model.names[j]})"
            return f"q[{index}]"
        k = index - nq
        if k < 6:
            return f"v[{k}] (base {vnames[k]})"
        for j in range(2, self.model.njoints):
            if self.model.joints[j].idx_v == k:
                return f"v[{k}] ({self.model.names[j]})"
        return f"v[{k}]"

    def refresh_effective_masses(
        self, q: NDArray[np.float64], engine: EngineArrays | None = None
    ) -> None:
        """Recompute each contact's inverse effective mass J M^-1 J^T at q (kinematics done).

        Args:
            q: The configuration (this simulation's model's) whose kinematics the arrays hold.
            engine: Arrays of :meth:`engine_arrays` to refresh instead of the simulation's own.
        """
        minv = pin.computeMinverse(self.model, self.data, q)  # upper triangle filled
        if engine is None:
            ints, reals, work, ginv = self._ints, self._reals, self._work, self._ginv
        else:
            ints, reals, work = engine.arrays
            ginv = engine.contact_inverse_mass
        kernel.point_jacobians(ints, reals, work, self._contact_points, self._jac)
        kernel.contact_inverse_mass(self._jac, minv, ginv)

    def engine_arrays(self) -> EngineArrays:
        """A copy of the engine's three arrays, with named views.

        The copy is the caller's: the compiled functions may run on it (``kernel.kinematics(q,
        v, *engine.arrays)``) without touching this simulation. Between runs it holds the last
        run's final outputs (contact and absorber rows, energies, friction state).

        Returns:
            A :class:`~uavland.layout.EngineArrays` of copies of ints, reals and work.
        """
        return EngineArrays(self._ints.copy(), self._reals.copy(), self._work.copy())

    def estimate_stable_step(self, q: ArrayLike | None = None) -> float:
        """Estimated largest stable step [s] from the stiffest element.

        The absorber stops, integrated explicitly by the step, limit it to
        ``STABLE_STEP_SAFETY * 2 / omega`` with omega from their full rate against the smallest
        effective mass they drive. The contacts are integrated on sub-steps
        (:mod:`uavland.contact_step`) and limit the step only where even
        ``MAX_SUBSTEPS`` sub-steps would not resolve them: their fastest rate (the normal
        law linearised at four times the static penetration under m g / n, a typical
        impact, its damping, and the pad's tangential spring and damper) against the
        footpads' largest inverse effective mass.
        """
        qm = self.to_model_q(self.vehicle.nominal_configuration() if q is None else q)
        vm = np.zeros(self.model.nv)
        kernel.kinematics(qm, vm, self._ints, self._reals, self._work)
        self.refresh_effective_masses(qm)
        ph = self.physics
        n = max(self.n_contacts, 1)
        weight = self.vehicle.total_mass * max(ph.gravity, STANDARD_GRAVITY)
        static = (weight / (n * ph.contact.stiffness)) ** (2.0 / 3.0)
        k_contact = 1.5 * ph.contact.stiffness * math.sqrt(4.0 * static)
        c_contact = (
            ph.contact.damping
            if ph.contact.law == "kelvin-voigt"
            else ph.contact.hc_damping * ph.contact.stiffness * (4.0 * static) ** 1.5
        )
        g = max(float(np.max(np.linalg.eigvalsh(self._ginv))), 1e-12) if n else 1e-12
        fastest = max(
            math.sqrt(k_contact * g),
            c_contact * g,
            math.sqrt(ph.friction.stiffness * g),
            ph.friction.damping * g,
        )
        limits = {
            "contact (sub-steps)": contact_step.MAX_SUBSTEPS * contact_step.SUBSTEP_RATE / fastest
        }
        if self.n_absorbers:
            hi = self._ints
            pts = np.arange(2 * self.n_absorbers, dtype=np.int64) + self.n_contacts
            jac = np.zeros((pts.size, 3, self.model.nv))
            kernel.point_jacobians(hi, self._reals, self._work, pts, jac)
            minv = pin.computeMinverse(self.model, self.data, qm)
            minv = np.triu(minv) + np.triu(minv, 1).T
            g_abs = 0.0
            for k in range(self.n_absorbers):
                d = self._ptpos[pts[2 * k + 1]] - self._ptpos[pts[2 * k]]
                u = d / np.linalg.norm(d)
                jrel = u @ (jac[2 * k + 1] - jac[2 * k])
                g_abs = max(g_abs, float(jrel @ minv @ jrel))
            k_stop = ph.absorber.stop_stiffness + ph.absorber.stiffness
            limits["absorber end stop"] = 2.0 / math.sqrt(k_stop * g_abs)
        cause = min(limits, key=lambda k: limits[k])
        self._stable_step_cause = cause
        self._clear_effective_masses()
        return STABLE_STEP_SAFETY * limits[cause]

    def _clear_effective_masses(self) -> None:
        self._ginv[:] = 0.0
        delassus_forget(self._ints, self._work)

    def stored_energy(self, q: NDArray[np.float64]) -> float:
        """Energy stored in the springs now, during or after :meth:`run` [J].

        The contacts' elastic energy (normal and tangential) and the absorbers' (with their
        stops), as the engine holds them after its last step, plus what the servos hold as
        springs about their current targets: a PD servo whose torque saturates at
        ``torque_limit`` stores ``V(e) = integral of min(kp s, tau_max) ds``, that is
        ``kp e^2 / 2`` up to ``|e| = tau_max / kp`` and ``tau_max |e| - tau_max^2 / (2 kp)``
        beyond (with the damping inside the saturation, ``tau e'`` minus ``dV/dt`` is never
        negative: the servo is passive about fixed targets).

        Args:
            q: The configuration of this simulation's model (the one the engine is at).
        """
        elastic = float(
            self._energy[Energy.CONTACT_ELASTIC] + self._energy[Energy.ABSORBER_ELASTIC]
        )
        if not self.servo_idx:
            return elastic
        kp = self.servo_kp
        tau = self.servo_torque_limit
        e_sat = tau / kp
        idx = [s[0] for s in self.servo_idx]
        e = np.abs(np.asarray(q)[idx] - self._starget)
        spring = np.where(e <= e_sat, 0.5 * kp * e * e, tau * e - 0.5 * tau * e_sat)
        return elastic + float(np.sum(spring))

    def footpad_modes(self) -> NDArray[np.float64]:
        """Each footpad's friction mode now (-1 no contact, 0 sticking, 1 sliding), a copy."""
        return np.array(self._cstate[:, 0])

    def contact_depths(self, q: ArrayLike) -> NDArray[np.float64]:
        """Penetration depth of each footpad at configuration q [m] (negative: clearance)."""
        qm = self.to_model_q(q)
        kernel.kinematics(qm, np.zeros(self.model.nv), self._ints, self._reals, self._work)
        centres = self._ptpos[self._contact_points]
        radius = np.array([f.radius for f in self.vehicle.footpads])
        depth, _ = self.terrain.sphere_contact(centres[:, 0], centres[:, 1], centres[:, 2], radius)
        return np.asarray(depth)

    # ------------------------------------------------------------------------ running
    def run(
        self,
        state: State | tuple[ArrayLike, ArrayLike],
        duration: float,
        *,
        log_rate: float | None = None,
        stop: StopCondition | Sequence[StopCondition] | None = None,
        settle: bool = False,
        settle_speed: float = 1e-3,
        settle_time: float = 0.1,
        controller: Controller | None = None,
        control_rate: float | None = None,
        stop_on_overturn: bool = False,
        stop_every: int = 1,
    ) -> Trajectory:
        """Run from a state for a duration; return the logged trajectory.

        Args:
            state: Initial :class:`State` (for instance ``Trajectory.state(-1)`` of an earlier
                run, which carries the footpads' friction state and may start in contact), or
                a pair (q, v) of the vehicle's full model (footpads at most
                ``INITIAL_PENETRATION_TOLERANCE_M`` inside the terrain).
            duration: Simulated time [s] (rounded to a whole number of steps).
            log_rate: Logging rate [Hz]: a sample every n steps, so 1 / (log_rate dt) must be a
                whole number (within 1e-9), else the run refuses it and names the nearest
                rates it can honour. Default: 1 kHz, or the nearest exact rate below it. The
                final state is always logged.
            stop: Callable(s) ``f(t, q, v) -> bool`` checked at each logged sample; the run
                stops at the first True (the trajectory says which).
            settle: Stop once the vehicle has settled: every velocity below ``settle_speed``
                [m/s, rad/s] for ``settle_time`` [s].
            settle_speed: Settling threshold [m/s or rad/s].
            settle_time: How long the vehicle must stay below it [s].
            controller: A landing controller ``f(t, q, v)``, called at ``control_rate`` from
                the first step with read-only copies of the state (the vehicle's full model),
                returning a :class:`ServoCommand`, an array of new servo targets [rad] (order:
                :attr:`servo_joint_names`), or None for no change. A command holds until the
                next call (zero-order hold) and acts from the step after the call: one step
                of latency, as a real controller's. Every run starts from the simulation's
                targets and zero feedforward torques; a controller with a ``reset(sim)``
                method gets this simulation at the start of every run.
            control_rate: Calls per second [Hz], exact as ``log_rate`` (default 1 kHz or the
                nearest exact rate below it).
            stop_on_overturn: Stop at the first logged sample whose stability distance (paper
                eq. 5, :func:`uavland.stability.is_overturned`) is negative, checked compiled
                at every sample from the placements the step computed (about 0.3 us a sample;
                a stop condition of Python costs several). The trajectory's meta then holds
                ``min_stability_distance_m`` (over the logged samples) and
                ``overturn_time_s`` (None if it did not overturn); the stop reason is
                ``"overturned"``. Needs three footpads or more.
            stop_every: Ask ``stop`` at every n-th logged sample only (the n-th first), for a
                stop whose question is slower than the step (1: every sample).

        Raises:
            InitialPenetrationError: A footpad starts inside the terrain.
            SimulationDiverged: NaN/Inf or a runaway velocity, with the time, the step and the
                coordinate in its message and its fields (``time``, ``step``, ``coordinate``,
                ``value``).
            ContactError: A footpad tunnelled deeper than its radius.
            ParameterError: Bad arguments; an initial state that is no state (a non-finite
                time, q, v or contact state, a quaternion not of unit norm: refused before the
                first step); or a controller's command that does not fit the servos (wrong
                length, non-finite values; any command with no servos).
        """
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
            raise ParameterError("duration", f"must be > 0 [s], got {duration!r}")
        if controller is not None and not callable(controller):
            raise ParameterError("controller", f"must be callable f(t, q, v), got {controller!r}")
        dt = self.dt
        log_every = steps_per_period("log_rate", log_rate, dt)
        control_every = steps_per_period("control_rate", control_rate, dt)
        n_steps = max(1, int(round(duration / dt)))
        contact_state: NDArray[np.float64] | None = None
        if isinstance(state, State):
            t0, q_in, v_in = state.t, np.asarray(state.q), np.asarray(state.v)
            if state.contact is not None:
                contact_state = np.asarray(state.contact, dtype=float)
                if contact_state.shape != (self.n_contacts, FRICTION_STATE_WIDTH):
                    raise ParameterError(
                        "state.contact",
                        f"must have shape ({self.n_contacts}, {FRICTION_STATE_WIDTH}) (one "
                        f"friction state per footpad), got {contact_state.shape}",
                    )
        else:
            t0, q_in, v_in = 0.0, np.asarray(state[0]), np.asarray(state[1])
        q = self.to_model_q(q_in)
        v = np.zeros(self.model.nv) if np.size(v_in) == 0 else self.to_model_v(v_in)
        q = self._check_initial_state(t0, q, v, contact_state)
        depth = self.contact_depths(q)
        worst = int(np.argmax(depth)) if depth.size else 0
        radius = np.array([f.radius for f in self.vehicle.footpads])
        if depth.size and contact_state is not None and depth[worst] >= radius[worst]:
            raise InitialPenetrationError(
                f"footpad {self.vehicle.footpads[worst].name} starts {depth[worst]:.6g} m inside "
                f"the terrain, deeper than its radius {radius[worst]:g} m"
            )
        if depth.size and contact_state is None and depth[worst] > INITIAL_PENETRATION_TOLERANCE_M:
            raise InitialPenetrationError(
                f"footpad {self.vehicle.footpads[worst].name} starts {depth[worst]:.6g} m inside "
                f"the terrain (tolerance {INITIAL_PENETRATION_TOLERANCE_M:g} m); lift the "
                "vehicle, or continue from a State of an earlier run (Trajectory.state), which "
                "carries the footpads' contact"
            )
        nc, na = self.n_contacts, self.n_absorbers
        ns = len(self.servo_idx)
        check_run_size(
            duration,
            dt,
            log_every * dt,
            log_sample_bytes(self.model.nq, self.model.nv, nc, na, ns),
        )
        n_log = n_steps // log_every + 2
        log_t = np.empty(n_log)
        (from_packed, from_work, from_reals), row_layout = self._log_layout
        log_rows = np.empty((n_log, row_layout["width"]))
        log_d = np.empty(n_log)  # the stability distances of the samples logged compiled
        if controller is not None and ns == 0:
            raise ParameterError(
                "controller",
                "this simulation has no servos to command (locked motors, or a vehicle without "
                "legs)",
            )
        if isinstance(stop_every, bool) or not isinstance(stop_every, numbers.Integral):
            raise ParameterError("stop_every", f"must be an integer >= 1, got {stop_every!r}")
        if stop_every < 1:
            raise ParameterError("stop_every", f"must be an integer >= 1, got {stop_every!r}")
        if stop_on_overturn and nc < 3:
            raise ParameterError(
                "stop_on_overturn", f"needs a support polygon, three footpads or more, got {nc}"
            )
        reset = getattr(controller, "reset", None)
        if callable(reset):
            reset(self)
        self._starget[:] = self._default_starget  # every run starts from the same command
        self._sff[:] = 0.0
        stops: list[StopCondition] = (
            [] if stop is None else ([stop] if callable(stop) else list(stop))
        )
        ints, reals, work = self._ints, self._reals, self._work
        # q, v and tau live back to back in one buffer: Pinocchio takes the views, the kernel
        # takes the buffer (one argument instead of three).
        nq_, nv_ = self.model.nq, self.model.nv
        packed = np.zeros(nq_ + 2 * nv_)
        packed[:nq_] = q
        packed[nq_ : nq_ + nv_] = v
        q = packed[:nq_]
        v = packed[nq_ : nq_ + nv_]
        a = np.zeros(nv_)
        self._work[:] = 0.0  # no forces, energies or velocities carried over from a past run
        self._cstate[:] = contact_step.MODE_NONE if contact_state is None else contact_state
        self._peak[:] = 0.0
        self._touch[:] = -1.0
        self._clear_effective_masses()
        compiled = self.dynamics == "compiled"
        cout = self._cout
        energy = self._energy
        # The first computation at the start (its Delassus matrix in place before its first
        # contact force: a touchdown start needs it).
        status = self._compute(packed, a, False)
        min_radius = float(np.min(radius)) if radius.size else math.inf
        stepping = 0.0  # time in the steps [s]
        n_logged = 0
        reason = "duration"
        calm = Settling(settle_speed, settle_time) if settle else None
        d_min = math.inf
        overturn_time: float | None = None
        # the loop's constants as plain ints and floats (an IntEnum index costs 0.1 us)
        max_depth, status_slot = int(Energy.MAX_DEPTH), int(Energy.STATUS)
        wall = time.perf_counter()
        k = 0
        next_log = 0
        next_control = 0 if controller is not None else n_steps + 1
        while True:
            if status:
                self._diverged(status, t0 + k * dt, k, packed)
            if k == next_log:
                t = t0 + k * dt
                log_t[n_logged] = t
                distance = kernel.log_sample(
                    packed,
                    ints,
                    reals,
                    work,
                    from_packed,
                    from_work,
                    from_reals,
                    log_rows[n_logged],
                    stop_on_overturn,
                )
                n_logged += 1
                next_log = min(k + log_every, n_steps)
                # the kernel's largest depth first: one float, the footpads only past the least
                # radius
                if energy[max_depth] > min_radius and np.any(cout[:, ContactOut.DEPTH] > radius):
                    raise self._tunnel_error(cout, radius, t, k)
                if stop_on_overturn:
                    d_min = min(d_min, distance)
                    if is_overturned(distance):
                        overturn_time = t
                        reason = "overturned"
                        break
                if k == n_steps:
                    break
                if stops and n_logged % stop_every == 0 and self._any_stop(stops, t, q, v):
                    reason = "stop condition"
                    break
                if calm is not None and calm.settled(t, v):
                    reason = "settled"
                    break
            if k == next_control and controller is not None:
                self._command(controller(t0 + k * dt, *self._read_only(q, v)), t0 + k * dt)
                next_control = k + control_every
            # The hot loop, up to the next log or control call: one compiled call for the whole
            # block, or the reference path's calls step by step.
            block = min(next_log, next_control) - k
            # Several whole logging periods in one compiled call, logging the samples between
            # (none of them is a control call, the end or a stop's sample): the
            # Python of a sample is most of what a landing costs beside its steps.
            periods = 0
            if compiled and block == log_every and calm is None:
                due = stop_every - n_logged % stop_every if stops else n_steps
                periods = min(
                    due,
                    (next_control - k) // log_every,
                    (n_steps - k) // log_every,
                )
            if periods >= 2:
                started = time.perf_counter()
                blocks, logged, failed, why = compiled_advance_logged(
                    packed,
                    a,
                    ints,
                    reals,
                    work,
                    periods,
                    log_every,
                    from_packed,
                    from_work,
                    from_reals,
                    log_rows,
                    n_logged,
                    log_d,
                    stop_on_overturn,
                    min_radius,
                )
                stepping += time.perf_counter() - started
                for j in range(logged):
                    log_t[n_logged + j] = t0 + (k + (j + 1) * log_every) * dt
                if stop_on_overturn and logged:
                    d_min = min(d_min, float(np.min(log_d[n_logged : n_logged + logged])))
                n_logged += logged
                k += blocks * log_every + failed
                if failed:
                    status = int(energy[status_slot])
                    continue
                if why == 0:
                    next_log = k  # the last period's sample: logged (and asked) above
                    continue
                # a sample logged here ended the call: the checks of the sample above
                t = t0 + k * dt
                next_log = min(k + log_every, n_steps)
                if why == 2 and np.any(cout[:, ContactOut.DEPTH] > radius):
                    raise self._tunnel_error(cout, radius, t, k)
                if why == 1:
                    overturn_time = t
                    reason = "overturned"
                    break
                continue
            started = time.perf_counter()
            if compiled:
                failed = compiled_advance(packed, a, ints, reals, work, block)
                status = int(energy[status_slot]) if failed else kernel.STATUS_OK
                k += failed if failed else block
            else:
                for _ in range(block):
                    kernel.stage_advance(q, v, a, ints, reals, work)
                    k += 1
                    status = self._compute(packed, a, True)
                    if status:
                        break
            stepping += time.perf_counter() - started
        wall = time.perf_counter() - wall
        s = slice(0, n_logged)
        peaks = self._peak.copy()
        peaks[:, [1, 3, 5]] += t0
        touch = np.where(self._touch >= 0.0, self._touch + t0, np.nan)
        tables = {
            name: np.ascontiguousarray(
                log_rows[s, first : first + math.prod(shape)].reshape(n_logged, *shape)
            )
            for name, (first, shape) in row_layout["columns"].items()
        }
        trajectory = Trajectory.from_simulation(
            self,
            time=log_t[s].copy(),
            **tables,
            contact_peaks=peaks,
            touchdown_time=touch,
            steps=k,
            wall_time=wall,
            stepping_time=stepping,
            stop_reason=reason,
            log_rate=1.0 / (log_every * dt),
            **(
                {"min_stability_distance": d_min, "overturn_time": overturn_time}
                if stop_on_overturn
                else {}
            ),
        )
        return self._note_terrain_sampling(trajectory)

    def _tunnel_error(
        self,
        cout: NDArray[np.float64],
        radius: NDArray[np.float64],
        t: float,
        k: int,
    ) -> ContactError:
        """The error of a footpad deeper than its radius at time t [s], step k."""
        worst_pad = int(np.argmax(cout[:, ContactOut.DEPTH] - radius))
        return ContactError(
            f"footpad {self.vehicle.footpads[worst_pad].name} tunnelled "
            f"{cout[worst_pad, ContactOut.DEPTH]:.4g} m into the terrain (radius "
            f"{radius[worst_pad]:g} m) at t = {t:.6g} s, step {k}: the contact is too "
            "soft for this impact or dt too large",
            time=float(t),
            step=int(k),
        )

    def _check_initial_state(
        self,
        t0: float,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        contact_state: NDArray[np.float64] | None,
    ) -> NDArray[np.float64]:
        """Refuse an initial state that is no state: bad input, before any step is taken.

        Returns:
            ``q``, its base quaternion normalised (a rounded unit quaternion is accepted).

        Raises:
            ParameterError: A non-finite time, a non-finite entry of q, v or the contact
                state, or a base quaternion that is not of unit norm (an all-zero one is no
                orientation, and the step's renormalisation would divide by its norm). The
                message names the field, the coordinate and its value.
        """
        if not (isinstance(t0, numbers.Real) and math.isfinite(t0)):
            raise ParameterError("state.t", f"must be a finite time [s], got {t0!r}")
        nq = self.model.nq
        for field, values, offset in (("state.q", q, 0), ("state.v", v, nq)):
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size:
                i = int(bad[0])
                raise ParameterError(
                    field,
                    f"must be finite, got {float(values[i])!r} in "
                    f"{self._coordinate_name(offset + i)}",
                )
        # the root is the only free flyer (see _pack): its quaternion is q[3:7]
        quat = q[3:7]
        norm2 = float(np.dot(quat, quat))
        if not abs(norm2 - 1.0) < INPUT_QUATERNION_NORM2_TOLERANCE:
            raise ParameterError(
                "state.q",
                f"q[3:7] (base quaternion x y z w) must be a unit quaternion (|q|^2 within "
                f"{INPUT_QUATERNION_NORM2_TOLERANCE:g} of 1), got {quat.tolist()} "
                f"(|q|^2 = {norm2:.6g}); normalise it",
            )
        q = q.copy()
        q[3:7] = quat / math.sqrt(norm2)
        if contact_state is not None:
            bad = np.argwhere(~np.isfinite(contact_state))
            if bad.size:
                pad, column = (int(x) for x in bad[0])
                raise ParameterError(
                    "state.contact",
                    f"must be finite, got {float(contact_state[pad, column])!r} in column "
                    f"{column} of footpad {self.vehicle.footpads[pad].name}",
                )
        return q

    def _compute(self, packed: NDArray[np.float64], a: NDArray[np.float64], advanced: bool) -> int:
        """Forces, the contacts over the step and the acceleration at the packed state.

        The compiled path in one call (:func:`uavland.aba.compute`); the reference path with
        ``pin.aba`` for both solves (contact-free, then with the contacts' mean forces).
        """
        ints, reals, work = self._ints, self._reals, self._work
        if self.dynamics == "compiled":
            return int(compiled_compute(packed, a, ints, reals, work, advanced))
        nq, nv = self.model.nq, self.model.nv
        q, v, tau = packed[:nq], packed[nq : nq + nv], packed[nq + nv :]
        status = int(kernel.stage_forces(q, v, tau, ints, reals, work, advanced))
        if status:
            return status
        a_free = pin.aba(self.model, self.data, q, v, tau)
        if self.n_contacts and delassus_due(q, ints, reals, work):
            self.refresh_effective_masses(q)  # at the compiled path's steps, from M^-1
            delassus_computed(q, ints, work)
        if self.n_contacts:
            spatial_accelerations(np.asarray(a_free), ints, reals, work)
            kernel.foot_accelerations(ints, reals, work)
            if kernel.stage_contacts(ints, reals, work):
                tau_c, tau_q = np.zeros(nv), np.zeros(nv)
                kernel.contact_generalized_forces(
                    ints, reals, work, tau_c, int(Header.W_CONTACT_FORCE)
                )
                a_free = pin.aba(self.model, self.data, q, v, tau + tau_c)
                # the footpads' position correction, M^-1 J^T c (see uavland.kernel)
                kernel.position_correction(ints, reals, work, self.dt * np.asarray(a_free))
                kernel.contact_generalized_forces(
                    ints, reals, work, tau_q, int(Header.W_CORRECTION_FORCE)
                )
                rest = np.zeros(nv)
                gravity_only = pin.aba(self.model, self.data, q, rest, rest)
                dq = pin.aba(self.model, self.data, q, rest, tau_q) - gravity_only
                work[
                    ints[Header.W_POSITION_CORRECTION] : ints[Header.W_POSITION_CORRECTION] + nv
                ] = dq
        a[:] = a_free
        return kernel.STATUS_OK

    def _diverged(self, status: int, t: float, k: int, packed: NDArray[np.float64]) -> None:
        """Raise SimulationDiverged for a failed guard at step k (time t) of the packed state.

        The kernel's guards (:func:`uavland.kernel.stage_forces`, on both paths) return the
        status and leave the offending coordinate, an index into (q, v), in ``E_BADINDEX``.
        """
        index = int(self._energy[Energy.BAD_INDEX])
        what = (
            "a non-finite value (NaN/Inf)"
            if status == kernel.STATUS_NONFINITE
            else (f"a runaway velocity (> {self.physics.max_speed:g})")
        )
        coordinate = self._coordinate_name(index)
        raise SimulationDiverged(
            f"simulation diverged at t = {t:.6g} s (step {k}, dt = {self.dt:g} s): {what} in "
            f"{coordinate}",
            time=float(t),
            step=int(k),
            coordinate=coordinate,
            value=float(packed[index]),
        )

    @staticmethod
    def _read_only(
        q: NDArray[np.float64], v: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Read-only copies of the state, for callbacks."""
        qc, vc = q.copy(), v.copy()
        qc.setflags(write=False)
        vc.setflags(write=False)
        return qc, vc

    @classmethod
    def _any_stop(
        cls,
        stops: Sequence[StopCondition],
        t: float,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
    ) -> bool:
        """Ask the stop conditions, handing them read-only copies of the state."""
        qc, vc = cls._read_only(q, v)
        for f in stops:
            if f(t, qc, vc):
                return True
        return False

    def _command(self, command: ServoCommand | ArrayLike | None, t: float) -> None:
        """Apply a controller's command to the servo tables (validated)."""
        if command is None:
            return
        if not isinstance(command, ServoCommand):
            command = ServoCommand(targets=command)
        ns = len(self.servo_idx)
        for name, values, table in (
            ("targets", command.targets, self._starget),
            ("torques", command.torques, self._sff),
        ):
            if values is None:
                continue
            if isinstance(values, Mapping):
                array = self._by_servo_name(name, values, table, t)
            else:
                array = np.asarray(values, dtype=float)
            if array.shape != (ns,):
                raise ParameterError(
                    "controller",
                    f"returned {name} of shape {array.shape} at t = {t:.6g} s; expected "
                    f"({ns},), one per servo {self.servo_joint_names}",
                )
            if not np.all(np.isfinite(array)):
                raise ParameterError(
                    "controller", f"returned non-finite {name} at t = {t:.6g} s: {array}"
                )
            table[:] = array

    def _by_servo_name(
        self, name: str, values: Mapping[str, float], table: NDArray[np.float64], t: float
    ) -> NDArray[np.float64]:
        """The servo table with the named entries replaced (the others kept)."""
        unknown = [joint for joint in values if joint not in self._servo_index]
        if unknown:
            raise ParameterError(
                "controller",
                f"returned {name} for unknown servo joint(s) {unknown} at t = {t:.6g} s; the "
                f"servos are {list(self.servo_joint_names)}",
            )
        array = np.array(table)
        for joint, value in values.items():
            array[self._servo_index[joint]] = value
        return array

    def info(self) -> dict[str, Any]:
        """Setup summary (model size, dt, stable step and its cause)."""
        return {
            "nq": int(self.model.nq),
            "nv": int(self.model.nv),
            "dt_s": self.dt,
            "stable_step_s": self.stable_step,
            "stable_step_cause": self._stable_step_cause,
            "servo_mode": "locked" if self.locked else self.physics.servo.mode,
            "contacts": self.n_contacts,
            "absorbers": self.n_absorbers,
        }
