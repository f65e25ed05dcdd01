"""The Gymnasium landing environment: the checker, determinism, termination, the vector API."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from uavland.envs import ENV_ID, LandingEnv, LandingReward  # noqa: E402
from uavland.errors import ParameterError  # noqa: E402

#: Short episodes keep the file fast: the paper's UAV settles or overturns within 0.5 s in the
#: cases below, and 0.6 s is 60 steps at 100 Hz.
TIME_LIMIT_S = 0.6


def run_episode(env: LandingEnv, seed: int, policy_seed: int = 0) -> tuple[list, list, dict]:
    """Observations and rewards of one episode under a seeded random policy."""
    env.action_space.seed(policy_seed)
    obs, info = env.reset(seed=seed)
    observations, rewards = [obs], []
    while True:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            return observations, rewards, info


def test_check_env_passes() -> None:
    env = LandingEnv(time_limit=TIME_LIMIT_S)
    check_env(env, skip_render_check=True)


def test_check_env_passes_in_torque_mode() -> None:
    check_env(LandingEnv(action_mode="torques", time_limit=0.1), skip_render_check=True)


def test_an_episode_is_deterministic_for_a_seed() -> None:
    env = LandingEnv(time_limit=TIME_LIMIT_S)
    first = run_episode(env, seed=7)
    again = run_episode(LandingEnv(time_limit=TIME_LIMIT_S), seed=7)
    assert len(first[0]) == len(again[0])
    for a, b in zip(first[0], again[0], strict=True):
        np.testing.assert_array_equal(a, b)
    assert first[1] == again[1]
    assert first[2] == again[2]
    # a different seed draws a different landing; the same seed again, the same episode
    other = env.reset(seed=8)[1]
    assert (other["vz_mps"], other["vy_mps"]) != (first[2]["vz_mps"], first[2]["vy_mps"])
    third = run_episode(env, seed=7)
    assert third[1] == first[1]
    np.testing.assert_array_equal(np.array(third[0]), np.array(first[0]))


def test_observations_stay_in_the_space_and_match_the_draw() -> None:
    env = LandingEnv(time_limit=0.1, terrains=("slope",), slope_range_deg=(12.0, 12.0))
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert info["terrain"] == "slope" and info["slope_deg"] == pytest.approx(12.0)
    assert obs[-2] == pytest.approx(np.radians(12.0))
    assert obs[7:10] == pytest.approx([0.0, info["vy_mps"], -info["vz_mps"]], abs=1e-6)
    obs, *_ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    assert env.observation_space.contains(obs)
    assert np.all(obs[37:41] > 0.0)  # all four footpads carry load 10 ms after touchdown


def test_a_fast_sideways_landing_overturns() -> None:
    env = LandingEnv(
        time_limit=TIME_LIMIT_S,
        terrains=("slope",),
        slope_range_deg=(10.0, 10.0),
        vz_range=(1.5, 1.5),
        vy_range=(5.0, 5.0),
    )
    observations, rewards, info = run_episode(env, seed=0)
    assert info["outcome"] == "overturned"
    assert info["stability_distance_m"] < 0.0
    assert observations[-1][41] < 0.0
    assert rewards[-1] < -LandingReward().overturn_penalty
    assert info["time_s"] < TIME_LIMIT_S
    with pytest.raises(ParameterError, match="reset"):
        env.step(np.zeros(12, dtype=np.float32))


def test_a_gentle_landing_settles_with_the_bonus() -> None:
    env = LandingEnv(
        time_limit=TIME_LIMIT_S, terrains=("flat",), vz_range=(1.0, 1.0), vy_range=(0.0, 0.0)
    )
    obs, _ = env.reset(seed=0)
    total, weights = 0.0, LandingReward()
    while True:
        obs, reward, terminated, truncated, info = env.step(np.zeros(12, dtype=np.float32))
        total += reward
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert info["outcome"] == "settled"
    assert reward > 0.0  # the step that settles carries the bonus
    # the return telescopes: bonus - peak load per weight - relative stability loss
    weight = env.vehicle.total_mass * 9.81
    expected = (
        weights.stable_bonus
        - weights.peak_load * info["peak_normal_force_n"] / weight
        - weights.stability_loss * max(0.0, 1.0 - info["min_stability_distance_m"] / env._distance0)
    )
    assert total == pytest.approx(expected, rel=1e-2, abs=1e-6)


# Seeds whose draw is a step terrain (0.065, 0.078 and 0.062 m high) and whose random servo
# targets swing a footpad into the riser: with the riser a contact surface they land (before,
# the footpad found the ground 6 to 8 cm higher from one step to the next and diverged).
RISER_SEEDS = [2, 4, 7]


@pytest.mark.parametrize("seed", RISER_SEEDS)
def test_random_servo_targets_on_a_step_do_not_diverge(seed: int) -> None:
    env = LandingEnv()
    env.reset(seed=seed)
    assert env._setting["terrain"] == "step"
    rng = np.random.default_rng(seed)
    info: dict = {}
    for _ in range(env.n_steps_limit):
        _, _, terminated, truncated, info = env.step(rng.uniform(-1.0, 1.0, env.n_servos))
        if terminated or truncated:
            break
    assert info["outcome"] != "diverged"


def test_the_time_limit_truncates() -> None:
    env = LandingEnv(time_limit=0.05, terrains=("flat",), vy_range=(1.0, 1.0))
    env.reset(seed=1)
    flags = [env.step(np.zeros(12, dtype=np.float32))[2:4] for _ in range(5)]
    assert flags[-1] == (False, True) and all(f == (False, False) for f in flags[:-1])


def test_the_vector_api_steps_two_envs() -> None:
    envs = gym.vector.SyncVectorEnv([lambda: LandingEnv(time_limit=0.1) for _ in range(2)])
    obs, info = envs.reset(seed=[1, 2])
    assert obs.shape == (2, 44)
    for _ in range(3):
        obs, rewards, terminated, truncated, info = envs.step(envs.action_space.sample())
    assert obs.shape == (2, 44) and rewards.shape == (2,)
    assert not np.array_equal(obs[0], obs[1])
    envs.close()


def test_registered_for_make() -> None:
    env = gym.make(ENV_ID, time_limit=0.05)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (44,)
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"action_mode": "velocity"}, "action_mode"),
        ({"control_rate": 0.0}, "control_rate"),
        ({"control_rate": 300.0}, "control_rate"),  # not a whole number of 1e-4 s steps
        ({"time_limit": -1.0}, "time_limit"),
        ({"time_limit": 0.001}, "time_limit"),  # shorter than one control period
        ({"max_target_offset": float("nan")}, "max_target_offset"),
        ({"max_torque": 0.0}, "max_torque"),
        ({"terrains": ("moon",)}, "terrains"),
        ({"terrains": ()}, "terrains"),
        ({"slope_range_deg": (10.0, 5.0)}, "slope_range_deg"),
        ({"step_range_m": (0.0, 1.0)}, "step_range_m"),
        ({"vz_range": 1.5}, "vz_range"),
        ({"vy_range": (-9.0, 0.0)}, "vy_range"),
        ({"start": "hover"}, "start"),
        ({"render_mode": "human"}, "render_mode"),
        ({"reward": {"stable_bonus": 1.0}}, "reward"),
        ({"dt": 0.1}, "dt"),
    ],
)
def test_bad_arguments_raise_parameter_error(kwargs: dict, field: str) -> None:
    with pytest.raises(ParameterError) as caught:
        LandingEnv(**kwargs)
    assert caught.value.field == field


def test_bad_reward_weights_and_actions_raise_parameter_error() -> None:
    with pytest.raises(ParameterError, match="peak_load"):
        LandingReward(peak_load=-1.0)
    env = LandingEnv(time_limit=0.1)
    with pytest.raises(ParameterError, match="reset"):
        env.step(np.zeros(12, dtype=np.float32))
    env.reset(seed=0)
    with pytest.raises(ParameterError, match="action"):
        env.step(np.zeros(3, dtype=np.float32))
    with pytest.raises(ParameterError, match="action"):
        env.step(np.full(12, np.nan, dtype=np.float32))


def test_the_docs_example_runs(capsys: pytest.CaptureFixture[str]) -> None:
    """docs/env.rst's first code block, as written."""
    text = (Path(__file__).resolve().parents[2] / "docs" / "env.rst").read_text()
    block = text.split(".. code-block:: python\n", 1)[1]
    lines = []
    for line in block.splitlines()[1:]:
        if line and not line.startswith("   "):
            break
        lines.append(line[3:])
    exec(compile("\n".join(lines), "docs/env.rst", "exec"), {})
    assert capsys.readouterr().out.split()[0] in ("settled", "overturned", "landing")


MISSING_GYMNASIUM = """
import sys
sys.modules["gymnasium"] = None  # as if it were not installed
import uavland
assert "gymnasium" not in [m for m in sys.modules if sys.modules[m] is not None]
try:
    import uavland.envs
except uavland.ParameterError as exc:
    print(exc)
"""


def test_without_gymnasium_the_import_says_what_to_install() -> None:
    done = subprocess.run(
        [sys.executable, "-c", MISSING_GYMNASIUM], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert "pip install 'uavland[rl]'" in done.stdout
