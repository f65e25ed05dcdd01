"""Ready-made landing controllers (``Simulation.run(controller=...)``).

A controller is any callable ``f(t, q, v)`` returning a :class:`~uavland.simulation.ServoCommand`
(targets and feedforward torques by joint name or as arrays), with an optional ``reset(sim)``
called at the start of every run. The ones here address the joints by name.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from uavland.errors import ParameterError
from uavland.simulation import ServoCommand

if TYPE_CHECKING:
    from uavland.simulation import Simulation


class StandingController:
    """Holds a legged robot at a pose: servo targets at the pose, its weight fed forward.

    Each servo's target is the pose's value of its joint (``pose`` by joint name, the others
    at the simulation's targets, by default the vehicle's nominal pose). With
    ``weight_feedforward`` each servo also gets the torque that carries the robot's weight
    on the footpads in contact (equal vertical shares ``m g / k`` on the k of them), so
    that the PD part holds the pose without the sag ``torque / kp``:

        tau_ff = G_j(q) - sum_i J_i,j(q)^T f_i,    f_i = (0, 0, m g / k)

    with G_j the joints' rows of the generalized gravity and J_i,j the joints' columns of
    footpad i's translation Jacobian in the world frame. In flight (no footpad in contact)
    the feedforward is zero: a falling robot needs no torque to keep its shape.

    Args:
        pose: Targets of some servo joints by name [rad or m]; default the simulation's.
        weight_feedforward: Add the weight-carrying torques above.

    Raises:
        ParameterError: At :meth:`reset`, a pose joint that has no servo (the message names
            it) or a simulation without servos.
    """

    def __init__(
        self, pose: Mapping[str, float] | None = None, *, weight_feedforward: bool = True
    ) -> None:
        """Set up the controller (see the class docstring)."""
        self.pose = dict(pose or {})
        self.weight_feedforward = weight_feedforward
        self._sim: Simulation | None = None

    def reset(self, sim: Simulation) -> None:
        """Bind to a simulation at the start of a run (its servos, its vehicle)."""
        names = sim.servo_joint_names
        if not names:
            raise ParameterError("controller", "StandingController needs a vehicle with servos")
        unknown = [joint for joint in self.pose if joint not in names]
        if unknown:
            raise ParameterError(
                "pose", f"unknown servo joint(s) {unknown} (servos: {list(names)})"
            )
        targets = dict(zip(names, sim.servo_targets().tolist(), strict=True))
        targets.update({joint: float(value) for joint, value in self.pose.items()})
        self._sim = sim
        self._targets = targets
        model = sim.vehicle.model.copy()  # with the simulation's gravity
        model.gravity.linear = np.array([0.0, 0.0, -sim.physics.gravity])
        self._model, self._data = model, model.createData()
        self._dofs = [int(model.joints[model.getJointId(n)].idx_v) for n in names]
        self._names = names
        self._weight = sim.vehicle.total_mass * sim.physics.gravity  # [N]

    def __call__(self, t: float, q: NDArray[np.float64], v: NDArray[np.float64]) -> ServoCommand:
        """The command at time t [s] and state (q, v) of the vehicle's full model."""
        if self._sim is None:
            raise ParameterError("controller", "call reset(sim) first (Simulation.run does)")
        if not self.weight_feedforward:
            return ServoCommand(targets=self._targets)
        in_contact = np.flatnonzero(self._sim.footpad_modes() >= 0.0)
        if in_contact.size == 0:
            return ServoCommand(targets=self._targets, torques=np.zeros(len(self._names)))
        model, data = self._model, self._data
        tau = np.array(pin.computeGeneralizedGravity(model, data, q))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        share = self._weight / in_contact.size  # [N] on each footpad in contact
        for i in in_contact:
            frame = self._sim.vehicle.footpads[int(i)].frame_id
            jac = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
            tau -= share * jac[2]
        return ServoCommand(targets=self._targets, torques=tau[self._dofs])


__all__ = ["StandingController"]
