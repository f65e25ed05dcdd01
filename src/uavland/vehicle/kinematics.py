"""Closed-form kinematics of one leg of the adaptive gear.

Each leg is a chain: hip joint 1 (axis z of the body, the leg's yaw), the hip arm, hip joint 2,
the femur, the knee, the tibia, the passive ankle, the metatarsus and the footpad's ball hinge.
Hip joint 2, the knee and the ankle turn about the same axis (the leg plane's normal), so the
footpad's hinge lies in the vertical plane set by hip joint 1, and the three motors place it
anywhere in 3-D: hip joint 1 picks the plane, hip joint 2 and the knee solve a planar two-link
problem whose second link runs from the knee to the hinge with the ankle held at a given angle
(its rest angle on the absorber's extension stop, unless told otherwise).

Angles follow the URDF: at zero every arm points horizontally outwards along the leg's
azimuth; a positive hip-2, knee or ankle angle turns the next arm downwards. The inverse
kinematics takes the *knee-up* branch (the knee above the line from hip joint 2 to the hinge),
the spider-like pose of the design.

These functions are the reference the Pinocchio model is tested against (to 1e-12 m), and they
are what the adaptive strategy calls; they never need Pinocchio themselves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavland.errors import KinematicsError
from uavland.vehicle.params import VehicleParams, check_leg

#: Names of the motor joints of a leg, in chain order.
MOTOR_JOINTS = ("hip1", "hip2", "knee")
#: Names of all the joints of a leg, in chain order.
LEG_JOINTS = ("hip1", "hip2", "knee", "ankle")


@dataclass(frozen=True, kw_only=True, slots=True)
class LegGeometry:
    """The kinematic constants of one leg, derived from :class:`VehicleParams`.

    Attributes:
        leg: Leg number, 1 to 4.
        hip_position_body: Hip joint 1 in the body frame [m].
        azimuth: Direction of the leg plane at hip1 = 0, from +x towards +y [rad].
        hip_arm: Hip joint 1 to hip joint 2 [m].
        femur: Hip joint 2 to knee [m].
        tibia: Knee to ankle [m].
        metatarsus: Ankle to the footpad hinge [m].
        ankle_rest: Ankle angle at the absorber's extension stop [rad].
        limits: Joint limits (lower, upper) [rad] of hip1, hip2, knee, ankle.
    """

    leg: int
    hip_position_body: tuple[float, float, float]
    azimuth: float
    hip_arm: float
    femur: float
    tibia: float
    metatarsus: float
    ankle_rest: float
    limits: tuple[tuple[float, float], ...]

    @classmethod
    def from_params(cls, params: VehicleParams, leg: int) -> LegGeometry:
        """Derive the geometry of a leg (1 to 4) from the vehicle parameters."""
        check_leg(leg)
        limits = tuple(
            (math.radians(lo), math.radians(hi))
            for lo, hi in (
                params.hip1_limits_deg,
                params.hip2_limits_deg,
                params.knee_limits_deg,
                params.ankle_limits_deg,
            )
        )
        return cls(
            leg=leg,
            hip_position_body=params.hip_attach_point(leg),
            azimuth=params.leg_azimuth(leg),
            hip_arm=params.hip_arm_length,
            femur=params.femur_length,
            tibia=params.tibia_length,
            metatarsus=params.metatarsus_length,
            ankle_rest=math.radians(params.ankle_rest_deg),
            limits=limits,
        )

    def _virtual_link(self, ankle: float) -> tuple[float, float]:
        """Length [m] and downward angle offset [rad] of the knee-to-hinge segment."""
        along = self.tibia + self.metatarsus * math.cos(ankle)
        down = self.metatarsus * math.sin(ankle)
        return math.hypot(along, down), math.atan2(down, along)

    def forward(self, q_leg: ArrayLike, ankle: float | None = None) -> NDArray[np.float64]:
        """Position of the footpad's hinge (contact-sphere centre) in the body frame [m].

        Args:
            q_leg: Joint angles (hip1, hip2, knee) [rad], or (hip1, hip2, knee, ankle).
            ankle: Ankle angle [rad]; defaults to q_leg[3] if given, else the rest angle.
        """
        q = np.asarray(q_leg, dtype=float).ravel()
        if q.size not in (3, 4):
            raise KinematicsError(f"q_leg must hold 3 or 4 angles, got {q.size}")
        if ankle is None:
            ankle = float(q[3]) if q.size == 4 else self.ankle_rest
        hip1, hip2, knee = (float(v) for v in q[:3])
        phi2 = hip2
        phi3 = hip2 + knee
        phi4 = phi3 + ankle
        u = (
            self.hip_arm
            + self.femur * math.cos(phi2)
            + self.tibia * math.cos(phi3)
            + self.metatarsus * math.cos(phi4)
        )
        w = -(
            self.femur * math.sin(phi2)
            + self.tibia * math.sin(phi3)
            + self.metatarsus * math.sin(phi4)
        )
        yaw = self.azimuth + hip1
        hx, hy, hz = self.hip_position_body
        return np.array([hx + u * math.cos(yaw), hy + u * math.sin(yaw), hz + w])

    def inverse(
        self, target_body: ArrayLike, ankle: float | None = None, check_limits: bool = True
    ) -> NDArray[np.float64]:
        """Motor angles (hip1, hip2, knee) [rad] that put the hinge at a body-frame point.

        Args:
            target_body: Wanted hinge position in the body frame [m].
            ankle: Ankle angle held during the placement [rad]; default the rest angle.
            check_limits: Raise when an angle leaves its joint limits.

        Raises:
            KinematicsError: The point is out of reach or the solution breaks a joint limit;
                the message names the leg, the joint and the range.
        """
        if ankle is None:
            ankle = self.ankle_rest
        target = np.asarray(target_body, dtype=float).ravel()
        if target.size != 3 or not np.all(np.isfinite(target)):
            raise KinematicsError(f"leg {self.leg}: target must be 3 finite coordinates [m]")
        dx, dy, dz = target - np.asarray(self.hip_position_body)
        rho = math.hypot(dx, dy)
        if rho < 1e-9:
            raise KinematicsError(
                f"leg {self.leg}: target {target.tolist()} lies on the axis of hip joint 1"
            )
        hip1 = _wrap(math.atan2(dy, dx) - self.azimuth)
        u = rho - self.hip_arm
        w = dz
        dist = math.hypot(u, w)
        length_v, offset_v = self._virtual_link(ankle)
        cos_gamma = (dist * dist - self.femur**2 - length_v**2) / (2.0 * self.femur * length_v)
        # A fully stretched or folded leg rounds to 1 + 1 ulp: tolerate round-off, then clip.
        if abs(cos_gamma) > 1.0 + 1e-12:
            reach = (abs(self.femur - length_v), self.femur + length_v)
            raise KinematicsError(
                f"leg {self.leg}: target {np.round(target, 6).tolist()} m is out of reach: "
                f"{dist:.4f} m from hip joint 2, reachable range [{reach[0]:.4f}, {reach[1]:.4f}] m"
            )
        gamma = math.acos(min(1.0, max(-1.0, cos_gamma)))
        below = math.atan2(-w, u)
        alpha = math.atan2(length_v * math.sin(gamma), self.femur + length_v * math.cos(gamma))
        hip2 = below - alpha
        knee = gamma - offset_v
        q = np.array([hip1, _wrap(hip2), _wrap(knee)])
        if check_limits:
            self.check_limits(q)
        return q

    def check_limits(self, q_motor: ArrayLike) -> None:
        """Raise :class:`KinematicsError` if a motor angle is outside its limits."""
        q = np.asarray(q_motor, dtype=float).ravel()
        for name, value, (lo, hi) in zip(MOTOR_JOINTS, q, self.limits, strict=False):
            if not (lo - 1e-12 <= value <= hi + 1e-12):
                raise KinematicsError(
                    f"leg {self.leg}: joint {name} needs {math.degrees(value):.3f} deg, "
                    f"outside its limits [{math.degrees(lo):.1f}, {math.degrees(hi):.1f}] deg"
                )


def leg_geometries(params: VehicleParams) -> tuple[LegGeometry, ...]:
    """The geometry of legs 1 to 4."""
    return tuple(LegGeometry.from_params(params, leg) for leg in range(1, 5))


def _wrap(angle: float) -> float:
    """Wrap an angle to (-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))
