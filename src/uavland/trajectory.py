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
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from uavland import kernel as K
from uavland.errors import ParameterError

if TYPE_CHECKING:
    from uavland.simulation import Simulation, State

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


def _jsonable(data: dict[str, Any]) -> dict[str, Any]:
    """Tuples as lists, for JSON metadata."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in data.items()}


def _ro(array: NDArray[Any]) -> NDArray[Any]:
    array = np.asarray(array)
    array.setflags(write=False)
    return array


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

    def __init__(self, arrays: dict[str, NDArray[Any]], meta: dict[str, Any]) -> None:
        """Wrap logged arrays and metadata (use the factories)."""
        missing = [k for k in _ARRAYS if k not in arrays]
        if missing:
            raise ParameterError("arrays", f"missing {missing}")
        self._a = {k: _ro(np.array(v)) for k, v in arrays.items()}
        self.meta = dict(meta)

    @classmethod
    def from_simulation(cls, sim: Simulation, **logged: Any) -> Trajectory:
        """Build from a simulation's logs, adding the energies and the centre of mass."""
        model, data = sim.model, sim.model.createData()
        q, v = logged["q"], logged["v"]
        n = q.shape[0]
        kinetic = np.empty(n)
        potential = np.empty(n)
        com = np.empty((n, 3))
        for i in range(n):
            kinetic[i] = pin.computeKineticEnergy(model, data, q[i], v[i])
            potential[i] = pin.computePotentialEnergy(model, data, q[i])
            com[i] = pin.centerOfMass(model, data, q[i], False)
        # Armature (implicit servo damping) is not physical inertia: remove its kinetic share.
        arm = np.asarray(model.armature)
        kinetic -= 0.5 * np.sum(arm * v * v, axis=1)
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
        arrays.update(kinetic_energy=kinetic, potential_energy=potential, com=com)
        meta = {
            "dt_s": sim.dt,
            "log_rate_hz": float(logged.get("log_rate", float("nan"))),
            "steps": int(logged["steps"]),
            "wall_time_s": float(logged["wall_time"]),
            "stop_reason": logged["stop_reason"],
            "vehicle": sim.vehicle.name,
            "gear": sim.vehicle.gear,
            "terrain": sim.terrain.describe(),
            "terrain_spec": sim.terrain.spec,
            "total_mass_kg": sim.vehicle.total_mass,
            "footpads": [f.name for f in sim.vehicle.footpads],
            "joint_names": list(sim.model.names[2:]),
            "servo_joints": list(sim.servo_joint_names),
            "nq": int(model.nq),
            "nv": int(model.nv),
            "locked": bool(sim.locked),
            # enough to rebuild the model for a replay: the full vehicle's joint targets (the
            # locked joints' angles) and its parameters when it is the paper's
            "joint_targets": [float(x) for x in sim.targets[7:]],
            "vehicle_params": (
                None if sim.vehicle.params is None else _jsonable(sim.vehicle.params.to_dict())
            ),
        }
        return cls(arrays, meta)

    # ------------------------------------------------------------------ raw arrays
    def __getattr__(self, name: str) -> NDArray[Any]:
        try:
            return self.__dict__["_a"][name]
        except KeyError:
            raise AttributeError(name) from None

    def __len__(self) -> int:
        return int(self._a["time"].shape[0])

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | set(self._a))

    def state(self, index: int = -1) -> State:
        """The simulation state of one sample, to continue from (``Simulation.run``).

        It carries the footpads' friction state, so a run may start from it in contact (a
        resting vehicle, say): its q and v are this simulation's model's (the reduced model
        when the motors are locked).

        Raises:
            ParameterError: The file holds no friction state (saved by an older version).
        """
        from uavland.simulation import State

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
        return _ro(self._a["contact"][:, :, K.C_ACTIVE] > 0.5)

    @property
    def penetration(self) -> NDArray[np.float64]:
        """Penetration depth per footpad [m] (negative: clearance), (n, n_footpads)."""
        return _ro(self._a["contact"][:, :, K.C_DEPTH].copy())

    @property
    def normal_force(self) -> NDArray[np.float64]:
        """Normal force per footpad [N], (n, n_footpads): the contact law at the state.

        This is K delta^1.5 + D delta_dot (or Hunt-Crossley's), clamped at zero, evaluated at
        each logged state, the quantity the paper plots. Its supremum over the run is
        :attr:`peak_normal_force` (a sample can miss a touchdown jump that lasts less than the
        sampling period).
        """
        return _ro(self._a["contact"][:, :, K.C_FN].copy())

    @property
    def applied_normal_force(self) -> NDArray[np.float64]:
        """Mean normal force per footpad over the step that starts at each sample [N].

        The footpad's normal impulse over the step divided by dt: what the step applies to
        the vehicle (the contact law integrated over the step's sub-steps).
        """
        return _ro(self._a["contact"][:, :, K.C_FNAPP].copy())

    @property
    def friction_force(self) -> NDArray[np.float64]:
        """Mean friction force per footpad over the step from each sample, world [N], (n, nf, 3)."""
        return _ro(self._a["contact"][:, :, K.C_FTX : K.C_FTZ + 1].copy())

    @property
    def contact_normal(self) -> NDArray[np.float64]:
        """Terrain normal under each footpad, (n, n_footpads, 3)."""
        return _ro(self._a["contact"][:, :, K.C_NX : K.C_NZ + 1].copy())

    @property
    def contact_force(self) -> NDArray[np.float64]:
        """Applied contact force (normal + friction) per footpad, world [N], (n, n_f, 3)."""
        return _ro(self.applied_normal_force[..., None] * self.contact_normal + self.friction_force)

    @property
    def slip_speed(self) -> NDArray[np.float64]:
        """Tangential slip speed per footpad [m/s], (n, n_footpads)."""
        return _ro(self._a["contact"][:, :, K.C_SLIP].copy())

    @property
    def stroke(self) -> NDArray[np.float64]:
        """Absorber stroke per leg [m], positive in compression, (n, n_absorbers)."""
        return _ro(self._a["absorber"][:, :, K.A_STROKE].copy())

    @property
    def stroke_rate(self) -> NDArray[np.float64]:
        """Absorber stroke rate [m/s], (n, n_absorbers)."""
        return _ro(self._a["absorber"][:, :, K.A_RATE].copy())

    @property
    def absorber_force(self) -> NDArray[np.float64]:
        """Absorber force [N], positive pushing the attachments apart, (n, n_absorbers)."""
        return _ro(self._a["absorber"][:, :, K.A_FORCE].copy())

    @property
    def contact_elastic_energy(self) -> NDArray[np.float64]:
        """Elastic energy stored in the contacts, 0.4 K delta^2.5 summed [J]."""
        return _ro(self._a["energy"][:, K.E_CONTACT].copy())

    @property
    def absorber_elastic_energy(self) -> NDArray[np.float64]:
        """Elastic energy stored in the absorbers and their stops [J]."""
        return _ro(self._a["energy"][:, K.E_ABSORBER].copy())

    @property
    def dissipated_energy(self) -> NDArray[np.float64]:
        """Cumulative energy dissipated by contact damping, friction and absorbers [J]."""
        return _ro(self._a["energy"][:, K.E_DISS].copy())

    @property
    def servo_work(self) -> NDArray[np.float64]:
        """Cumulative work done by the motor servos on the vehicle [J]."""
        return _ro(self._a["energy"][:, K.E_SERVO_WORK].copy())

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

    # ------------------------------------------------------------------ I/O
    def save(self, path: str | Path) -> Path:
        """Save as a compressed ``.npz`` (arrays and JSON metadata)."""
        path = Path(path)
        if path.suffix != ".npz":
            raise ParameterError("path", f"must end in .npz, got {str(path)!r}")
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, Any] = dict(self._a)
        np.savez_compressed(path, meta=np.array(json.dumps(self.meta)), **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Load a trajectory saved by :meth:`save`."""
        path = Path(path)
        if not path.is_file():
            raise ParameterError("path", f"no such file: {str(path)!r}")
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files if k != "meta"}
            meta = json.loads(str(data["meta"])) if "meta" in data.files else {}
        _check_samples(arrays, path)
        return cls(arrays, meta)

    def to_csv(self, path: str | Path) -> Path:
        """Export the main time series as CSV (one row per sample, SI units)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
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
