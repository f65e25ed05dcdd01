"""Stand solo12 on flat ground and land anymal on a 10 deg slope, on their own servos.

Both come from example-robot-data (``pip install 'uavland[robots]'``) at their SRDF's
"standing" pose: every actuated joint gets a PD servo (gains that hold the robot's weight,
the URDF's effort limit), ``Physics.for_vehicle`` fits the contact to each robot's weight
(0.5 mm static penetration, critical damping on the footpads) and a ``StandingController``
holds the pose with the weight fed forward. Run: ``python examples/quadruped_stand.py``.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from uavland.controllers import StandingController
from uavland.errors import ModelError
from uavland.gear import footpad_clearances, rest_on_terrain
from uavland.physics import Physics
from uavland.robots import quadruped_pose, quadruped_urdf
from uavland.simulation import Simulation
from uavland.stability import stability_history
from uavland.terrain import Flat, Slope
from uavland.vehicle.model import Vehicle

FOOT_RADIUS = 0.02  # [m]


def robot(name: str) -> Vehicle:
    """A quadruped of example-robot-data at its "standing" pose."""
    path, feet = quadruped_urdf(name)
    return Vehicle.from_urdf(path, feet, FOOT_RADIUS, pose=quadruped_pose(name))


try:
    solo = robot("solo12")
    anymal = robot("anymal")
except ModelError as exc:
    print(f"skipped: {exc}")
    sys.exit(0)

# solo12 (2.5 kg) stands on flat ground for 2 s, on its servos alone, then held
physics = Physics.for_vehicle(solo)
q = rest_on_terrain(solo, Flat())
sim = Simulation(solo, Flat(), physics, dt=5e-5)  # [s] solo's light legs need < 1e-4 s
print(f"solo12: {solo.total_mass:.2f} kg, servos on {', '.join(sim.servo_joint_names[:3])}, ...")
contact = physics.contact
print(f"  contact K = {contact.stiffness:.3g} N/m^1.5, D = {contact.damping:.3g} N s/m")
for controller in (None, StandingController()):
    traj = sim.run((q, np.zeros(solo.nv)), 2.0, log_rate=100.0, controller=controller)
    label = "servos alone" if controller is None else "standing controller"
    print(
        f"  {label}: base at {traj.q[-1, 2]:.4f} m after 2 s (touching at {q[2]:.4f} m), "
        f"feet {1e3 * traj.penetration[-1].mean():.3f} mm deep"
    )

# anymal (30 kg) dropped 2 cm onto a slope rising 10 deg ahead of it
slope = Slope(angle_deg=10.0, direction_deg=0.0)
q = anymal.nominal_configuration()
q[2] = 1.0
q[2] -= float(np.min(footpad_clearances(anymal, slope, q))) - 0.02  # [m] drop
sim = Simulation(anymal, slope, Physics.for_vehicle(anymal), dt=1e-4)
traj = sim.run((q, np.zeros(anymal.nv)), 1.5, log_rate=100.0, controller=StandingController())
history = stability_history(traj.time, traj.footpad_positions, traj.com, traj.normal_force > 0)
x, y, z, w = traj.q[-1, 3:7]
tilt = math.degrees(math.acos(min(1.0, 1.0 - 2.0 * (x * x + y * y))))
print(f"anymal on {slope.describe()}:")
print(
    f"  peak foot load {traj.normal_force.max():.0f} N, after 1.5 s the base is tilted "
    f"{tilt:.1f} deg, stability distance {history.d_min[-1]:.3f} m"
)
