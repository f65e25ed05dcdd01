"""A learning-ready landing environment: :class:`LandingEnv`, a Gymnasium environment.

An episode is one landing of the paper's UAV (or any vehicle with legs and servos) from
touchdown, on a terrain and with a touchdown velocity drawn from the seed. The policy commands
the twelve motor servos at a control rate; each :meth:`LandingEnv.step` advances the
simulation by one control period, continuing from the previous state (the footpads' contact
state included, :meth:`uavland.trajectory.Trajectory.state`). docs/env.rst describes the
observation, the action, the reward, the termination and the randomization in full.

Gymnasium is an optional extra: ``pip install 'uavland[rl]'``. Importing this module registers
the environment as ``uavland/Landing-v0``, so ``gymnasium.make("uavland/Landing-v0")`` works
after ``import uavland.envs``, and ``gymnasium.make("uavland.envs:uavland/Landing-v0")`` without.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from uavland._optional import require
from uavland.constants import DEFAULT_DT, STANDARD_GRAVITY
from uavland.contact_step import MODE_STICK
from uavland.errors import (
    AdaptationError,
    ContactError,
    ParameterError,
    SimulationDiverged,
    StableStepWarning,
)
from uavland.landing import CERTIFICATE_MARGIN, OverturnProbe, tipping_barrier, touchdown_state
from uavland.physics import Physics
from uavland.simulation import ServoCommand, Simulation, State, steps_per_period
from uavland.stability import is_overturned
from uavland.terrain import Flat, Slope, Step, Terrain
from uavland.vehicle.model import Vehicle

# Without the rl extra this says what to install; with it, the imports below find it loaded.
require("gymnasium", "rl", "uavland.envs", "gymnasium.spaces")
import gymnasium as gym  # noqa: E402
from gymnasium import spaces  # noqa: E402

#: The id under which :class:`LandingEnv` is registered with Gymnasium.
ENV_ID = "uavland/Landing-v0"
#: Terrain kinds an episode may land on.
TERRAIN_KINDS = ("flat", "slope", "step")
#: Action modes: offsets of the servo targets, or feedforward servo torques.
ACTION_MODES = ("targets", "torques")
#: Starts: footpads on the ground with the touchdown velocity, or a free fall onto it.
STARTS = ("touchdown", "drop")

#: Default control rate [Hz]: 100 steps of dt = 1e-4 s per period.
CONTROL_RATE_HZ = 100.0
#: Default episode time limit [s]: the paper's slowest overturn comes at 1.8 s.
TIME_LIMIT_S = 2.0
#: Default bound of the servo target offsets [rad] (about 11.5 deg).
MAX_TARGET_OFFSET_RAD = 0.2
#: Default randomization ranges (inclusive bounds, drawn uniformly).
SLOPE_RANGE_DEG = (0.0, 15.0)
STEP_RANGE_M = (0.0, 0.08)
VZ_RANGE_MPS = (0.5, 2.0)
VY_RANGE_MPS = (-1.0, 4.0)
#: Observation bounds (the observation is clipped to them; none is reached in a landing of
#: the paper's UAV: it slides a few metres at most, the fastest draw is 10 m/s, the largest
#: footpad force at 5 m/s sideways about 4 kN, its stability distance 0.2 m).
POSITION_BOUND_M = 50.0
LINEAR_SPEED_BOUND_MPS = 50.0
ANGULAR_SPEED_BOUND_RADPS = 100.0
JOINT_OFFSET_BOUND_RAD = math.pi
JOINT_SPEED_BOUND_RADPS = 200.0
NORMAL_FORCE_BOUND_N = 1.0e5
DISTANCE_BOUND_M = 10.0
STEP_BOUND_M = 1.0
#: The settled check (the energy certificate) runs at every step after this long [s]:
#: before, the impact's energy is far above any tipping barrier (a cheap early refusal).
SETTLE_CHECK_AFTER_S = 0.05

Observation = NDArray[np.float32]
Action = NDArray[np.float32]


@dataclass(frozen=True, kw_only=True, slots=True)
class LandingReward:
    """Weights of the default reward (docs/env.rst states the formula).

    Per step ``k`` (``P_k``: the episode's largest footpad normal force so far [N], ``D_k``:
    the episode's least stability distance so far [m], ``D_0`` the one at the start)::

        r_k = - peak_load * (P_k - P_{k-1}) / (m g)
              - stability_loss * (D_{k-1} - D_k) / D_0
              + stable_bonus      (the step the landing settles)
              - overturn_penalty  (the step it overturns or the simulation fails)

    so an episode's return is ``- peak_load * P / (m g) - stability_loss * (D_0 - D) / D_0``
    plus the terminal bonus or penalty (``P``, ``D``: the episode's peak force and least
    distance; ``m g``: the vehicle's weight [N]).

    Attributes:
        stable_bonus: Bonus for a settled landing [-].
        overturn_penalty: Penalty for an overturn or a failed simulation [-].
        peak_load: Weight of the peak footpad normal force, per vehicle weight [-].
        stability_loss: Weight of the relative loss of stability distance [-].
    """

    stable_bonus: float = 10.0
    overturn_penalty: float = 10.0
    peak_load: float = 1.0
    stability_loss: float = 5.0

    def __post_init__(self) -> None:
        for name in ("stable_bonus", "overturn_penalty", "peak_load", "stability_loss"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(name, f"must be a number >= 0, got {value!r}")
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(name, f"must be finite and >= 0, got {value!r}")


def _check_range(name: str, value: Any, low: float, high: float) -> tuple[float, float]:
    """A (min, max) pair within [low, high], min <= max, as floats."""
    try:
        lo, hi = (float(x) for x in value)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, f"must be a pair (min, max), got {value!r}") from exc
    if not (math.isfinite(lo) and math.isfinite(hi) and low <= lo <= hi <= high):
        raise ParameterError(
            name, f"must satisfy {low:g} <= min <= max <= {high:g}, got ({lo!r}, {hi!r})"
        )
    return lo, hi


def _check_positive(name: str, value: Any, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(name, f"must be a number > 0 [{unit}], got {value!r}")
    if not (math.isfinite(value) and value > 0.0):
        raise ParameterError(name, f"must be finite and > 0 [{unit}], got {value!r}")
    return float(value)


class _HeldCommand:
    """The controller of one control period: the policy's command, held (zero-order hold)."""

    def __init__(self) -> None:
        self.command = ServoCommand()

    def __call__(self, t: float, q: NDArray[np.float64], v: NDArray[np.float64]) -> ServoCommand:
        return self.command


class LandingEnv(gym.Env[Observation, Action]):
    """One landing from touchdown, the servos commanded by the policy at a control rate.

    Observation (``float32``, 44 values for the paper's UAV: ``ns`` = 12 servos, ``nf`` = 4
    footpads; clipped to the bounds, which a landing of the paper's UAV does not reach):

    ==============  ======================================================  ============
    index           quantity                                                bounds
    ==============  ======================================================  ============
    0:3             base position minus the episode's initial one, world    +-50 m
    3:7             base orientation, unit quaternion x y z w               +-1
    7:10            base linear velocity, world frame                       +-50 m/s
    10:13           base angular velocity, base frame                       +-100 rad/s
    13:13+ns        servo angles minus their adapted targets                +-pi rad
    13+ns:13+2ns    servo angular velocities                                +-200 rad/s
    13+2ns:+nf      normal force of each footpad at the period's end        [0, 1e5] N
    then 1          stability distance (paper eq. 5)                        +-10 m
    last 2          the terrain: slope angle, step height                   [0, pi/2] rad,
                                                                            [0, 1] m
    ==============  ======================================================  ============

    Action (``float32`` in [-1, 1]^ns, one per servo in ``servo_joint_names`` order), held
    for one control period: ``action_mode="targets"``: servo targets = adapted targets +
    ``action * max_target_offset`` [rad]; ``"torques"``: feedforward torques ``action *
    max_torque`` [N m] added to the PD torque about the adapted targets (within the motors'
    torque limit).

    Reward: :class:`LandingReward`. Termination: *overturned* (the stability distance is
    negative at a period's end), *settled* (the energy certificate of
    :mod:`uavland.sweep.landing`: every footpad sticks and the kinetic plus stored energy is
    below the tipping barrier over its margin), or *diverged* (the engine's divergence or
    tunnelling guards). Truncation: the time limit. ``info["outcome"]`` says which.

    Args:
        action_mode: ``"targets"`` (default) or ``"torques"``.
        control_rate: Policy steps per second [Hz]; ``1 / (control_rate dt)`` must be whole.
        time_limit: Episode length before truncation [s].
        max_target_offset: Largest servo target offset [rad] (``"targets"`` mode).
        max_torque: Largest feedforward torque [N m] (``"torques"`` mode); default the
            motors' torque limit.
        terrains: Terrain kinds drawn from (uniformly): ``"flat"``, ``"slope"``, ``"step"``.
        slope_range_deg: Slope angle range [deg], within [0, 30].
        step_range_m: Step height range [m], within [0, 0.2].
        vz_range: Descent speed range at touchdown [m/s] (positive down), within [0, 5].
        vy_range: Horizontal speed range along +y (up the slope, onto the step) [m/s],
            within [-5, 10].
        start: ``"touchdown"`` (default: footpads on the ground) or ``"drop"`` (free fall
            from ``vz^2 / (2 g)`` above).
        reward: Reward weights; default :class:`LandingReward`'s.
        vehicle: The vehicle; default :meth:`Vehicle.paper`.
        physics: The physics; default :meth:`Physics.paper`.
        dt: Simulation time step [s].
        render_mode: None only (a replay of an episode is not rendered yet).

    Raises:
        ParameterError: A bad argument (the message names it, its value and the range).
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        *,
        action_mode: Literal["targets", "torques"] = "targets",
        control_rate: float = CONTROL_RATE_HZ,
        time_limit: float = TIME_LIMIT_S,
        max_target_offset: float = MAX_TARGET_OFFSET_RAD,
        max_torque: float | None = None,
        terrains: tuple[str, ...] = TERRAIN_KINDS,
        slope_range_deg: tuple[float, float] = SLOPE_RANGE_DEG,
        step_range_m: tuple[float, float] = STEP_RANGE_M,
        vz_range: tuple[float, float] = VZ_RANGE_MPS,
        vy_range: tuple[float, float] = VY_RANGE_MPS,
        start: Literal["touchdown", "drop"] = "touchdown",
        reward: LandingReward | None = None,
        vehicle: Vehicle | None = None,
        physics: Physics | None = None,
        dt: float = DEFAULT_DT,
        render_mode: str | None = None,
    ) -> None:
        """Validate the settings and build the spaces (see the class docstring)."""
        if action_mode not in ACTION_MODES:
            raise ParameterError(
                "action_mode", f"must be one of {ACTION_MODES}, got {action_mode!r}"
            )
        if start not in STARTS:
            raise ParameterError("start", f"must be one of {STARTS}, got {start!r}")
        if render_mode is not None:
            raise ParameterError("render_mode", f"must be None (no rendering), got {render_mode!r}")
        kinds = (terrains,) if isinstance(terrains, str) else tuple(terrains)
        if not kinds or any(k not in TERRAIN_KINDS for k in kinds):
            raise ParameterError(
                "terrains", f"must be a non-empty subset of {TERRAIN_KINDS}, got {terrains!r}"
            )
        if reward is not None and not isinstance(reward, LandingReward):
            raise ParameterError("reward", f"must be a LandingReward, got {reward!r}")
        self.action_mode = action_mode
        self.start = start
        self.render_mode = render_mode
        self.terrains = kinds
        self.control_rate = _check_positive("control_rate", control_rate, "Hz")
        self.time_limit = _check_positive("time_limit", time_limit, "s")
        self.max_target_offset = _check_positive("max_target_offset", max_target_offset, "rad")
        self.slope_range_deg = _check_range("slope_range_deg", slope_range_deg, 0.0, 30.0)
        self.step_range_m = _check_range("step_range_m", step_range_m, 0.0, 0.2)
        self.vz_range = _check_range("vz_range", vz_range, 0.0, 5.0)
        self.vy_range = _check_range("vy_range", vy_range, -5.0, 10.0)
        self.reward_weights = reward or LandingReward()
        self.vehicle = vehicle if vehicle is not None else Vehicle.paper()
        if not self.vehicle.legs or self.vehicle.params is None:
            raise ParameterError(
                "vehicle", f"{self.vehicle.name!r} has no adjustable legs with servos to command"
            )
        self.physics = physics if physics is not None else Physics.paper()
        if self.physics.servo.mode != "servo":
            raise ParameterError(
                "physics",
                f"servo.mode must be 'servo' to be commanded, got {self.physics.servo.mode!r}",
            )
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 0.0 < dt <= 0.01):
            raise ParameterError("dt", f"must be in (0, 0.01] [s], got {dt!r}")
        self.dt = float(dt)
        self.period_s = steps_per_period("control_rate", self.control_rate, self.dt) * self.dt
        if self.time_limit < self.period_s:
            raise ParameterError(
                "time_limit",
                f"must be at least one control period {self.period_s:g} s, got {time_limit!r}",
            )
        self.n_steps_limit = int(round(self.time_limit / self.period_s))
        self.n_servos = 3 * len(self.vehicle.legs)
        self.n_footpads = len(self.vehicle.footpads)
        torque_limit = self.physics.servo.torque_limit or self.vehicle.params.motor_torque_limit
        self.max_torque = (
            float(torque_limit)
            if max_torque is None
            else _check_positive("max_torque", max_torque, "N m")
        )
        self.weight_n = self.vehicle.total_mass * (self.physics.gravity or STANDARD_GRAVITY)

        ns, nf = self.n_servos, self.n_footpads
        high = np.concatenate(
            [
                [POSITION_BOUND_M] * 3,
                [1.0] * 4,
                [LINEAR_SPEED_BOUND_MPS] * 3,
                [ANGULAR_SPEED_BOUND_RADPS] * 3,
                [JOINT_OFFSET_BOUND_RAD] * ns,
                [JOINT_SPEED_BOUND_RADPS] * ns,
                [NORMAL_FORCE_BOUND_N] * nf,
                [DISTANCE_BOUND_M, math.pi / 2, STEP_BOUND_M],
            ]
        )
        low = -high
        low[13 + 2 * ns : 13 + 2 * ns + nf] = 0.0  # normal forces push, never pull
        low[-2:] = 0.0  # the terrain's slope angle and step height
        self._low, self._high = low, high
        self.observation_space = spaces.Box(
            low.astype(np.float32), high.astype(np.float32), dtype=np.float32
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(ns,), dtype=np.float32)
        self._sim: Simulation | None = None
        self._state: State | None = None
        self._command = _HeldCommand()
        self._done = True

    # ------------------------------------------------------------------ episode
    def _draw(self) -> tuple[Terrain, dict[str, Any]]:
        """The terrain and touchdown velocity of an episode, from ``self.np_random``."""
        rng = self.np_random
        kind = self.terrains[int(rng.integers(len(self.terrains)))]
        slope_deg = float(rng.uniform(*self.slope_range_deg))
        step_m = float(rng.uniform(*self.step_range_m))
        vz = float(rng.uniform(*self.vz_range))
        vy = float(rng.uniform(*self.vy_range))
        terrain: Terrain
        if kind == "slope":
            terrain, step_m = Slope(angle_deg=slope_deg), 0.0
        elif kind == "step":
            terrain, slope_deg = Step(step_height=step_m), 0.0
        else:
            terrain, slope_deg, step_m = Flat(), 0.0, 0.0
        return terrain, {
            "terrain": kind,
            "slope_deg": slope_deg,
            "step_height_m": step_m,
            "vz_mps": vz,
            "vy_mps": vy,
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        """Start a landing on a terrain and with a touchdown velocity drawn from the seed.

        Args:
            seed: Seeds the episode's draws (Gymnasium's ``np_random``).
            options: Unused (Gymnasium's signature).
        """
        super().reset(seed=seed)
        terrain, setting = self._draw()
        try:
            state, targets = touchdown_state(
                self.vehicle,
                terrain,
                vz=setting["vz_mps"],
                vy=setting["vy_mps"],
                start=self.start,
                gravity=self.physics.gravity or STANDARD_GRAVITY,
            )
        except AdaptationError as exc:
            raise ParameterError(
                "slope_range_deg / step_range_m", f"drew a terrain the gear cannot adapt to: {exc}"
            ) from exc
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StableStepWarning)
            sim = Simulation(self.vehicle, terrain, self.physics, dt=self.dt, targets=targets)
        self._sim = sim
        self._model = sim.model
        self._data = sim.model.createData()
        self._probe = OverturnProbe.of(sim)
        joints = [sim.model.joints[sim.model.getJointId(n)] for n in sim.servo_joint_names]
        self._servo_q = np.array([j.idx_q for j in joints], dtype=np.int64)
        self._servo_v = np.array([j.idx_v for j in joints], dtype=np.int64)
        self._targets = sim.servo_targets()
        self._state = State(state.t, sim.to_model_q(state.q), sim.to_model_v(state.v), None)
        self._base0 = self._state.q[:3].copy()
        self._context = np.array([math.radians(setting["slope_deg"]), setting["step_height_m"]])
        self._setting = setting
        self._steps = 0
        self._normal = np.zeros(self.n_footpads)
        self._distance = self._stability_distance(self._state.q)
        self._distance0 = max(self._distance, 1e-6)  # a footprint of zero width: no division by 0
        self._distance_min = self._distance
        self._peak = 0.0
        self._done = False
        return self._observation(), self._info("landing")

    def step(self, action: Action) -> tuple[Observation, float, bool, bool, dict[str, Any]]:
        """Hold the action for one control period and advance the landing by it.

        Returns:
            The observation, the reward (:class:`LandingReward`), terminated (overturned,
            settled or diverged), truncated (the time limit) and the info dictionary.
        """
        if self._sim is None or self._state is None:
            raise ParameterError("step", "call reset() before step()")
        if self._done:
            raise ParameterError("step", "the episode is over; call reset()")
        a = np.asarray(action, dtype=float).reshape(-1)
        if a.shape != (self.n_servos,) or not np.all(np.isfinite(a)):
            raise ParameterError(
                "action", f"must be {self.n_servos} finite values in [-1, 1], got {action!r}"
            )
        a = np.clip(a, -1.0, 1.0)
        if self.action_mode == "targets":
            self._command.command = ServoCommand(targets=self._targets + self.max_target_offset * a)
        else:
            self._command.command = ServoCommand(torques=self.max_torque * a)
        w = self.reward_weights
        peak_before, distance_before = self._peak, self._distance_min
        outcome = "landing"
        try:
            traj = self._sim.run(
                self._state,
                self.period_s,
                log_rate=1.0 / self.period_s,
                controller=self._command,
                control_rate=self.control_rate,
            )
        except (SimulationDiverged, ContactError):
            outcome = "diverged"
        self._steps += 1
        if outcome == "diverged":
            self._done = True
            return self._observation(), -w.overturn_penalty, True, False, self._info(outcome)
        self._state = traj.state(-1)
        self._normal = np.maximum(np.asarray(traj.normal_force[-1], dtype=float), 0.0)
        self._peak = max(self._peak, float(np.max(traj.peak_normal_force, initial=0.0)))
        self._distance = self._stability_distance(self._state.q)
        self._distance_min = min(self._distance_min, self._distance)
        reward = -w.peak_load * (self._peak - peak_before) / self.weight_n
        reward -= w.stability_loss * (distance_before - self._distance_min) / self._distance0
        if is_overturned(self._distance):
            outcome = "overturned"
            reward -= w.overturn_penalty
        elif self._state.t >= SETTLE_CHECK_AFTER_S and self._certified(self._state):
            outcome = "settled"
            reward += w.stable_bonus
        terminated = outcome != "landing"
        truncated = not terminated and self._steps >= self.n_steps_limit
        self._done = terminated or truncated
        return self._observation(), float(reward), terminated, truncated, self._info(outcome)

    # ------------------------------------------------------------------ helpers
    def _stability_distance(self, q: NDArray[np.float64]) -> float:
        """Stability distance at the model configuration q [m], by the classifier's probe.

        The probe keeps the centre of mass and the footpads for the certificate.
        """
        return self._probe.distance(q)

    def _certified(self, state: State) -> bool:
        """The stable certificate of :mod:`uavland.sweep.landing` at the period's end.

        Every footpad sticks and the kinetic plus stored energy (contacts, absorbers, servos
        about their current targets) is below the tipping barrier over CERTIFICATE_MARGIN. It
        is exact for a passive vehicle: a policy that keeps its command from then on.
        """
        assert self._sim is not None  # set by reset (type narrowing)
        if not np.all(self._sim.footpad_modes() == MODE_STICK):
            return False
        energy = float(pin.computeKineticEnergy(self._model, self._data, state.q, state.v))
        energy += self._sim.stored_energy(state.q)
        barrier = self.weight_n * tipping_barrier(self._probe.com, self._probe.feet)
        return energy * CERTIFICATE_MARGIN < barrier

    def _observation(self) -> Observation:
        assert self._state is not None  # set by reset (type narrowing)
        q, v = self._state.q, self._state.v
        rotation = pin.XYZQUATToSE3(q[:7]).rotation
        obs = np.concatenate(
            [
                q[:3] - self._base0,
                np.clip(q[3:7], -1.0, 1.0),
                rotation @ v[:3],
                v[3:6],
                q[self._servo_q] - self._targets,
                v[self._servo_v],
                self._normal,
                [self._distance],
                self._context,
            ]
        )
        return np.clip(obs, self._low, self._high).astype(np.float32)

    def _info(self, outcome: str) -> dict[str, Any]:
        assert self._state is not None  # set by reset (type narrowing)
        return {
            "outcome": outcome,
            "time_s": float(self._state.t),
            "stability_distance_m": float(self._distance),
            "min_stability_distance_m": float(self._distance_min),
            "peak_normal_force_n": float(self._peak),
            **self._setting,
        }

    @property
    def servo_joint_names(self) -> tuple[str, ...]:
        """The servos, in the action's order (known after the first :meth:`reset`)."""
        if self._sim is None:
            return tuple(n for leg in self.vehicle.legs for n in leg.joint_names[:3])
        return self._sim.servo_joint_names


def register() -> None:
    """Register :class:`LandingEnv` as ``uavland/Landing-v0`` (once; done on import)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="uavland.envs:LandingEnv")


register()

__all__ = ["ENV_ID", "LandingEnv", "LandingReward", "register"]
