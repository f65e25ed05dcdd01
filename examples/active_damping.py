"""A landing controller: virtual damping on the knee servos, against the plain PD servos.

The paper's gear cushions a landing passively, with its ankle absorbers. A landing controller
can add to that through the motors. This one adds a viscous torque -c qdot to each knee servo
(a feedforward torque on top of the PD law, within the motors' torque limit). It drops the UAV
on the paper's 0.05 m step at 1.5 m/s both ways and compares the leg-1 peak force, the
rebound, and how long the servos sit at their torque limit.

Run: ``python examples/active_damping.py [--damping 20] [--terrain step:0.05]``.
"""

from __future__ import annotations

import argparse

import numpy as np

import uavland as ul


class KneeDamping:
    """ServoCommand(torques = -c qdot) on the knee servos; the other servos unchanged."""

    def __init__(self, damping: float) -> None:
        self.damping = damping  # [N m s/rad]
        self.knees: list[int] = []
        self.velocity_index: list[int] = []

    def reset(self, sim: ul.Simulation) -> None:
        """Called by Simulation.run before each run: find the knee servos."""
        model = sim.vehicle.model
        self.knees = [i for i, n in enumerate(sim.servo_joint_names) if n.endswith("knee")]
        self.velocity_index = [
            model.joints[model.getJointId(sim.servo_joint_names[i])].idx_v for i in self.knees
        ]
        self.n_servos = len(sim.servo_joint_names)

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> ul.ServoCommand:
        torques = np.zeros(self.n_servos)
        torques[self.knees] = -self.damping * v[self.velocity_index]
        return ul.ServoCommand(torques=torques)


parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--terrain", default="step:0.05", help="terrain spec, e.g. slope:10")
parser.add_argument("--damping", type=float, default=20.0, help="knee damping [N m s/rad]")
args = parser.parse_args()

terrain = ul.parse_terrain(args.terrain)
print(f"drop on {terrain.describe()} at 1.5 m/s")
for label, controller in (
    ("PD servos only", None),
    (f"+ knee damping {args.damping:g} N m s/rad", KneeDamping(args.damping)),
):
    result = ul.drop_test(None, terrain, vz=1.5, duration=1.0, controller=controller)
    m = result.metrics
    torque = np.abs(result.trajectory.servo_torque)
    span = float(result.trajectory.time[-1] - result.trajectory.time[0])  # [s]
    saturated = np.mean(np.isclose(torque, torque.max()).any(axis=1)) * span  # [s]
    print(
        f"  {label:<36} leg-1 peak {m['peak_normal_force_n'][0]:7.1f} N, rebound "
        f"{m['min_vertical_velocity_mps']:+.3f} m/s, largest servo torque {torque.max():.1f} N m "
        f"(held for {1000 * saturated:.0f} ms)"
    )
