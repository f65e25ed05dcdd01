"""Drop the paper's UAV on a 0.05 m step at 1.5 m/s and print what happened.

The vehicle is adapted to the terrain (section 3.1), lifted by h = v^2 / (2 g) so that it
touches down at 1.5 m/s after a free fall, and simulated for one second with
``Physics.paper()`` (the defaults with the calibrated contact damping).
Run: ``python examples/drop_step.py [--terrain slope:10]``.
"""

from __future__ import annotations

import argparse

import numpy as np

import uavland as ul
from uavland.constants import DEFAULT_DT
from uavland.simulation import Simulation, State

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--terrain", default="step:0.05", help="terrain spec, e.g. slope:10")
parser.add_argument("--vz", type=float, default=1.5, help="descent speed at touchdown [m/s]")
parser.add_argument("--dt", type=float, default=DEFAULT_DT, help="time step [s]")
args = parser.parse_args()

vehicle = ul.Vehicle.paper()
terrain = ul.parse_terrain(args.terrain)
adaptation = ul.adapt(vehicle, terrain)
q0 = adaptation.configuration(vehicle)
q0[2] += args.vz**2 / (2 * 9.81)  # free fall to the touchdown speed [m]
sim = Simulation(
    vehicle, terrain, ul.Physics.paper(), dt=args.dt, targets=adaptation.motor_targets(vehicle)
)
traj = sim.run(State(0.0, q0, np.zeros(vehicle.nv)), duration=1.0)

fn = traj.normal_force
touchdown = traj.touchdown_times  # located inside the step by the engine (NaN: never)
print(f"drop on {terrain.describe()} at {args.vz} m/s, dt = {args.dt:g} s")
if np.isfinite(touchdown).any():
    print(f"  touchdown at {np.nanmin(touchdown):.4f} s")
else:
    print("  no touchdown")
# the peaks: the supremum of each footpad's normal law over the run, kept by the engine at
# every sub-step (a logged sample would miss the Kelvin-Voigt jump at touchdown)
for leg in range(4):
    print(
        f"  leg {leg + 1}: peak normal force {traj.peak_normal_force[leg]:7.1f} N "
        f"at {traj.peak_normal_force_time[leg]:.4f} s"
    )
print(
    f"  final roll (paper) {traj.roll_deg[-1]:+.3f} deg, strokes {np.round(traj.stroke[-1], 4)} m"
)
print(f"  final total normal force {fn[-1].sum():.1f} N (m g = {vehicle.total_mass * 9.81:.1f} N)")
print(f"  energy balance error {np.abs(traj.energy_balance_error).max():.3g} J")
print(
    f"  {traj.meta['steps']} steps in {traj.meta['wall_time_s']:.2f} s "
    f"({1e6 * traj.meta['wall_time_s'] / traj.meta['steps']:.1f} us/step)"
)
