"""Landing controllers: Simulation.run(controller=...) commanding the servos during a run."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from uavland import ServoCommand, Simulation
from uavland.actuators import ServoParams
from uavland.errors import ParameterError
from uavland.gear import adapt
from uavland.physics import Physics
from uavland.terrain import Flat
from uavland.trajectory import Trajectory
from uavland.vehicle.model import Vehicle

KP = ServoParams().kp  # [N m/rad]
FEEDFORWARD_NM = 3.0
# Static equilibrium in flight without gravity: kp (target - q) + ff = 0, so the joint sits
# ff / kp = 1e-3 rad off its target. After 0.5 s the servo transient (time constant of order
# kd / kp = 10 ms, times the joint's effective inertia ratio) is gone to well below 1 %.
EQUILIBRIUM_REL_TOL = 1e-2
# A target step of 0.1 rad, same settling: followed to 1e-5 rad.
TARGET_TOL_RAD = 1e-5


@pytest.fixture(scope="module")
def floating(paper_vehicle: Vehicle) -> tuple[Simulation, np.ndarray]:
    """The paper's UAV 1 m above flat ground without gravity: no contact, no external load."""
    adaptation = adapt(paper_vehicle, Flat())
    q0 = adaptation.configuration(paper_vehicle)
    q0[2] += 1.0
    sim = Simulation(
        paper_vehicle,
        Flat(),
        Physics(gravity=0.0),
        targets=adaptation.motor_targets(paper_vehicle),
    )
    return sim, q0


def _servo_q(sim: Simulation, traj: Trajectory) -> np.ndarray:
    model = sim.vehicle.model
    idx = [model.joints[model.getJointId(n)].idx_q for n in sim.servo_joint_names]
    return np.asarray(traj.q[:, idx])


def test_feedforward_torque_offsets_the_joint_by_ff_over_kp(
    floating: tuple[Simulation, np.ndarray],
) -> None:
    sim, q0 = floating
    ff = np.zeros(len(sim.servo_joint_names))
    ff[1] = FEEDFORWARD_NM
    traj = sim.run(
        (q0, np.zeros(sim.vehicle.nv)), 0.5, controller=lambda t, q, v: ServoCommand(torques=ff)
    )
    offset = _servo_q(sim, traj)[-1] - np.asarray(traj.servo_target[-1])
    assert offset[1] == pytest.approx(FEEDFORWARD_NM / KP, rel=EQUILIBRIUM_REL_TOL)
    # the other joints stay on target, and every servo torque vanishes at equilibrium
    assert np.max(np.abs(np.delete(offset, 1))) < EQUILIBRIUM_REL_TOL * FEEDFORWARD_NM / KP
    assert np.max(np.abs(traj.servo_torque[-1])) < EQUILIBRIUM_REL_TOL * FEEDFORWARD_NM
    # The servo work (which includes the feedforward) keeps the energy budget closed, to the
    # integrator's first-order error: of order omega dt of the work done, omega = sqrt(kp / I)
    # about 250 rad/s for a leg joint, so omega dt = 0.05 at dt = 2e-4 (0.5 % seen).
    work = FEEDFORWARD_NM**2 / KP  # [J], ff times its offset ff / kp
    assert np.max(np.abs(traj.energy_balance_error)) < 0.05 * work


def test_new_targets_are_followed(floating: tuple[Simulation, np.ndarray]) -> None:
    sim, q0 = floating
    base = sim.servo_targets()
    wanted = base.copy()
    wanted[0] += 0.1  # [rad]
    traj = sim.run(
        (q0, np.zeros(sim.vehicle.nv)),
        0.5,
        controller=lambda t, q, v: wanted if t >= 0.1 else None,
    )
    joint = _servo_q(sim, traj)[:, 0]
    before = traj.time < 0.1
    assert np.max(np.abs(joint[before] - base[0])) < TARGET_TOL_RAD
    assert abs(joint[-1] - wanted[0]) < TARGET_TOL_RAD
    np.testing.assert_array_equal(traj.servo_target[-1], wanted)
    np.testing.assert_array_equal(traj.servo_target[0], base)


def test_the_controller_is_called_at_its_rate_with_read_only_state(
    floating: tuple[Simulation, np.ndarray],
) -> None:
    sim, q0 = floating
    calls: list[float] = []

    def controller(t: float, q: np.ndarray, v: np.ndarray) -> None:
        assert not q.flags.writeable and not v.flags.writeable
        assert q.shape == (sim.vehicle.nq,) and v.shape == (sim.vehicle.nv,)
        calls.append(t)

    sim.run((q0, np.zeros(sim.vehicle.nv)), 0.1, controller=controller, control_rate=500.0)
    # every 2 ms from the first step; the last sample (t = 0.1 s) ends the run
    np.testing.assert_allclose(calls, np.arange(50) * 0.002, atol=1e-12)


def test_every_run_starts_from_the_simulation_targets(
    floating: tuple[Simulation, np.ndarray],
) -> None:
    sim, q0 = floating
    state = (q0, np.zeros(sim.vehicle.nv))
    plain = sim.run(state, 0.05)
    wanted = sim.servo_targets() + 0.05
    sim.run(state, 0.05, controller=lambda t, q, v: ServoCommand(wanted, np.ones(wanted.size)))
    again = sim.run(state, 0.05)
    np.testing.assert_array_equal(again.q, plain.q)
    np.testing.assert_array_equal(again.servo_target, plain.servo_target)


def test_both_dynamics_paths_agree_under_control(paper_vehicle: Vehicle) -> None:
    adaptation = adapt(paper_vehicle, Flat())
    q0 = adaptation.configuration(paper_vehicle)
    q0[2] += 0.05  # a short drop onto the ground

    def controller(t: float, q: np.ndarray, v: np.ndarray) -> ServoCommand:
        ff = np.full(12, 2.0 * np.sin(40.0 * t))
        return ServoCommand(torques=ff)

    runs = []
    for dynamics in ("compiled", "pinocchio"):
        sim = Simulation(
            paper_vehicle,
            Flat(),
            Physics.paper(),
            targets=adaptation.motor_targets(paper_vehicle),
            dynamics=dynamics,
        )
        runs.append(sim.run((q0, np.zeros(paper_vehicle.nv)), 0.3, controller=controller))
    assert np.max(np.abs(runs[0].q - runs[1].q)) < 1e-8  # as tests/unit/test_aba.py's RUN_TOL
    assert np.max(np.abs(runs[0].servo_torque - runs[1].servo_torque)) < 1e-6  # [N m]


@pytest.mark.parametrize(
    ("command", "match"),
    [
        (np.zeros(3), r"targets of shape \(3,\)"),
        (ServoCommand(torques=np.zeros(13)), r"torques of shape \(13,\)"),
        (np.full(12, np.nan), "non-finite targets"),
    ],
)
def test_bad_commands_are_refused(
    floating: tuple[Simulation, np.ndarray], command: Any, match: str
) -> None:
    sim, q0 = floating
    with pytest.raises(ParameterError, match=match):
        sim.run((q0, np.zeros(sim.vehicle.nv)), 0.01, controller=lambda t, q, v: command)


def test_bad_controller_arguments_are_refused(floating: tuple[Simulation, np.ndarray]) -> None:
    sim, q0 = floating
    state = (q0, np.zeros(sim.vehicle.nv))
    with pytest.raises(ParameterError, match="callable"):
        sim.run(state, 0.01, controller="pid")  # type: ignore[arg-type]
    for rate in (0.0, -5.0, float("nan")):
        with pytest.raises(ParameterError, match="control_rate"):
            sim.run(state, 0.01, controller=lambda t, q, v: None, control_rate=rate)


def test_locked_motors_take_no_commands(paper_vehicle: Vehicle) -> None:
    adaptation = adapt(paper_vehicle, Flat())
    q0 = adaptation.configuration(paper_vehicle)
    q0[2] += 0.01
    sim = Simulation(paper_vehicle, Flat(), Physics(servo=ServoParams(mode="locked")))
    with pytest.raises(ParameterError, match="no servos"):
        sim.run((q0, np.zeros(paper_vehicle.nv)), 0.01, controller=lambda t, q, v: None)


def test_servo_logs_survive_save_and_load(
    floating: tuple[Simulation, np.ndarray], tmp_path: Path
) -> None:
    sim, q0 = floating
    traj = sim.run((q0, np.zeros(sim.vehicle.nv)), 0.02)
    assert traj.servo_torque.shape == (len(traj), 12) == traj.servo_target.shape
    assert traj.meta["servo_joints"] == list(sim.servo_joint_names)
    loaded = Trajectory.load(traj.save(tmp_path / "run.npz"))
    np.testing.assert_array_equal(loaded.servo_torque, traj.servo_torque)
    np.testing.assert_array_equal(loaded.servo_target, traj.servo_target)
