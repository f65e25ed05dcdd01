"""The Gymnasium landing environment: a random policy against two scripted ones.

``uavland.envs.LandingEnv`` (the ``rl`` extra: ``pip install 'uavland[rl]'``) lands the
paper's UAV from touchdown on a terrain and with a touchdown velocity drawn from the seed; the
policy commands the twelve motor servos at 100 Hz. Nothing is trained here: the script runs,
on the same seeded landings,

* a random policy (uniform servo target offsets, up to 0.2 rad),
* the plain servos (zero offsets: the gear holds its adapted pose, as in ``uavland drop``),
* a scripted damper (torque mode: a viscous torque -c qdot on each knee servo, as in
  examples/active_damping.py),

and prints each episode's outcome and return (docs/env.rst explains the reward).

Run: ``python examples/landing_env.py [--episodes 3] [--seed 0]``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np

from uavland.envs import LandingEnv

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--episodes", type=int, default=3, help="episodes per policy")
parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
parser.add_argument("--damping", type=float, default=20.0, help="knee damping [N m s/rad]")
args = parser.parse_args()

Policy = Callable[[np.ndarray], np.ndarray]


def run(env: LandingEnv, policy: Policy, label: str) -> None:
    returns = []
    for episode in range(args.episodes):
        obs, info = env.reset(seed=args.seed + episode)
        total, steps = 0.0, 0
        while True:
            obs, reward, terminated, truncated, info = env.step(policy(obs))
            total, steps = total + reward, steps + 1
            if terminated or truncated:
                break
        returns.append(total)
        where = info["terrain"] + (
            f" {info['slope_deg']:.1f} deg"
            if info["terrain"] == "slope"
            else f" {info['step_height_m']:.3f} m"
            if info["terrain"] == "step"
            else ""
        )
        print(
            f"  {label:<14} seed {args.seed + episode}: {where:<15} vz {info['vz_mps']:.2f} m/s, "
            f"vy {info['vy_mps']:+.2f} m/s -> {info['outcome']:<10} at {info['time_s']:.2f} s, "
            f"peak {info['peak_normal_force_n']:6.0f} N, return {total:+7.3f}"
        )
    print(f"  {label:<14} mean return {np.mean(returns):+.3f}")


targets = LandingEnv()  # actions: servo target offsets
targets.action_space.seed(args.seed)
run(targets, lambda obs: targets.action_space.sample(), "random")
run(targets, lambda obs: np.zeros(targets.action_space.shape, np.float32), "plain servos")

torques = LandingEnv(action_mode="torques")  # actions: feedforward torques / max_torque
torques.reset(seed=args.seed)
ns = len(torques.servo_joint_names)
knees = np.array([name.endswith("knee") for name in torques.servo_joint_names])


def damper(obs: np.ndarray) -> np.ndarray:
    rates = obs[13 + ns : 13 + 2 * ns]  # servo angular velocities [rad/s]
    torque = np.where(knees, -args.damping * rates, 0.0)  # [N m]
    return np.clip(torque / torques.max_torque, -1.0, 1.0).astype(np.float32)


run(torques, damper, "knee damper")
