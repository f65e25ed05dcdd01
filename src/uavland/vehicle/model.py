"""The Vehicle: a Pinocchio model with named footpads, legs and shock absorbers.

A :class:`Vehicle` is static setup, built once and never changed: the ``pin.Model`` (free-flyer
root), the frame ids of the footpad contact spheres and of the absorbers' attachment points,
and the joint indices of each leg. Simulation state (``q``, ``v``) lives elsewhere.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from uavland.actuators import ServoParams
from uavland.axes import to_paper_axes
from uavland.constants import STANDARD_GRAVITY
from uavland.errors import ModelError, ParameterError
from uavland.vehicle.checks import build_urdf_model, check_body_inertias
from uavland.vehicle.kinematics import LEG_JOINTS, LegGeometry
from uavland.vehicle.params import N_LEGS, VehicleParams
from uavland.vehicle.urdf import (
    Gear,
    absorber_rest_length,
    nominal_leg_angles,
    write_urdf,
)

#: Table 1 component of each link, by the suffix of its name (uavland's URDF naming).
_COMPONENT_OF_SUFFIX = (
    ("_motor", "Motor"),
    ("hip_arm", "Hip arm"),
    ("femur", "Femur arm"),
    ("tibia", "Tibia arm"),
    ("metatarsus", "Metatarsus arm"),
    ("shock_absorber", "Shock absorber"),
    ("footpad", "Footpad"),
    ("fuselage", "Fuselage"),
)


@dataclass(frozen=True, slots=True)
class Footpad:
    """A contact sphere.

    Attributes:
        name: Name of the frame at the sphere's centre.
        frame_id: Pinocchio frame index.
        radius: Sphere radius [m] (0 for a point contact).
        leg: Leg number (1 to 4) on the paper's gear, else the footpad's index + 1.
    """

    name: str
    frame_id: int
    radius: float
    leg: int


@dataclass(frozen=True, slots=True)
class Leg:
    """The joints of one leg of the adaptive gear.

    Attributes:
        number: Leg number, 1 to 4.
        joint_names: Names of hip1, hip2, knee, ankle.
        idx_q: Their indices in the configuration vector q.
        idx_v: Their indices in the velocity vector v.
        geometry: Closed-form kinematics of the leg.
    """

    number: int
    joint_names: tuple[str, ...]
    idx_q: tuple[int, ...]
    idx_v: tuple[int, ...]
    geometry: LegGeometry

    @property
    def motor_idx_q(self) -> tuple[int, ...]:
        """Indices in q of the three motor joints."""
        return self.idx_q[:3]

    @property
    def motor_idx_v(self) -> tuple[int, ...]:
        """Indices in v of the three motor joints."""
        return self.idx_v[:3]

    @property
    def ankle_idx_q(self) -> int:
        """Index in q of the passive ankle."""
        return self.idx_q[3]


@dataclass(frozen=True, slots=True)
class AbsorberMount:
    """Where a shock absorber is attached.

    Attributes:
        leg: Leg number, 1 to 4.
        upper_frame_id: Frame of the attachment on the tibia.
        lower_frame_id: Frame of the attachment on the metatarsus.
        rest_length: Length at full extension, the ankle at rest [m].
        max_stroke: Compression at the inner end stop [m].
    """

    leg: int
    upper_frame_id: int
    lower_frame_id: int
    rest_length: float
    max_stroke: float


class Vehicle:
    """A floating-base vehicle with named contact spheres.

    Build one with :meth:`paper` (the paper's UAV), :meth:`conventional` (its fixed gear),
    :meth:`from_params` or :meth:`from_urdf` (any URDF with named footpad frames).
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        name: str,
        footpads: Sequence[Footpad],
        gear: str = "custom",
        params: VehicleParams | None = None,
        legs: Sequence[Leg] = (),
        absorbers: Sequence[AbsorberMount] = (),
        urdf_text: str | None = None,
        nominal_q: ArrayLike | None = None,
        servos: Mapping[str, ServoParams | None] | None = None,
        package_dirs: Sequence[str | Path] = (),
    ) -> None:
        """Compose a vehicle from a Pinocchio model and its named parts (prefer the factories).

        Args:
            model: The Pinocchio model, free-flyer root.
            name: Vehicle name.
            footpads: The contact spheres.
            gear: ``"adaptive"``, ``"conventional"`` or ``"custom"``.
            params: The parameters of a paper-style vehicle, or None.
            legs: The adaptive gear's legs.
            absorbers: The shock absorbers' mounts.
            urdf_text: The URDF the model was built from (for replays), or None.
            nominal_q: The nominal configuration; default Pinocchio's neutral one.
            servos: The joints driven by a servo, by name, in order, each with its own
                :class:`~uavland.actuators.ServoParams` or None (the simulation's
                ``Physics.servo``); default the three motor joints of each leg (none for a
                vehicle without legs).
            package_dirs: Folders in which ``package://`` mesh paths of the URDF are found.

        Raises:
            ModelError: The root joint is not a free flyer, there is no footpad, ``nominal_q``
                has the wrong shape, a servo's joint is not a one-degree-of-freedom joint, or a
                body has a mass that is not finite and > 0 or a rotational inertia that is not
                positive definite (the factories check the triangle inequality and each URDF
                link too).
            ParameterError: A servo names a joint that is not in the model.
        """
        if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
            raise ModelError("the model's root joint must be a free flyer (JointModelFreeFlyer)")
        check_body_inertias(model, f"model {name!r}", triangle=False)
        if not footpads:
            raise ModelError("a vehicle needs at least one footpad (contact frame)")
        self._model = model
        self.name = name
        self.gear = gear
        self.params = params
        self.footpads = tuple(footpads)
        self.legs = tuple(legs)
        self.absorbers = tuple(absorbers)
        self.urdf_text = urdf_text
        q0 = pin.neutral(model) if nominal_q is None else np.array(nominal_q, dtype=float)
        if q0.shape != (model.nq,):
            raise ModelError(f"nominal_q must have shape ({model.nq},), got {q0.shape}")
        q0.setflags(write=False)
        self._nominal_q = q0
        self.total_mass = float(pin.computeTotalMass(model))
        self._joint_q = {
            str(model.names[j]): int(model.joints[j].idx_q) for j in range(2, model.njoints)
        }
        self._joint_v = {
            str(model.names[j]): int(model.joints[j].idx_v) for j in range(2, model.njoints)
        }
        if servos is None:
            servos = {name: None for leg in self.legs for name in leg.joint_names[:3]}
        _check_joint_names(model, "servos", list(servos))
        for joint in servos:
            if model.joints[model.getJointId(joint)].nv != 1:
                raise ModelError(f"servo joint {joint!r} must have one degree of freedom")
        self._servos: dict[str, ServoParams | None] = dict(servos)  # a dict pickles
        self.package_dirs = tuple(str(d) for d in package_dirs)

    # ------------------------------------------------------------------------ factories
    @classmethod
    def paper(cls, gear: Gear = "adaptive", params: VehicleParams | None = None) -> Vehicle:
        """The paper's UAV with its adaptive gear (or ``gear="conventional"``)."""
        return cls.from_params(params or VehicleParams(), gear=gear)

    @classmethod
    def conventional(cls, params: VehicleParams | None = None) -> Vehicle:
        """The paper's conventional four-corner fixed gear, same masses."""
        return cls.from_params(params or VehicleParams(), gear="conventional")

    @classmethod
    def from_params(cls, params: VehicleParams, gear: Gear = "adaptive") -> Vehicle:
        """Build the paper-style vehicle described by ``params``."""
        text = write_urdf(params, gear)
        model = build_urdf_model(f"the URDF written from VehicleParams ({gear} gear)", text=text)
        model.name = "uavland_uav" if gear == "adaptive" else "uavland_uav_conventional"
        footpads = []
        for leg in range(1, N_LEGS + 1):
            fname = f"leg{leg}_footpad_contact"
            footpads.append(Footpad(fname, _frame_id(model, fname), params.footpad_radius, leg))
        legs: list[Leg] = []
        absorbers: list[AbsorberMount] = []
        q0 = pin.neutral(model)
        if gear == "adaptive":
            nominal = nominal_leg_angles(params)
            rest = absorber_rest_length(params)
            for leg in range(1, N_LEGS + 1):
                names = tuple(f"leg{leg}_{j}" for j in LEG_JOINTS)
                ids = [model.getJointId(n) for n in names]
                idx_q = tuple(int(model.joints[j].idx_q) for j in ids)
                idx_v = tuple(int(model.joints[j].idx_v) for j in ids)
                geometry = LegGeometry.from_params(params, leg)
                legs.append(Leg(leg, names, idx_q, idx_v, geometry))
                q0[list(idx_q[:3])] = nominal[leg - 1]
                q0[idx_q[3]] = geometry.ankle_rest
                absorbers.append(
                    AbsorberMount(
                        leg,
                        _frame_id(model, f"leg{leg}_absorber_upper"),
                        _frame_id(model, f"leg{leg}_absorber_lower"),
                        rest,
                        params.absorber_max_stroke,
                    )
                )
        return cls(
            model,
            name=model.name,
            footpads=footpads,
            gear=gear,
            params=params,
            legs=legs,
            absorbers=absorbers,
            urdf_text=text,
            nominal_q=q0,
        )

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        contact_frames: Sequence[str],
        contact_radius: float | Sequence[float] = 0.0,
        name: str | None = None,
        *,
        servos: Mapping[str, ServoParams] | None = None,
        passive: Sequence[str] = (),
        pose: Mapping[str, float] | None = None,
        package_dirs: Sequence[str | Path] | None = None,
    ) -> Vehicle:
        """Load any URDF as a floating-base vehicle with the named contact frames.

        Every actuated joint (each joint of the Pinocchio model after the free-flyer root: the
        URDF's revolute, continuous and prismatic joints) gets a PD servo, unless it is named
        in ``passive``. Its default gains hold the robot's weight (see ``docs/model.rst``):
        :meth:`ServoParams.for_joint <uavland.actuators.ServoParams.for_joint>` with the load
        torque ``m g h / n`` (m the mass [kg], h the mean distance of the contact soles from
        the base at the nominal pose [m], n the number of contact frames) and the joint's
        inertia (the diagonal of the joint-space mass matrix at the nominal pose), and the
        URDF's ``<limit effort>`` as torque limit. ``servos`` replaces them joint by joint.
        The servos' targets are the nominal pose: ``pose``, or the URDF's neutral
        configuration (all joints at zero).

        The model is checked as it is loaded (:mod:`uavland.vehicle.checks`): every link moved
        by a joint (and the root link) has an ``<inertial>`` with a finite mass > 0, every
        ``<inertial>`` has finite values, a mass >= 0 and principal moments that are >= 0 and
        satisfy ``I1 + I2 >= I3``, and every Pinocchio body (a link with what its fixed joints
        carry) has a mass > 0 and a positive-definite inertia.

        Args:
            path: URDF file.
            contact_frames: Names of the frames at the contact spheres' centres (e.g. the feet
                of a quadruped of ``example-robot-data``).
            contact_radius: Sphere radius [m], one for all or one per frame.
            name: Vehicle name; default the URDF's robot name.
            servos: Servo parameters of some joints, by joint name (the others keep their
                defaults), e.g. ``{"FL_KFE": ServoParams(kp=50.0, kd=0.5)}``.
            passive: Joints left without a servo (free, or driven only by what the model
                holds), by name.
            pose: The nominal pose, joint values by name [rad or m] (others at zero); the
                servos' targets and :meth:`nominal_configuration`.
            package_dirs: Folders where the URDF's ``package://`` meshes are (the folder that
                holds each package's folder); default example-robot-data's ``share`` folder
                when that package is installed, else none.

        Raises:
            ModelError: The file is missing or unreadable (the message carries urdfdom's
                reason), a link or a body fails the checks above (the message names the file,
                the link and the value), or a frame is not in the model.
            ParameterError: A radius is negative or the counts do not match; ``servos``,
                ``passive`` or ``pose`` name joints that are not in the model (the message
                names them), or a pose value is not finite.
        """
        path = Path(path)
        if not path.is_file():
            raise ModelError(f"URDF file not found: {path}")
        model = build_urdf_model(str(path), path=path)
        frames = list(contact_frames)
        if not frames:
            raise ParameterError("contact_frames", "must name at least one frame")
        try:
            if isinstance(contact_radius, (str, bytes)):
                raise TypeError("a string is not a radius")
            if np.ndim(contact_radius) == 0:
                radii = [float(contact_radius)] * len(frames)  # type: ignore[arg-type]
            else:
                radii = [float(r) for r in contact_radius]  # type: ignore[union-attr]
        except (TypeError, ValueError) as exc:
            raise ParameterError(
                "contact_radius", f"must be a number or one per frame [m], got {contact_radius!r}"
            ) from exc
        if len(radii) != len(frames):
            raise ParameterError(
                "contact_radius", f"needs {len(frames)} values (one per frame), got {len(radii)}"
            )
        for r in radii:
            if not (math.isfinite(r) and r >= 0.0):
                raise ParameterError("contact_radius", f"must be >= 0 [m], got {r!r}")
        footpads = [
            Footpad(f, _frame_id(model, f), r, i + 1)
            for i, (f, r) in enumerate(zip(frames, radii, strict=True))
        ]
        given = dict(servos or {})
        _check_joint_names(model, "servos", list(given))
        _check_joint_names(model, "passive", list(passive))
        for joint, params in given.items():
            if not isinstance(params, ServoParams):
                raise ParameterError("servos", f"{joint!r} needs a ServoParams, got {params!r}")
        q0 = pin.neutral(model)
        if pose is not None:
            _check_joint_names(model, "pose", list(pose))
            for joint, value in pose.items():
                if not math.isfinite(float(value)):
                    raise ParameterError("pose", f"{joint!r} must be finite, got {value!r}")
                q0[model.joints[model.getJointId(joint)].idx_q] = float(value)
        if package_dirs is None:
            package_dirs = _default_package_dirs()
        plain = cls(model, name=name or model.name, footpads=footpads, nominal_q=q0)
        actuated = [
            str(model.names[j])
            for j in range(2, model.njoints)
            if model.joints[j].nv == 1 and model.names[j] not in set(passive)
        ]
        defaults = _default_servos(plain, actuated, q0)
        return cls(
            model,
            name=name or model.name,
            footpads=footpads,
            gear="custom",
            urdf_text=path.read_text(),
            nominal_q=q0,
            servos={j: given.get(j, defaults[j]) for j in actuated},
            package_dirs=package_dirs,
        )

    # ------------------------------------------------------------------------ accessors
    @property
    def model(self) -> pin.Model:
        """The Pinocchio model (free-flyer root). Treat it as read-only."""
        return self._model

    @property
    def nq(self) -> int:
        """Size of the configuration vector."""
        return int(self._model.nq)

    @property
    def nv(self) -> int:
        """Size of the velocity vector."""
        return int(self._model.nv)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the model's joints after the root (Pinocchio order)."""
        return tuple(self._model.names[2:])

    @property
    def servos(self) -> Mapping[str, ServoParams | None]:
        """Servo parameters by joint name, in servo order, read-only.

        None stands for the simulation's ``Physics.servo`` (the paper's UAV).
        """
        return MappingProxyType(self._servos)

    @property
    def servo_joint_names(self) -> tuple[str, ...]:
        """Names of the joints driven by a servo, in the order of servo arrays."""
        return tuple(self._servos)

    def joint_positions(self, q: ArrayLike, names: Sequence[str] | None = None) -> dict[str, float]:
        """Joint values of a configuration by name [rad or m] (default every joint).

        Raises:
            ParameterError: A name is not a joint of the model (the message names it).
        """
        return self._by_name(q, names, self._joint_q, self.nq, "q")

    def joint_velocities(
        self, v: ArrayLike, names: Sequence[str] | None = None
    ) -> dict[str, float]:
        """Joint rates of a velocity by name [rad/s or m/s] (default every joint).

        Raises:
            ParameterError: A name is not a joint of the model (the message names it).
        """
        return self._by_name(v, names, self._joint_v, self.nv, "v")

    def _by_name(
        self,
        values: ArrayLike,
        names: Sequence[str] | None,
        index: dict[str, int],
        size: int,
        what: str,
    ) -> dict[str, float]:
        array = np.asarray(values, dtype=float)
        if array.shape != (size,):
            raise ParameterError(what, f"must have shape ({size},), got {array.shape}")
        if names is None:
            return {n: float(array[i]) for n, i in index.items()}
        _check_joint_names(self._model, "names", list(names))
        return {n: float(array[index[n]]) for n in names}

    @property
    def n_footpads(self) -> int:
        """Number of contact spheres."""
        return len(self.footpads)

    def create_data(self) -> pin.Data:
        """A new Pinocchio data buffer for this model."""
        return self._model.createData()

    def nominal_configuration(self) -> NDArray[np.float64]:
        """Configuration with the base at the origin, level, legs at the nominal pose (a copy)."""
        return self._nominal_q.copy()

    def footpad_positions(self, q: ArrayLike, data: pin.Data | None = None) -> NDArray[np.float64]:
        """Contact-sphere centres in the world frame [m], shape (n_footpads, 3)."""
        data = data or self.create_data()
        q = np.asarray(q, dtype=float)
        pin.framesForwardKinematics(self._model, data, q)
        return np.array([data.oMf[f.frame_id].translation for f in self.footpads])

    def footpad_soles_body(self, q: ArrayLike | None = None) -> NDArray[np.float64]:
        """Lowest points of the contact spheres in the body frame, base level [m]."""
        if q is None:
            q = self.nominal_configuration()
        q = np.array(q, dtype=float)
        q[:7] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        centres = self.footpad_positions(q)
        radii = np.array([f.radius for f in self.footpads])
        centres[:, 2] -= radii
        return centres

    def center_of_mass(self, q: ArrayLike) -> NDArray[np.float64]:
        """Centre of mass of the whole vehicle in the world frame [m]."""
        data = self.create_data()
        return np.array(pin.centerOfMass(self._model, data, np.asarray(q, dtype=float)))

    def link_masses(self) -> dict[str, float]:
        """Mass of each link [kg], read back from the Pinocchio model.

        Pinocchio merges links on fixed joints into their parent body; their own inertia stays
        on the fixed joint's frame, which lets the split be recovered exactly.
        """
        model = self._model
        fixed_on_joint: dict[int, float] = {}
        masses: dict[str, float] = {}
        for frame in model.frames:
            if frame.type == pin.FrameType.FIXED_JOINT and frame.inertia.mass > 0.0:
                fixed_on_joint[frame.parentJoint] = (
                    fixed_on_joint.get(frame.parentJoint, 0.0) + frame.inertia.mass
                )
        for frame in model.frames:
            if frame.type != pin.FrameType.BODY:
                continue
            parent = model.frames[frame.parentFrame]
            if parent.type == pin.FrameType.FIXED_JOINT:
                masses[frame.name] = float(parent.inertia.mass)
            else:
                joint = frame.parentJoint
                masses[frame.name] = float(
                    model.inertias[joint].mass - fixed_on_joint.get(joint, 0.0)
                )
        return masses

    def mass_table(self) -> list[tuple[str, int, float]]:
        """Rows (component, number, mass each [kg]) read back from the model, as Table 1.

        Only meaningful for models named like uavland's URDF; other links are ``"Other"``.
        """
        groups: dict[str, list[float]] = {}
        for link, mass in self.link_masses().items():
            if mass == 0.0:
                continue
            component = "Other"
            for suffix, comp in _COMPONENT_OF_SUFFIX:
                if link.endswith(suffix):
                    component = comp
                    break
            groups.setdefault(component, []).append(mass)
        order = [row[0] for row in VehicleParams().mass_table()] + ["Other"]
        rows = []
        for comp in order:
            if comp in groups:
                values = groups[comp]
                rows.append((comp, len(values), float(np.mean(values))))
        return rows

    def summary(self) -> dict[str, Any]:
        """A machine-readable summary (the fields of ``uavland info --json``)."""
        soles = self.footpad_soles_body()
        info: dict[str, Any] = {
            "name": self.name,
            "gear": self.gear,
            "total_mass_kg": self.total_mass,
            "nq": self.nq,
            "nv": self.nv,
            "legs": len(self.legs) if self.legs else self.n_footpads,
            "joint_names": list(self.joint_names),
            "footpads": [f.name for f in self.footpads],
            "footpad_radius_m": [f.radius for f in self.footpads],
            "footpad_positions_body_m": (to_paper_axes(soles).round(9) + 0.0).tolist(),
            "footpad_positions_uavland_body_m": (soles.round(9) + 0.0).tolist(),
            "center_of_mass_body_m": (self.center_of_mass(self._level_q()).round(9) + 0.0).tolist(),
            "mass_table": [
                {"component": c, "number": n, "mass_each_kg": m, "mass_total_kg": n * m}
                for c, n, m in self.mass_table()
            ],
        }
        if self.absorbers:
            info["absorber_rest_length_m"] = self.absorbers[0].rest_length
            info["absorber_max_stroke_m"] = self.absorbers[0].max_stroke
        if self.params is not None:
            info["provenance"] = self.params.provenance
        return info

    def _level_q(self) -> NDArray[np.float64]:
        q = self.nominal_configuration()
        q[:7] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        return q

    def __repr__(self) -> str:
        return (
            f"Vehicle(name={self.name!r}, gear={self.gear!r}, mass={self.total_mass:.4g} kg, "
            f"nq={self.nq}, nv={self.nv}, footpads={self.n_footpads})"
        )


def _check_joint_names(model: pin.Model, field: str, names: Sequence[str]) -> None:
    """Raise ParameterError naming every entry of ``names`` that is not a joint of the model."""
    known = [str(model.names[j]) for j in range(2, model.njoints)]
    unknown = [n for n in names if n not in known]
    if unknown:
        hint = ", ".join(known[:16]) + (" ..." if len(known) > 16 else "")
        raise ParameterError(
            field, f"unknown joint(s) {unknown} in model {model.name!r} (joints: {hint})"
        )


def _default_servos(
    vehicle: Vehicle, joints: Sequence[str], q: NDArray[np.float64]
) -> dict[str, ServoParams]:
    """Servos that hold the vehicle's weight at the nominal pose (see :meth:`from_urdf`)."""
    model = vehicle.model
    soles = vehicle.footpad_soles_body(q)
    height = max(float(np.mean(np.linalg.norm(soles, axis=1))), 1e-3)  # [m]
    load = vehicle.total_mass * STANDARD_GRAVITY * height / vehicle.n_footpads  # [N m]
    mass_matrix = pin.crba(model, model.createData(), q)
    out: dict[str, ServoParams] = {}
    for joint in joints:
        j = model.getJointId(joint)
        idx_v = int(model.joints[j].idx_v)
        effort = float(model.effortLimit[idx_v])
        out[joint] = ServoParams.for_joint(
            load_torque=load,
            inertia=float(mass_matrix[idx_v, idx_v]),
            torque_limit=effort if math.isfinite(effort) and effort > 0.0 else None,
        )
    return out


def _default_package_dirs() -> tuple[str, ...]:
    """example-robot-data's ``share`` folder (``package://example-robot-data/...``), if any."""
    from uavland.robots import example_robot_data_dir

    try:
        return (str(example_robot_data_dir().parent.parent),)
    except ModelError:
        return ()


def _frame_id(model: pin.Model, name: str) -> int:
    if not model.existFrame(name):
        known = sorted({f.name for f in model.frames})
        hint = ", ".join(known[:12]) + (" ..." if len(known) > 12 else "")
        raise ModelError(f"frame {name!r} is not in model {model.name!r} (frames: {hint})")
    return int(model.getFrameId(name))


__all__ = ["AbsorberMount", "Footpad", "Leg", "Vehicle"]
