"""The twelve motor joints: PD servos with torque limits (default), or locked joints.

A servo holds its joint at the adaptive target: tau = clip(Kp (q* - q) - Kd q_dot, -tau_max,
tau_max). The damping part is integrated implicitly (the simulation adds dt Kd to the joint's
armature, so ABA solves (M + dt Kd) a = ...), which keeps a stiff servo stable at large steps.
``mode="locked"`` instead removes the motor joints from the model (a reduced Pinocchio model
with the joints fixed at their targets).
"""

from __future__ import annotations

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
