"""Joint servos: PD servos with torque limits (default), or locked joints.

The paper's UAV has twelve (its three motor joints per leg; the ankle is passive); a vehicle
loaded from a URDF gets one on each actuated joint (:meth:`ServoParams.for_joint` gives the
default gains, see ``docs/model.rst``).

A servo holds its joint at the adaptive target: tau = clip(Kp (q* - q) - Kd q_dot, -tau_max,
tau_max). The damping part is integrated implicitly (the simulation adds dt Kd to the joint's
armature, so ABA solves (M + dt Kd) a = ...), which keeps a stiff servo stable at large steps.
``mode="locked"`` instead removes the motor joints from the model (a reduced Pinocchio model
with the joints fixed at their targets).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numba as nb

from uavland.contact import _check
from uavland.errors import ParameterError


@dataclass(frozen=True, kw_only=True, slots=True)
class ServoParams:
    """Motor joint control.

    Attributes:
        mode: ``"servo"`` (PD with torque limit) or ``"locked"`` (joints fixed at targets).
        kp: Proportional gain [N m/rad].
        kd: Derivative gain [N m s/rad].
        torque_limit: Peak torque [N m]; ``None`` takes the vehicle's motor_torque_limit.
    """

    mode: Literal["servo", "locked"] = "servo"
    kp: float = 3000.0
    kd: float = 30.0
    torque_limit: float | None = None

    def __post_init__(self) -> None:
        if self.mode not in ("servo", "locked"):
            raise ParameterError("mode", f"must be 'servo' or 'locked', got {self.mode!r}")
        _check("kp", self.kp, positive=True)
        _check("kd", self.kd, positive=True)
        if self.torque_limit is not None:
            _check("torque_limit", self.torque_limit, positive=True, allow_zero=False)

    @classmethod
    def for_joint(
        cls,
        *,
        load_torque: float,
        inertia: float,
        torque_limit: float | None = None,
        sag: float | None = None,
        damping_ratio: float | None = None,
    ) -> ServoParams:
        """Gains that hold a joint under a load: a stiffness from a sag, a damping ratio.

        ``kp = load_torque / sag`` [N m/rad] (the joint gives ``sag`` under ``load_torque``)
        and ``kd = 2 zeta sqrt(kp inertia)`` [N m s/rad] (the joint alone on its servo is a
        mass-spring-damper of damping ratio zeta).

        Args:
            load_torque: Torque the joint must hold [N m], > 0 (a robot's scale: m g h / n, the
                weight share of one leg times the leg's height).
            inertia: The joint's inertia [kg m^2], > 0 (the diagonal of the joint-space mass
                matrix at the nominal pose).
            torque_limit: Peak torque [N m] (a URDF's ``<limit effort>``), or None.
            sag: Deflection under ``load_torque`` [rad]; default :data:`SERVO_SAG_RAD`.
            damping_ratio: zeta [-]; default :data:`SERVO_DAMPING_RATIO`.
        """
        sag = SERVO_SAG_RAD if sag is None else sag
        zeta = SERVO_DAMPING_RATIO if damping_ratio is None else damping_ratio
        _check("load_torque", load_torque, positive=True, allow_zero=False)
        _check("inertia", inertia, positive=True, allow_zero=False)
        _check("sag", sag, positive=True, allow_zero=False)
        _check("damping_ratio", zeta, positive=True)
        kp = load_torque / sag
        return cls(kp=kp, kd=2.0 * zeta * math.sqrt(kp * inertia), torque_limit=torque_limit)


#: Default sag of a URDF robot's servo under its load torque [rad]: 0.01 rad is 1 mm at the
#: end of a 0.1 m link, stiff enough to stand within millimetres, soft enough to cushion.
SERVO_SAG_RAD = 0.01
#: Default damping ratio of a URDF robot's servo on its joint's inertia [-]: critical, no
#: overshoot of the pose after a disturbance.
SERVO_DAMPING_RATIO = 1.0


@nb.njit(cache=True, error_model="numpy")
def servo_torque_scalar(
    kp: float,
    kd: float,
    target: float,
    angle: float,
    rate: float,
    feedforward: float,
    torque_limit: float,
) -> float:
    """Torque of one servo [N m]: clip(Kp (q* - q) - Kd q_dot + tau_ff, -tau_max, tau_max).

    The step applies the Kd term's implicit part through the armature (see the module
    docstring); this is the torque at the state.
    """
    torque = kp * (target - angle) - kd * rate + feedforward
    if torque > torque_limit:
        return torque_limit
    if torque < -torque_limit:
        return -torque_limit
    return torque
