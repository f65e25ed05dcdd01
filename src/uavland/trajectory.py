"""Trajectory: the logged time series of a simulation, its energy budget, and .npz/.csv I/O.

Arrays are read-only. Angles: ``roll``, ``pitch``, ``yaw`` are uavland's Z-Y-X angles of the
base about the world axes; ``roll_deg`` is the paper's roll (about X_b = -x, so the negative of
``roll``), see :mod:`uavland.axes`.

Servo logs (runs of this version): ``servo_torque`` [N m] is the torque each servo applies
(after its limit) and ``servo_target`` [rad] its target, shape (n, n_servos), in the order of
``meta["servo_joints"]``.

Energy budget: ``kinetic + potential + contact_elastic + absorber_elastic + dissipated -
servo_work`` is constant in exact arithmetic; ``energy_balance_error`` is its drift from the
start, the integrator's error (first order in dt).

Data out: :meth:`Trajectory.columns` names every logged and derived series with its unit in
the name (``normal_force_leg1_n``, ``q_leg1_knee_rad``, ...); :meth:`Trajectory.to_dataframe`
gives them as a pandas DataFrame, :meth:`Trajectory.to_parquet` and
``Trajectory.to_csv(path, full=True)`` write that frame (pandas and pyarrow are the ``data``
extra: ``pip install 'uavland[data]'``). ``to_csv(path)`` alone keeps writing the 14-odd
summary columns of earlier versions, which scripts read.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from uavland.errors import ParameterError
from uavland.layout import LAYOUT_VERSION, AbsorberOut, ContactOut, Energy
from uavland.state import State

if TYPE_CHECKING:
    from uavland.simulation import Simulation

_ARRAYS = (
    "time",
    "q",
    "v",
    "contact",
    "absorber",
    "energy",
    "footpad_positions",
    "kinetic_energy",
    "potential_energy",
    "com",
)


def _ro(array: NDArray[Any]) -> NDArray[Any]:
    array = np.asarray(array)
    array.setflags(write=False)
    return array


#: The arrays a trajectory derives from q and v (Pinocchio, one sample at a time), on first use.
_DERIVED = ("kinetic_energy", "potential_energy", "com")


class _Arrays(dict[str, NDArray[Any]]):
    """A trajectory's arrays, the derived ones computed when first asked for.

    A landing of the sweep reads its contacts and its roll, never its energies: deriving them
    at every sample cost it a fifth of its time beside the stepping.
    """

    def __init__(
        self,
        arrays: dict[str, NDArray[Any]],
        derive: Callable[[], dict[str, NDArray[Any]]] | None = None,
    ) -> None:
        super().__init__(arrays)
        self._derive = derive

    def __missing__(self, key: str) -> NDArray[Any]:
        if key in _DERIVED and self._derive is not None:
            derive, self._derive = self._derive, None
            for name, value in derive().items():
                self[name] = _ro(value)
            return self[key]
        raise KeyError(key)

    def names(self) -> set[str]:
        """Every array's name, the derived ones included."""
        return set(self) | (set(_DERIVED) if self._derive is not None else set())

    def complete(self) -> dict[str, NDArray[Any]]:
        """Every array, the derived ones computed."""
        for name in _DERIVED:
            self[name]  # noqa: B018 - computes them if absent
        return dict(self)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_Arrays, (self.complete(),))


def _derived(model: Any, q: NDArray[np.float64], v: NDArray[np.float64]) -> dict[str, Any]:
    """The kinetic and potential energy [J] and the centre of mass [m] of every sample."""
    data = model.createData()
    n = q.shape[0]
    kinetic = np.empty(n)
    com = np.empty((n, 3))
    for i in range(n):
        # one forward kinematics a sample: the kinetic energy's, which the centre of mass
        # then reads
        kinetic[i] = pin.computeKineticEnergy(model, data, q[i], v[i])
        com[i] = pin.centerOfMass(model, data, pin.KinematicLevel.POSITION, False)
    # Pinocchio's potential energy in a uniform field, -m g . c, from the centre of mass
    potential = -float(pin.computeTotalMass(model)) * (com @ np.asarray(model.gravity.linear))
    # Armature (implicit servo damping) is not physical inertia: remove its kinetic share.
    arm = np.asarray(model.armature)
    kinetic -= 0.5 * np.sum(arm * v * v, axis=1)
    return {"kinetic_energy": kinetic, "potential_energy": potential, "com": com}


def quaternion_to_rpy(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    """Z-Y-X angles (roll, pitch, yaw) [rad] of quaternions (x, y, z, w), shape (..., 3)."""
    x, y, z, w = (quat[..., i] for i in range(4))
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=-1)


def _rotate(quat: NDArray[np.float64], vec: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotate vectors by quaternions (x, y, z, w), row-wise."""
    u = quat[:, :3]
    w = quat[:, 3:4]
    t = 2.0 * np.cross(u, vec)
    return vec + w * t + np.cross(u, t)


#: Arrays of a trajectory file that are per footpad, not per sample.
_PER_FOOTPAD = ("contact_peaks", "touchdown_time")


def _layout_version(data: Any, path: Path) -> int:
    """The layout version of an opened ``.npz`` (1 for a file written before versions)."""
    if "layout_version" not in data.files:
        return 1
    raw = data["layout_version"]
    if raw.shape != () or raw.dtype.kind not in "iu":
        raise ParameterError(str(path), f"has a malformed layout_version {raw!r}")
    version = int(raw)
    if version not in _LAYOUT_CONVERTERS and version != LAYOUT_VERSION:
        raise ParameterError(
            str(path),
            f"has layout version {version}; this uavland reads layout version "
            f"{LAYOUT_VERSION} (and files written before layout versions existed, as 1): "
            "it was written by another uavland",
        )
    return version


#: Converters of older layouts' arrays to the current one, by the version they read (none yet:
#: the layout is still version 1's).
_LAYOUT_CONVERTERS: dict[int, Any] = {}


def _convert_layout(arrays: dict[str, NDArray[Any]], version: int) -> dict[str, NDArray[Any]]:
    """Arrays of a file of layout ``version`` in the current layout."""
    while version != LAYOUT_VERSION:
        arrays, version = _LAYOUT_CONVERTERS[version](arrays)
    return arrays


def _check_samples(arrays: dict[str, NDArray[Any]], path: Path) -> None:
    """Refuse a trajectory file whose arrays disagree on the samples, or hold no state.

    Raises:
        ParameterError: No samples, a per-sample array of another length (a truncated or
            edited file), or a non-finite time or configuration (a page of it would show
            nothing, silently).
    """
    where = str(path)
    if "time" not in arrays or "q" not in arrays:
        raise ParameterError(where, "is not a uavland trajectory: no time or q array")
    n = len(arrays["time"])
    if n == 0:
        raise ParameterError(where, "holds no samples")
    for name, values in arrays.items():
        if name not in _PER_FOOTPAD and np.ndim(values) and len(values) != n:
            raise ParameterError(
                where,
                f"is damaged: {name} has {len(values)} samples, time has {n} (truncated?)",
            )
    for name in ("time", "q"):
        bad = np.argwhere(~np.isfinite(np.asarray(arrays[name], dtype=float)))
        if bad.size:
            raise ParameterError(
                where,
                f"is damaged: {name} is not finite at sample {int(bad[0][0])} of {n} "
                f"({name}{list(map(int, bad[0]))} = {arrays[name][tuple(bad[0])]})",
            )


class Trajectory:
    """Logged samples of one simulation run (build with :meth:`Simulation.run`)."""

    def __init__(
        self,
        arrays: dict[str, NDArray[Any]],
        meta: dict[str, Any],
        *,
        derive: Callable[[], dict[str, NDArray[Any]]] | None = None,
        copy: bool = True,
    ) -> None:
        """Wrap logged arrays and metadata (use the factories).

        ``derive`` computes the energies and the centre of mass when first asked for (then
        ``arrays`` may lack them); ``copy=False`` takes arrays that nothing else holds.
        """
        lazy = set(_DERIVED) if derive is not None else set()
        missing = [k for k in _ARRAYS if k not in arrays and k not in lazy]
        if missing:
            raise ParameterError("arrays", f"missing {missing}")
        self._a = _Arrays({k: _ro(np.array(v) if copy else v) for k, v in arrays.items()}, derive)
        self.meta = dict(meta)

    @classmethod
    def from_simulation(cls, sim: Simulation, **logged: Any) -> Trajectory:
        """Build from a simulation's logs, adding the energies and the centre of mass."""
        model = sim.model
        q, v = logged["q"], logged["v"]
        arrays = {
            k: logged[k]
            for k in ("time", "q", "v", "contact", "absorber", "energy", "footpad_positions")
        }
        # absent from files of older versions
        for k in ("servo_torque", "servo_target", "contact_state", "contact_peaks"):
            if k in logged:
                arrays[k] = logged[k]
        if "touchdown_time" in logged:
            arrays["touchdown_time"] = logged["touchdown_time"]
        meta = {
            "dt_s": sim.dt,
            "log_rate_hz": float(logged.get("log_rate", float("nan"))),
            "steps": int(logged["steps"]),
            "wall_time_s": float(logged["wall_time"]),
            # of which the steps [s]
            "stepping_time_s": float(logged.get("stepping_time", float("nan"))),
            "stop_reason": logged["stop_reason"],
            # with Simulation.run(stop_on_overturn=True): the least stability distance over the
            # logged samples [m] and the first sample's time below zero [s] (None: never)
            **(
                {
                    "min_stability_distance_m": float(logged["min_stability_distance"]),
                    "overturn_time_s": logged["overturn_time"],
                }
                if "min_stability_distance" in logged
                else {}
            ),
            **sim.static_meta(),
        }
        return cls(arrays, meta, derive=lambda: _derived(model, q, v), copy=False)

    # ------------------------------------------------------------------ raw arrays
    @property
    def time(self) -> NDArray[np.float64]:
        """Sample times [s], (n,)."""
        return self._a["time"]

    @property
    def q(self) -> NDArray[np.float64]:
        """Configurations, Pinocchio's, (n, nq).

        The base's world position [m] and quaternion (x, y, z, w), then the joints [rad or m]
        in the order of :attr:`q_names`. The simulation's model's q: with the motors locked,
        the reduced model's (no motor joints; their angles are ``meta["joint_targets"]``).
        """
        return self._a["q"]

    @property
    def v(self) -> NDArray[np.float64]:
        """Velocities, Pinocchio's, (n, nv).

        The base's linear [m/s] and angular [rad/s] velocity in the base frame (Pinocchio's
        free-flyer convention), then the joint rates [rad/s or m/s] in the order of
        :attr:`v_names`.
        """
        return self._a["v"]

    @property
    def footpad_positions(self) -> NDArray[np.float64]:
        """World position of each footpad's contact point [m], (n, n_footpads, 3)."""
        return self._a["footpad_positions"]

    @property
    def com(self) -> NDArray[np.float64]:
        """World position of the centre of mass [m], (n, 3)."""
        return self._a["com"]

    @property
    def kinetic_energy(self) -> NDArray[np.float64]:
        """Kinetic energy of the vehicle [J], (n,) (without the servos' armature)."""
        return self._a["kinetic_energy"]

    @property
    def potential_energy(self) -> NDArray[np.float64]:
        """Gravitational potential energy [J], (n,)."""
        return self._a["potential_energy"]

    def __getattr__(self, name: str) -> NDArray[Any]:
        try:
            return self.__dict__["_a"][name]
        except KeyError:
            raise AttributeError(name) from None

    def __len__(self) -> int:
        return int(self._a["time"].shape[0])

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | self._a.names())

    def state(self, index: int = -1) -> State:
        """The simulation state of one sample, to continue from (``Simulation.run``).

        It carries the footpads' friction state, so a run may start from it in contact (a
        resting vehicle, say): its q and v are this simulation's model's (the reduced model
        when the motors are locked).

        Raises:
            ParameterError: The file holds no friction state (saved by an older version).
        """
        n = len(self)
        if not -n <= index < n:
            raise ParameterError("index", f"must be in [{-n}, {n}), got {index}")
        if "contact_state" not in self._a:
            raise ParameterError("trajectory", "holds no friction state (an older file)")
        return State(
            float(self._a["time"][index]),
            np.array(self._a["q"][index]),
            np.array(self._a["v"][index]),
            np.array(self._a["contact_state"][index]),
        )

    # ------------------------------------------------------------------ run-level peaks
    @property
    def peak_normal_force(self) -> NDArray[np.float64]:
        """Per footpad, the supremum of its normal law over the run [N].

        Kept by the engine at every sub-step of the contact integration and at the exact
        touchdown instant (:mod:`uavland.contact_step`), not read off the logged samples: the
        Kelvin-Voigt law's touchdown jump D delta_dot lasts a fraction of a millisecond.
        """
        return _ro(self._a["contact_peaks"][:, 0].copy())

    @property
    def peak_normal_force_time(self) -> NDArray[np.float64]:
        """Time of each footpad's :attr:`peak_normal_force` [s]."""
        return _ro(self._a["contact_peaks"][:, 1].copy())

    @property
    def peak_applied_normal_force(self) -> NDArray[np.float64]:
        """Per footpad, the largest mean normal force one step applied (impulse / dt) [N]."""
        return _ro(self._a["contact_peaks"][:, 2].copy())

    @property
    def peak_applied_normal_force_time(self) -> NDArray[np.float64]:
        """Start time of the step of each footpad's :attr:`peak_applied_normal_force` [s]."""
        return _ro(self._a["contact_peaks"][:, 3].copy())

    @property
    def peak_penetration(self) -> NDArray[np.float64]:
        """Per footpad, the largest penetration over the run [m] (kept like the force peaks)."""
        return _ro(self._a["contact_peaks"][:, 4].copy())

    @property
    def peak_penetration_time(self) -> NDArray[np.float64]:
        """Time of each footpad's :attr:`peak_penetration` [s]."""
        return _ro(self._a["contact_peaks"][:, 5].copy())

    @property
    def touchdown_times(self) -> NDArray[np.float64]:
        """Each footpad's first touchdown, located inside its sub-step [s] (NaN: never)."""
        return _ro(np.array(self._a["touchdown_time"], dtype=float)[:, 0])

    @property
    def liftoff_times(self) -> NDArray[np.float64]:
        """Each footpad's last lift-off, located inside its sub-step [s] (NaN: none)."""
        return _ro(np.array(self._a["touchdown_time"], dtype=float)[:, 1])

    # ------------------------------------------------------------------ derived
    @property
    def base_position(self) -> NDArray[np.float64]:
        """World position of the body origin [m], (n, 3)."""
        return _ro(self._a["q"][:, :3].copy())

    @property
    def base_quaternion(self) -> NDArray[np.float64]:
        """Orientation of the base (x, y, z, w), (n, 4)."""
        return _ro(self._a["q"][:, 3:7].copy())

    @property
    def rpy(self) -> NDArray[np.float64]:
        """Z-Y-X angles (roll, pitch, yaw) of the base [rad], (n, 3)."""
        return _ro(quaternion_to_rpy(self._a["q"][:, 3:7]))

    @property
    def roll_deg(self) -> NDArray[np.float64]:
        """The paper's roll angle [deg] (about X_b = -x: the negative of uavland's roll)."""
        return _ro(-np.degrees(self.rpy[:, 0]))

    @property
    def base_linear_velocity(self) -> NDArray[np.float64]:
        """World velocity of the body origin [m/s], (n, 3)."""
        return _ro(_rotate(self._a["q"][:, 3:7], self._a["v"][:, :3]))

    @property
    def base_angular_velocity(self) -> NDArray[np.float64]:
        """World angular velocity of the base [rad/s], (n, 3)."""
        return _ro(_rotate(self._a["q"][:, 3:7], self._a["v"][:, 3:6]))

    @property
    def vertical_velocity(self) -> NDArray[np.float64]:
        """The paper's vertical velocity V_Z [m/s]: positive downwards (a descent)."""
        return _ro(-self.base_linear_velocity[:, 2])

    @property
    def contact_active(self) -> NDArray[np.bool_]:
        """Contact flag per footpad, (n, n_footpads)."""
        return _ro(self._a["contact"][:, :, ContactOut.ACTIVE] > 0.5)

    @property
    def penetration(self) -> NDArray[np.float64]:
        """Penetration depth per footpad [m] (negative: clearance), (n, n_footpads)."""
        return _ro(self._a["contact"][:, :, ContactOut.DEPTH].copy())

    @property
    def normal_force(self) -> NDArray[np.float64]:
        """Normal force per footpad [N], (n, n_footpads): the contact law at the state.

        This is K delta^1.5 + D delta_dot (or Hunt-Crossley's), clamped at zero, evaluated at
        each logged state, the quantity the paper plots. Its supremum over the run is
        :attr:`peak_normal_force` (a sample can miss a touchdown jump that lasts less than the
        sampling period).
        """
        return _ro(self._a["contact"][:, :, ContactOut.NORMAL_FORCE].copy())

    @property
    def applied_normal_force(self) -> NDArray[np.float64]:
        """Mean normal force per footpad over the step that starts at each sample [N].

        The footpad's normal impulse over the step divided by dt: what the step applies to
        the vehicle (the contact law integrated over the step's sub-steps).
        """
        return _ro(self._a["contact"][:, :, ContactOut.APPLIED_NORMAL_FORCE].copy())

    @property
    def friction_force(self) -> NDArray[np.float64]:
        """Mean friction force per footpad over the step from each sample, world [N], (n, nf, 3)."""
        return _ro(
            self._a["contact"][:, :, ContactOut.FRICTION_X : ContactOut.FRICTION_Z + 1].copy()
        )

    @property
    def contact_normal(self) -> NDArray[np.float64]:
        """Terrain normal under each footpad, (n, n_footpads, 3)."""
        return _ro(self._a["contact"][:, :, ContactOut.NORMAL_X : ContactOut.NORMAL_Z + 1].copy())

    @property
    def contact_force(self) -> NDArray[np.float64]:
        """Applied contact force (normal + friction) per footpad, world [N], (n, n_f, 3)."""
        return _ro(self.applied_normal_force[..., None] * self.contact_normal + self.friction_force)

    @property
    def slip_speed(self) -> NDArray[np.float64]:
        """Tangential slip speed per footpad [m/s], (n, n_footpads)."""
        return _ro(self._a["contact"][:, :, ContactOut.SLIP_SPEED].copy())

    @property
    def stroke(self) -> NDArray[np.float64]:
        """Absorber stroke per leg [m], positive in compression, (n, n_absorbers)."""
        return _ro(self._a["absorber"][:, :, AbsorberOut.STROKE].copy())

    @property
    def stroke_rate(self) -> NDArray[np.float64]:
        """Absorber stroke rate [m/s], (n, n_absorbers)."""
        return _ro(self._a["absorber"][:, :, AbsorberOut.STROKE_RATE].copy())

    @property
    def absorber_force(self) -> NDArray[np.float64]:
        """Absorber force [N], positive pushing the attachments apart, (n, n_absorbers)."""
        return _ro(self._a["absorber"][:, :, AbsorberOut.FORCE].copy())

    @property
    def contact_elastic_energy(self) -> NDArray[np.float64]:
        """Elastic energy stored in the contacts, 0.4 K delta^2.5 summed [J]."""
        return _ro(self._a["energy"][:, Energy.CONTACT_ELASTIC].copy())

    @property
    def absorber_elastic_energy(self) -> NDArray[np.float64]:
        """Elastic energy stored in the absorbers and their stops [J]."""
        return _ro(self._a["energy"][:, Energy.ABSORBER_ELASTIC].copy())

    @property
    def dissipated_energy(self) -> NDArray[np.float64]:
        """Cumulative energy dissipated by contact damping, friction and absorbers [J]."""
        return _ro(self._a["energy"][:, Energy.DISSIPATED].copy())

    @property
    def servo_work(self) -> NDArray[np.float64]:
        """Cumulative work done by the motor servos on the vehicle [J]."""
        return _ro(self._a["energy"][:, Energy.SERVO_WORK].copy())

    @property
    def total_energy(self) -> NDArray[np.float64]:
        """Mechanical energy: kinetic + potential + elastic (contact, absorbers) [J]."""
        return _ro(
            self._a["kinetic_energy"]
            + self._a["potential_energy"]
            + self.contact_elastic_energy
            + self.absorber_elastic_energy
        )

    @property
    def energy_balance_error(self) -> NDArray[np.float64]:
        """Drift of (mechanical + dissipated - servo work) from its initial value [J]."""
        budget = self.total_energy + self.dissipated_energy - self.servo_work
        return _ro(budget - budget[0])

    # ------------------------------------------------------------------ data out
    def _joints(self) -> list[tuple[str, str, int, int]]:
        """(name, Pinocchio type, nq, nv) of every joint of q and v, the root first."""
        joints = self.meta.get("joints")
        if joints:
            return [(str(n), str(kind), int(nq), int(nv)) for n, kind, nq, nv in joints]
        # Files of earlier versions: a free-flyer root and one-angle joints, as every vehicle
        # of those versions had, when the names account for every coordinate.
        names = [str(n) for n in self.meta.get("joint_names", [])]
        nq, nv = int(self._a["q"].shape[1]), int(self._a["v"].shape[1])
        if nq == 7 + len(names) and nv == 6 + len(names):
            root = [("root_joint", "JointModelFreeFlyer", 7, 6)]
            return root + [(n, "JointModelRevolute", 1, 1) for n in names]
        return []

    def _coordinate_names(self) -> tuple[list[str], list[str]]:
        q_names: list[str] = []
        v_names: list[str] = []
        for name, kind, nq, nv in self._joints():
            if "FreeFlyer" in kind and (nq, nv) == (7, 6):
                q_names += [f"base_{a}_world_m" for a in "xyz"] + [f"base_q{a}" for a in "xyzw"]
                v_names += [f"base_v{a}_body_mps" for a in "xyz"]
                v_names += [f"base_w{a}_body_radps" for a in "xyz"]
            elif kind.startswith("JointModelR") and (nq, nv) == (1, 1):
                q_names.append(f"q_{name}_rad")
                v_names.append(f"v_{name}_radps")
            elif kind.startswith("JointModelR") and (nq, nv) == (2, 1):  # unbounded revolute
                q_names += [f"q_{name}_cos", f"q_{name}_sin"]
                v_names.append(f"v_{name}_radps")
            elif kind.startswith("JointModelP") and (nq, nv) == (1, 1):  # prismatic
                q_names.append(f"q_{name}_m")
                v_names.append(f"v_{name}_mps")
            elif "Spherical" in kind and (nq, nv) == (4, 3):
                q_names += [f"q_{name}_q{a}" for a in "xyzw"]
                v_names += [f"v_{name}_w{a}_radps" for a in "xyz"]
            else:
                q_names += [f"q_{name}_{i}" for i in range(nq)]
                v_names += [f"v_{name}_{i}" for i in range(nv)]
        nq, nv = int(self._a["q"].shape[1]), int(self._a["v"].shape[1])
        if len(q_names) != nq or len(v_names) != nv:
            q_names = [f"q_{i}" for i in range(nq)]
            v_names = [f"v_{i}" for i in range(nv)]
        return q_names, v_names

    @property
    def q_names(self) -> tuple[str, ...]:
        """A column name for each coordinate of :attr:`q`, with its unit.

        The base: ``base_x_world_m``, ``base_y_world_m``, ``base_z_world_m``, then its
        quaternion ``base_qx`` .. ``base_qw``; a revolute joint ``q_<joint>_rad``, a prismatic
        one ``q_<joint>_m`` (joints in Pinocchio's order, ``meta["joints"]``). A file of an
        earlier version, which did not store the joints' types, is read as a free-flyer root
        and one-angle joints named by ``meta["joint_names"]`` (true of every vehicle those
        versions built); ``q_0``, ``q_1``, ... when even that does not fit.
        """
        return tuple(self._coordinate_names()[0])

    @property
    def v_names(self) -> tuple[str, ...]:
        """A column name for each coordinate of :attr:`v`, with its unit.

        The base: ``base_vx_body_mps`` .. ``base_vz_body_mps`` and ``base_wx_body_radps`` ..
        ``base_wz_body_radps`` (in the base frame, Pinocchio's convention); a revolute joint
        ``v_<joint>_radps``, a prismatic one ``v_<joint>_mps``.
        """
        return tuple(self._coordinate_names()[1])

    def _legs(self, key: str, count: int) -> list[int]:
        legs = [int(n) for n in self.meta.get(key, [])]
        if len(legs) != count or len(set(legs)) != count:
            legs = list(range(1, count + 1))
        return legs

    def columns(self) -> dict[str, NDArray[Any]]:
        """Every series of the trajectory, one per sample, by a column name with its unit.

        In this order (``N`` is the leg of footpad or absorber ``i``, ``meta["footpad_legs"]``
        and ``meta["absorber_legs"]``, else ``i + 1``):

        * ``time_s``; the state: :attr:`q_names`, then :attr:`v_names`;
        * the paper's observables: ``roll_paper_deg``, ``vertical_velocity_paper_mps``
          (positive down), and the centre of mass ``com_{x,y,z}_world_m``;
        * per footpad: ``contact_active_legN`` (bool), ``penetration_legN_m`` (negative:
          clearance), ``penetration_rate_legN_mps``, ``normal_force_legN_n`` (the law at the
          state, :attr:`normal_force`), ``applied_normal_force_legN_n`` (the step's mean),
          ``friction_force_{x,y,z}_world_legN_n``, ``slip_speed_legN_mps``,
          ``friction_mode_legN`` (-1 no contact, 0 stick, 1 slide),
          ``contact_normal_{x,y,z}_world_legN``, ``footpad_{x,y,z}_world_legN_m``;
        * per absorber: ``stroke_legN_m`` (positive in compression), ``stroke_rate_legN_mps``,
          ``absorber_force_legN_n``;
        * per servo (``meta["servo_joints"]``): ``servo_torque_<joint>_nm``,
          ``servo_target_<joint>_rad``;
        * the energy budget [J]: ``kinetic_energy_j``, ``potential_energy_j``,
          ``contact_elastic_energy_j``, ``absorber_elastic_energy_j``, ``dissipated_energy_j``,
          ``servo_work_j``, ``total_energy_j``, ``energy_balance_error_j``;
        * ``stability_distance_m``: the paper's eq. 5 (:func:`uavland.stability.stability_history`).

        Returns:
            Read-only arrays of one value per sample, in that order.
        """
        from uavland.stability import stability_history

        out: dict[str, NDArray[Any]] = {"time_s": self.time}
        q_names, v_names = self._coordinate_names()
        out.update(zip(q_names, self.q.T, strict=True))
        out.update(zip(v_names, self.v.T, strict=True))
        out["roll_paper_deg"] = self.roll_deg
        out["vertical_velocity_paper_mps"] = self.vertical_velocity
        out.update(zip((f"com_{a}_world_m" for a in "xyz"), self.com.T, strict=True))
        contact = self._a["contact"]
        width = contact.shape[2]
        per_footpad: list[tuple[str, int | None, Any]] = [
            ("contact_active_leg{}", ContactOut.ACTIVE, lambda c: c > 0.5),
            ("penetration_leg{}_m", ContactOut.DEPTH, None),
            ("penetration_rate_leg{}_mps", ContactOut.DEPTH_RATE, None),
            ("normal_force_leg{}_n", ContactOut.NORMAL_FORCE, None),
            ("applied_normal_force_leg{}_n", ContactOut.APPLIED_NORMAL_FORCE, None),
            ("friction_force_x_world_leg{}_n", ContactOut.FRICTION_X, None),
            ("friction_force_y_world_leg{}_n", ContactOut.FRICTION_Y, None),
            ("friction_force_z_world_leg{}_n", ContactOut.FRICTION_Z, None),
            ("slip_speed_leg{}_mps", ContactOut.SLIP_SPEED, None),
            (
                "friction_mode_leg{}",
                ContactOut.FRICTION_MODE,
                lambda c: np.rint(c).astype(np.int64),
            ),
            ("contact_normal_x_world_leg{}", ContactOut.NORMAL_X, None),
            ("contact_normal_y_world_leg{}", ContactOut.NORMAL_Y, None),
            ("contact_normal_z_world_leg{}", ContactOut.NORMAL_Z, None),
        ]
        legs = self._legs("footpad_legs", contact.shape[1])
        for pattern, slot, convert in per_footpad:
            if slot is None or slot >= width:  # a file of an earlier, narrower layout
                continue
            for i, leg in enumerate(legs):
                column = contact[:, i, slot]
                out[pattern.format(leg)] = column if convert is None else convert(column)
        for a, axis in enumerate("xyz"):
            for i, leg in enumerate(legs):
                out[f"footpad_{axis}_world_leg{leg}_m"] = self.footpad_positions[:, i, a]
        absorber = self._a["absorber"]
        absorber_legs = self._legs("absorber_legs", absorber.shape[1])
        for pattern, slot in (
            ("stroke_leg{}_m", AbsorberOut.STROKE),
            ("stroke_rate_leg{}_mps", AbsorberOut.STROKE_RATE),
            ("absorber_force_leg{}_n", AbsorberOut.FORCE),
        ):
            for i, leg in enumerate(absorber_legs):
                out[pattern.format(leg)] = absorber[:, i, slot]
        servos = [str(n) for n in self.meta.get("servo_joints", [])]
        for key, unit in (("servo_torque", "nm"), ("servo_target", "rad")):
            logged = self._a.get(key)
            if logged is not None and logged.ndim == 2 and logged.shape[1] == len(servos):
                for j, name in enumerate(servos):
                    out[f"{key}_{name}_{unit}"] = logged[:, j]
        out["kinetic_energy_j"] = self.kinetic_energy
        out["potential_energy_j"] = self.potential_energy
        out["contact_elastic_energy_j"] = self.contact_elastic_energy
        out["absorber_elastic_energy_j"] = self.absorber_elastic_energy
        out["dissipated_energy_j"] = self.dissipated_energy
        out["servo_work_j"] = self.servo_work
        out["total_energy_j"] = self.total_energy
        out["energy_balance_error_j"] = self.energy_balance_error
        history = stability_history(self.time, self.footpad_positions, self.com)
        out["stability_distance_m"] = history.d_min
        return {name: _ro(np.array(values)) for name, values in out.items()}

    def to_dataframe(self) -> Any:
        """Every series of :meth:`columns` as a :class:`pandas.DataFrame`, one row per sample.

        ``attrs["meta"]`` holds the trajectory's metadata (:attr:`meta`). Needs pandas
        (``pip install 'uavland[data]'``).

        Raises:
            ParameterError: pandas is not installed.
        """
        from uavland._optional import import_pandas

        pd = import_pandas("Trajectory.to_dataframe")
        frame = pd.DataFrame({name: np.array(values) for name, values in self.columns().items()})
        frame.attrs["meta"] = json.loads(json.dumps(self.meta))
        return frame

    def to_parquet(self, path: str | Path) -> Path:
        """Write :meth:`to_dataframe` as a Parquet file (the metadata in the frame's attrs).

        ``pandas.read_parquet(path)`` reads it back, with ``attrs["meta"]``. Needs pandas and
        pyarrow (``pip install 'uavland[data]'``).

        Raises:
            ParameterError: pandas or pyarrow is not installed.
        """
        from uavland._optional import import_pyarrow

        frame = self.to_dataframe()
        import_pyarrow("Trajectory.to_parquet")
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        frame.to_parquet(path, engine="pyarrow", index=False)
        return path

    # ------------------------------------------------------------------ I/O
    def save(self, path: str | Path) -> Path:
        """Save as a compressed ``.npz``: the arrays, JSON metadata and ``layout_version``.

        ``layout_version`` (an integer, :data:`uavland.layout.LAYOUT_VERSION`) names the layout
        of the per-sample tables (the columns of ``contact``, ``absorber``, ``energy`` and
        ``contact_state``); :meth:`load` reads it back.
        """
        path = Path(path)
        if path.suffix != ".npz":
            raise ParameterError("path", f"must end in .npz, got {str(path)!r}")
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, Any] = self._a.complete()
        np.savez_compressed(
            path,
            meta=np.array(json.dumps(self.meta)),
            layout_version=np.array(LAYOUT_VERSION, dtype=np.int64),
            **arrays,
        )
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Load a trajectory saved by :meth:`save`.

        A file without ``layout_version`` was written before the layout had a version: its
        layout is version 1's, and it loads as it is.

        Raises:
            ParameterError: No such file, a file of another layout version than
                :data:`uavland.layout.LAYOUT_VERSION` (written by another uavland), or
                damaged samples.
        """
        path = Path(path)
        if not path.is_file():
            raise ParameterError("path", f"no such file: {str(path)!r}")
        with np.load(path, allow_pickle=False) as data:
            skip = ("meta", "layout_version")
            arrays = {k: data[k] for k in data.files if k not in skip}
            meta = json.loads(str(data["meta"])) if "meta" in data.files else {}
            version = _layout_version(data, path)
        _check_samples(arrays, path)
        return cls(_convert_layout(arrays, version), meta)

    def to_csv(self, path: str | Path, *, full: bool = False) -> Path:
        """Export the time series as CSV, one row per sample, SI units (no pandas needed).

        By default the summary of earlier versions, which scripts read: ``time_s``, the base
        position ``x_m``, ``y_m``, ``z_m``, ``roll_paper_deg``, ``vertical_velocity_paper_mps``,
        ``normal_force_<i>_n`` and ``stroke_<i>_m`` per footpad and absorber, ``kinetic_j``,
        ``potential_j``, ``dissipated_j``, ``energy_balance_error_j`` (9 significant digits).
        With ``full=True`` every column of :meth:`columns` (the frame of
        :meth:`to_dataframe`), each value written exactly (the shortest text that reads back
        to the same float); flags as ``True``/``False``.

        Args:
            path: The file (its folders are created).
            full: Write every column instead of the summary.
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if full:
            columns = self.columns()
            with path.open("w", newline="") as fh:
                writer = csv.writer(fh)
                writer.writerow(list(columns))
                cells = [
                    [str(bool(x)) for x in c]
                    if c.dtype == np.bool_
                    else (
                        [str(int(x)) for x in c]
                        if c.dtype.kind in "iu"
                        else [repr(float(x)) for x in c]
                    )
                    for c in columns.values()
                ]
                writer.writerows(zip(*cells, strict=True))
            return path
        nf = self._a["contact"].shape[1]
        na = self._a["absorber"].shape[1]
        head = ["time_s", "x_m", "y_m", "z_m", "roll_paper_deg", "vertical_velocity_paper_mps"]
        head += [f"normal_force_{i + 1}_n" for i in range(nf)]
        head += [f"stroke_{i + 1}_m" for i in range(na)]
        head += ["kinetic_j", "potential_j", "dissipated_j", "energy_balance_error_j"]
        cols = [self.time, *self.base_position.T, self.roll_deg, self.vertical_velocity]
        cols += list(self.normal_force.T) + list(self.stroke.T)
        cols += [
            self.kinetic_energy,
            self.potential_energy,
            self.dissipated_energy,
            self.energy_balance_error,
        ]
        with path.open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(head)
            for row in np.column_stack(cols):
                writer.writerow([f"{x:.9g}" for x in row])
        return path
