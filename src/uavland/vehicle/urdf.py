"""Writes the URDF of the paper's UAV from :class:`VehicleParams`.

Two gears are written from the same parameters:

* ``adaptive``: the paper's legged gear; per leg the revolute joints ``legN_hip1``,
  ``legN_hip2``, ``legN_knee`` (motors) and ``legN_ankle`` (passive), the links
  ``legN_hip_arm``, ``legN_femur``, ``legN_tibia``, ``legN_metatarsus`` and ``legN_footpad``;
  each motor and each shock absorber is a link of its own on a fixed joint, so the Table 1 rows
  can be read back from the model.
* ``conventional``: the paper's conventional four-corner fixed gear. It is the same vehicle with
  every leg joint frozen at the nominal pose (fixed joints), so the footpads are rigid fulcrums
  at (+-W, +-L, H) and the mass and its distribution are exactly those of the adaptive gear at
  its nominal pose: the comparison isolates adaptation and cushioning, nothing else.

The footpad is mounted on the metatarsus by a ball hinge. A flat pad that swivels freely about
a hinge at height r above its sole keeps the hinge at distance r from any plane it stands on, so
its contact is, exactly, that of a sphere of radius r centred on the hinge. uavland models the
pad that way: the frame ``legN_footpad_contact`` sits on the hinge and the contact module uses
a sphere of radius ``footpad_radius``. The pad's own swivel (0.1 kg, a few mm) is not a degree
of freedom; its mass sits at the hinge.

Extra frames (massless links on fixed joints): ``legN_footpad_contact`` (sphere centre),
``legN_absorber_upper`` (on the tibia) and ``legN_absorber_lower`` (on the metatarsus), the
absorber's two attachment points.

The output is deterministic (fixed number formatting, fixed order), so the committed files can
be regenerated and compared byte for byte.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from uavland._version import __version__
from uavland.vehicle.kinematics import LegGeometry
from uavland.vehicle.params import N_LEGS, GearName, VehicleParams, check_gear

Gear = GearName

_COLORS = {
    "fuselage": "0.25 0.27 0.30 1",
    "arm": "0.80 0.80 0.82 1",
    "motor": "0.10 0.10 0.10 1",
    "absorber": "0.85 0.45 0.10 1",
    "footpad": "0.20 0.35 0.75 1",
    "rotor": "0.60 0.75 0.90 0.5",
}


def _f(value: float) -> str:
    """Deterministic number formatting (12 significant digits, no negative zero)."""
    if abs(value) < 5e-13:
        value = 0.0
    return f"{value:.12g}"


def _vec(values: tuple[float, ...] | NDArray[np.float64] | list[float]) -> str:
    return " ".join(_f(float(v)) for v in values)


def _cylinder_inertia(mass: float, radius: float, length: float) -> tuple[float, float, float]:
    """Principal inertia (about x, y, z) [kg m^2] of a solid cylinder along its z axis."""
    perp = mass * (3.0 * radius**2 + length**2) / 12.0
    return perp, perp, 0.5 * mass * radius**2


def _inertial(
    mass: float,
    com: tuple[float, ...] | NDArray[np.float64],
    principal: tuple[float, float, float],
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> str:
    ixx, iyy, izz = principal
    return (
        "    <inertial>\n"
        f'      <origin xyz="{_vec(com)}" rpy="{_vec(rpy)}"/>\n'
        f'      <mass value="{_f(mass)}"/>\n'
        f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" '
        f'izz="{_f(izz)}"/>\n'
        "    </inertial>\n"
    )


def _visual(
    geometry: str,
    color: str,
    xyz: tuple[float, ...] = (0.0, 0.0, 0.0),
    rpy: tuple[float, ...] = (0.0, 0.0, 0.0),
) -> str:
    return (
        "    <visual>\n"
        f'      <origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>\n'
        f"      <geometry>{geometry}</geometry>\n"
        f'      <material name="{color}"/>\n'
        "    </visual>\n"
    )


def _link(name: str, body: str = "") -> str:
    return f'  <link name="{name}">\n{body}  </link>\n'


def _fixed(
    name: str,
    parent: str,
    child: str,
    xyz: tuple[float, ...] | NDArray[np.float64],
    rpy: tuple[float, ...] = (0.0, 0.0, 0.0),
) -> str:
    return (
        f'  <joint name="{name}" type="fixed">\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    <origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>\n'
        "  </joint>\n"
    )


def _revolute(
    name: str,
    parent: str,
    child: str,
    xyz: tuple[float, ...],
    rpy: tuple[float, ...],
    axis: str,
    limits: tuple[float, float],
    effort: float,
    velocity: float,
) -> str:
    return (
        f'  <joint name="{name}" type="revolute">\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    <origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>\n'
        f'    <axis xyz="{axis}"/>\n'
        f'    <limit lower="{_f(limits[0])}" upper="{_f(limits[1])}" effort="{_f(effort)}" '
        f'velocity="{_f(velocity)}"/>\n'
        "  </joint>\n"
    )


def _rod(mass: float, length: float, radius: float, color: str) -> str:
    """A tube along local +x from the link origin: inertial and visual."""
    perp = mass * (3.0 * radius**2 + length**2) / 12.0
    body = _inertial(mass, (0.5 * length, 0.0, 0.0), (0.5 * mass * radius**2, perp, perp))
    body += _visual(
        f'<cylinder radius="{_f(radius)}" length="{_f(length)}"/>',
        color,
        xyz=(0.5 * length, 0.0, 0.0),
        rpy=(0.0, 0.5 * math.pi, 0.0),
    )
    return body


def _motor(params: VehicleParams, axis: Literal["y", "z"]) -> str:
    """A motor cylinder on the joint axis, centred on the joint."""
    m, r, h = params.motor_mass, params.motor_radius, params.motor_length
    perp, _, axial = _cylinder_inertia(m, r, h)
    if axis == "z":
        principal, rpy = (perp, perp, axial), (0.0, 0.0, 0.0)
    else:
        principal, rpy = (perp, axial, perp), (0.5 * math.pi, 0.0, 0.0)
    body = _inertial(m, (0.0, 0.0, 0.0), principal)
    body += _visual(f'<cylinder radius="{_f(r)}" length="{_f(h)}"/>', "motor", rpy=rpy)
    return body


def absorber_points(
    params: VehicleParams,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Absorber attachments: upper in the tibia frame, lower in the metatarsus frame [m].

    The link frames have x along the arm (away from the body) and z on the leg's outer/upper
    side, so an attachment (distance, offset) becomes (x, 0, z).
    """
    along_t, off_t = params.absorber_tibia_attach
    along_m, off_m = params.absorber_metatarsus_attach
    upper = np.array([params.tibia_length - along_t, 0.0, off_t])
    lower = np.array([along_m, 0.0, off_m])
    return upper, lower


def absorber_rest_length(params: VehicleParams) -> float:
    """Absorber length with the ankle at its rest angle [m] (full extension)."""
    return float(np.linalg.norm(_absorber_vector_tibia(params, params.ankle_rest_deg)))


def _absorber_vector_tibia(params: VehicleParams, ankle_deg: float) -> NDArray[np.float64]:
    """Vector from the upper to the lower attachment in the tibia frame [m]."""
    upper, lower = absorber_points(params)
    a = math.radians(ankle_deg)
    ankle_origin = np.array([params.tibia_length, 0.0, 0.0])
    # Rotation about +y by the ankle angle, from the metatarsus frame to the tibia frame.
    rot = np.array(
        [[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0], [-math.sin(a), 0.0, math.cos(a)]]
    )
    lower_tibia = ankle_origin + rot @ lower
    return lower_tibia - upper


def nominal_leg_angles(params: VehicleParams) -> tuple[NDArray[np.float64], ...]:
    """Motor angles (hip1, hip2, knee) [rad] of each leg at the nominal pose (+-W, +-L, H)."""
    angles = []
    for leg in range(1, N_LEGS + 1):
        geo = LegGeometry.from_params(params, leg)
        sx, sy, sz = params.footpad_sole_nominal(leg)
        angles.append(geo.inverse((sx, sy, sz + params.footpad_radius)))
    return tuple(angles)


def _leg_joint(
    frozen: bool,
    jname: str,
    parent: str,
    child: str,
    xyz: tuple[float, ...],
    rpy: tuple[float, ...],
    limits: tuple[float, float],
    frozen_angle: float,
    effort: float,
    velocity: float,
    axis: str = "0 1 0",
) -> str:
    """A leg joint: revolute, or fixed at ``frozen_angle`` for the conventional gear."""
    if frozen:
        # Fold the frozen angle into the fixed joint's origin (about the joint's axis).
        if axis == "0 0 1":
            frpy = (rpy[0], rpy[1], rpy[2] + frozen_angle)
        else:
            frpy = (rpy[0], rpy[1] + frozen_angle, rpy[2])
        return _fixed(jname, parent, child, xyz, frpy)
    return _revolute(jname, parent, child, xyz, rpy, axis, limits, effort, velocity)


def write_urdf(params: VehicleParams | None = None, gear: Gear = "adaptive") -> str:
    """Return the URDF text of the UAV with the given gear.

    Args:
        params: Vehicle parameters; default the paper's UAV.
        gear: ``"adaptive"`` (jointed legs) or ``"conventional"`` (legs frozen at the nominal
            pose: four rigid fulcrums at (+-W, +-L, H)).
    """
    if params is None:
        params = VehicleParams()
    check_gear(gear)
    frozen = gear == "conventional"
    nominal = nominal_leg_angles(params)
    name = "uavland_uav" if not frozen else "uavland_uav_conventional"
    out = [
        '<?xml version="1.0"?>\n',
        f"<!-- Generated by uavland {__version__} (uavland.vehicle.urdf.write_urdf, gear="
        f"{gear}). Do not edit: regenerate with `uavland urdf`. -->\n",
        f'<robot name="{name}">\n',
    ]
    for color, rgba in _COLORS.items():
        out.append(f'  <material name="{color}"><color rgba="{rgba}"/></material>\n')

    sx, sy, sz = params.fuselage_size
    m = params.fuselage_mass
    box = (m * (sy**2 + sz**2) / 12.0, m * (sx**2 + sz**2) / 12.0, m * (sx**2 + sy**2) / 12.0)
    body = _inertial(m, (0.0, 0.0, params.fuselage_com_z), box)
    body += _visual(f'<box size="{_vec((sx, sy, sz))}"/>', "fuselage")
    # Rotor discs: visual only (their mass is part of the fuselage in Table 1).
    span = 0.5 * max(sx, sy) + 0.2
    for cx, cy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
        body += _visual(
            '<cylinder radius="0.18" length="0.005"/>',
            "rotor",
            xyz=(cx * span * math.sqrt(0.5), cy * span * math.sqrt(0.5), 0.5 * sz + 0.04),
        )
    out.append(_link("fuselage", body))

    upper, lower = absorber_points(params)
    rest_vec = _absorber_vector_tibia(params, params.ankle_rest_deg)
    rest_len = float(np.linalg.norm(rest_vec))
    # Orientation putting a cylinder's z axis along the absorber at rest (in the tibia frame).
    strut_pitch = math.atan2(rest_vec[0], rest_vec[2])

    for leg in range(1, N_LEGS + 1):
        p = f"leg{leg}_"
        geo = LegGeometry.from_params(params, leg)
        q1, q2, q3 = (float(v) for v in nominal[leg - 1])
        q4 = geo.ankle_rest
        hip = params.hip_attach_point(leg)
        yaw = geo.azimuth
        lim = geo.limits
        tau, vel = params.motor_torque_limit, params.motor_speed_limit

        # Hip joint 1 motor: stator on the fuselage.
        out.append(_link(p + "hip1_motor", _motor(params, "z")))
        out.append(_fixed(p + "hip1_motor_mount", "fuselage", p + "hip1_motor", hip))
        out.append(
            _link(
                p + "hip_arm",
                _rod(params.hip_arm_mass, params.hip_arm_length, params.link_radius, "arm"),
            )
        )
        out.append(
            _leg_joint(
                frozen,
                p + "hip1",
                "fuselage",
                p + "hip_arm",
                hip,
                (0.0, 0.0, yaw),
                lim[0],
                q1,
                tau,
                vel,
                axis="0 0 1",
            )
        )
        out.append(_link(p + "hip2_motor", _motor(params, "y")))
        out.append(
            _fixed(
                p + "hip2_motor_mount",
                p + "hip_arm",
                p + "hip2_motor",
                (params.hip_arm_length, 0.0, 0.0),
            )
        )
        out.append(
            _link(
                p + "femur", _rod(params.femur_mass, params.femur_length, params.link_radius, "arm")
            )
        )
        out.append(
            _leg_joint(
                frozen,
                p + "hip2",
                p + "hip_arm",
                p + "femur",
                (params.hip_arm_length, 0.0, 0.0),
                (0.0, 0.0, 0.0),
                lim[1],
                q2,
                tau,
                vel,
            )
        )
        out.append(_link(p + "knee_motor", _motor(params, "y")))
        out.append(
            _fixed(
                p + "knee_motor_mount",
                p + "femur",
                p + "knee_motor",
                (params.femur_length, 0.0, 0.0),
            )
        )
        out.append(
            _link(
                p + "tibia", _rod(params.tibia_mass, params.tibia_length, params.link_radius, "arm")
            )
        )
        out.append(
            _leg_joint(
                frozen,
                p + "knee",
                p + "femur",
                p + "tibia",
                (params.femur_length, 0.0, 0.0),
                (0.0, 0.0, 0.0),
                lim[2],
                q3,
                tau,
                vel,
            )
        )
        # Shock absorber body: a strut from the upper attachment towards the lower one at rest.
        ma = params.absorber_mass
        ra = 0.6 * params.link_radius
        perp, _, axial = _cylinder_inertia(ma, ra, rest_len)
        absorber_body = _inertial(ma, 0.5 * rest_vec, (perp, perp, axial), (0.0, strut_pitch, 0.0))
        absorber_body += _visual(
            f'<cylinder radius="{_f(ra)}" length="{_f(rest_len)}"/>',
            "absorber",
            xyz=tuple(0.5 * rest_vec),
            rpy=(0.0, strut_pitch, 0.0),
        )
        out.append(_link(p + "shock_absorber", absorber_body))
        out.append(_fixed(p + "shock_absorber_mount", p + "tibia", p + "shock_absorber", upper))
        out.append(_link(p + "absorber_upper"))
        out.append(_fixed(p + "absorber_upper_frame", p + "tibia", p + "absorber_upper", upper))
        out.append(
            _link(
                p + "metatarsus",
                _rod(params.metatarsus_mass, params.metatarsus_length, params.link_radius, "arm"),
            )
        )
        out.append(
            _leg_joint(
                frozen,
                p + "ankle",
                p + "tibia",
                p + "metatarsus",
                (params.tibia_length, 0.0, 0.0),
                (0.0, 0.0, 0.0),
                lim[3],
                q4,
                0.0,  # passive: no motor torque
                vel,
            )
        )
        out.append(_link(p + "absorber_lower"))
        out.append(
            _fixed(p + "absorber_lower_frame", p + "metatarsus", p + "absorber_lower", lower)
        )
        mf, rf = params.footpad_mass, params.footpad_radius
        pad = _inertial(mf, (0.0, 0.0, 0.0), (0.4 * mf * rf**2,) * 3)
        pad += _visual(f'<sphere radius="{_f(rf)}"/>', "footpad")
        out.append(_link(p + "footpad", pad))
        out.append(
            _fixed(
                p + "footpad_hinge",
                p + "metatarsus",
                p + "footpad",
                (params.metatarsus_length, 0.0, 0.0),
            )
        )
        out.append(_link(p + "footpad_contact"))
        out.append(
            _fixed(
                p + "footpad_contact_frame", p + "footpad", p + "footpad_contact", (0.0, 0.0, 0.0)
            )
        )
    out.append("</robot>\n")
    return "".join(out)


def save_urdf(
    path: str | Path, params: VehicleParams | None = None, gear: Gear = "adaptive"
) -> Path:
    """Write the URDF to a file and return its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(write_urdf(params, gear))
    return path
