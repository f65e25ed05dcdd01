"""Robots beyond the paper's UAV: example-robot-data's quadrupeds on their own servos.

A URDF's actuated joints get PD servos (gains that hold the weight, the URDF's effort limit),
controllers address them by name, :meth:`Physics.for_vehicle` fits the contact to the robot,
and the meshes are found without ROS_PACKAGE_PATH. Skips without example-robot-data (the
``robots`` extra).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from uavland import physics as physics_module
from uavland.actuators import SERVO_SAG_RAD, ServoParams
from uavland.constants import STANDARD_GRAVITY
from uavland.controllers import StandingController
from uavland.errors import ModelError, ParameterError, PhysicsMismatchWarning
from uavland.gear import footpad_clearances, rest_on_terrain
from uavland.physics import Physics
from uavland.robots import quadruped_pose, quadruped_urdf
from uavland.simulation import ServoCommand, Simulation
from uavland.stability import stability_history
from uavland.terrain import Flat, Slope, Terrain
from uavland.trajectory import Trajectory
from uavland.vehicle.model import Vehicle

#: Solo's stable step is below the default 1e-4 s (its light feet on the fitted contact).
SOLO_DT = 5e-5  # [s]
ANYMAL_DT = 1e-4  # [s]
FOOT_RADIUS = 0.02  # [m]
#: The issue's requirement: the base within 5 mm of its nominal height after 2 s.
STAND_HEIGHT_TOL_M = 5e-3
#: At rest on level ground each foot carries m g / 4 to within the legs' asymmetry (solo's
#: centre of mass is 1e-4 m off its middle), so the depth is the chosen one to 1 %.
STATIC_PENETRATION_REL_TOL = 1e-2
#: After a landing a standing robot is upright: its base tilts with the ground (10 deg) and
#: no more than this beyond [deg].
TILT_MARGIN_DEG = 3.0


def _robot(name: str, **kwargs: object) -> Vehicle:
    try:
        path, feet = quadruped_urdf(name)
    except ModelError as exc:
        pytest.skip(str(exc))
    return Vehicle.from_urdf(path, feet, FOOT_RADIUS, **kwargs)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def solo() -> Vehicle:
    """Solo12 at its SRDF's "standing" pose (knees bent): the servos must hold it."""
    try:
        pose = quadruped_pose("solo12")
    except ModelError as exc:
        pytest.skip(str(exc))
    return _robot("solo12", pose=pose)


@pytest.fixture(scope="module")
def anymal() -> Vehicle:
    try:
        pose = quadruped_pose("anymal")
    except ModelError as exc:
        pytest.skip(str(exc))
    return _robot("anymal", pose=pose)


def _tilt_deg(traj: Trajectory, k: int = -1) -> float:
    """Angle between the base's z axis and the vertical [deg]."""
    x, y, z, w = traj.q[k, 3:7]
    rotation = pin.Quaternion(w, x, y, z).toRotationMatrix()
    return math.degrees(math.acos(min(1.0, float(rotation[2, 2]))))


# ---------------------------------------------------------------------------- servos
def test_every_actuated_joint_gets_a_servo_from_the_urdf(solo: Vehicle) -> None:
    assert solo.servo_joint_names == solo.joint_names  # all 12 revolute joints, in order
    height = float(np.mean(np.linalg.norm(solo.footpad_soles_body(), axis=1)))
    load = solo.total_mass * STANDARD_GRAVITY * height / 4
    for params in solo.servos.values():
        assert params is not None
        assert params.torque_limit == 1000.0  # solo12.urdf's <limit effort="1000">
        assert params.kp == pytest.approx(load / SERVO_SAG_RAD, rel=1e-12)
    sim = Simulation(solo, Flat(), Physics.for_vehicle(solo), dt=SOLO_DT)
    assert sim.servo_joint_names == solo.servo_joint_names
    targets = dict(zip(sim.servo_joint_names, sim.servo_targets(), strict=True))
    assert targets["FL_KFE"] == pytest.approx(quadruped_pose("solo12")["FL_KFE"])


def test_the_paper_uav_keeps_its_motor_servos_and_passive_ankles(paper_vehicle: Vehicle) -> None:
    names = paper_vehicle.servo_joint_names
    assert len(names) == 12 and not any(n.endswith("ankle") for n in names)
    assert all(p is None for p in paper_vehicle.servos.values())  # Physics.servo drives them


def test_servos_given_by_name_and_passive_joints(solo: Vehicle) -> None:
    path, feet = quadruped_urdf("solo12")
    mine = ServoParams(kp=50.0, kd=0.5, torque_limit=2.7)
    robot = Vehicle.from_urdf(path, feet, FOOT_RADIUS, servos={"FL_KFE": mine}, passive=["HR_HAA"])
    assert robot.servos["FL_KFE"] == mine
    assert "HR_HAA" not in robot.servo_joint_names and len(robot.servo_joint_names) == 11
    sim = Simulation(robot, Flat(), Physics.for_vehicle(robot), dt=SOLO_DT)
    k = sim.servo_joint_names.index("FL_KFE")
    assert (sim.servo_kp[k], sim.servo_kd[k], sim.servo_torque_limit[k]) == (50.0, 0.5, 2.7)


def test_locked_servos_lock_every_joint_of_a_urdf_robot(solo: Vehicle) -> None:
    physics = Physics.for_vehicle(solo, servo=ServoParams(mode="locked"))
    sim = Simulation(solo, Flat(), physics, dt=SOLO_DT)
    assert sim.model.nq == 7 and sim.servo_joint_names == ()


def test_solo12_stands_on_its_servos_for_2_s(solo: Vehicle) -> None:
    q = rest_on_terrain(solo, Flat())
    physics = Physics.for_vehicle(solo)
    sim = Simulation(solo, Flat(), physics, dt=SOLO_DT)
    traj = sim.run((q, np.zeros(solo.nv)), 2.0, log_rate=100.0)
    # the nominal height: resting on the ground at the static penetration
    nominal = q[2] - physics_module.DEFAULT_STATIC_PENETRATION_M
    assert abs(traj.q[-1, 2] - nominal) < STAND_HEIGHT_TOL_M
    assert np.all(traj.normal_force[-1] > 0.2 * solo.total_mass * STANDARD_GRAVITY)


def test_a_standing_controller_holds_solo_tighter_than_its_servos(solo: Vehicle) -> None:
    q = rest_on_terrain(solo, Flat())
    physics = Physics.for_vehicle(solo)
    sim = Simulation(solo, Flat(), physics, dt=SOLO_DT)
    nominal = q[2] - physics_module.DEFAULT_STATIC_PENETRATION_M
    servo_only = sim.run((q, np.zeros(solo.nv)), 1.0, log_rate=100.0)
    held = sim.run((q, np.zeros(solo.nv)), 1.0, log_rate=100.0, controller=StandingController())
    sag_servo = abs(servo_only.q[-1, 2] - nominal)
    sag_held = abs(held.q[-1, 2] - nominal)
    assert sag_held < 0.2 * sag_servo  # the weight fed forward: no torque / kp sag


def _on_slope(vehicle: Vehicle, terrain: Terrain, aligned: bool, drop: float) -> np.ndarray:
    """The vehicle above the slope by ``drop`` [m]: level, or parallel to the ground."""
    q = vehicle.nominal_configuration()
    if aligned:
        # the base turned by the slope's angle about the horizontal line across it
        assert isinstance(terrain, Slope)
        u = math.radians(terrain.direction_deg)
        axis = np.array([math.sin(u), -math.cos(u), 0.0])
        quat = pin.Quaternion(pin.exp3(axis * math.radians(terrain.angle_deg)))
        q[3:7] = (quat.x, quat.y, quat.z, quat.w)
    q[2] = 1.0
    q[2] -= float(np.min(footpad_clearances(vehicle, terrain, q))) - drop
    return q


@pytest.mark.parametrize(
    ("direction_deg", "aligned"),
    [(0.0, False), (90.0, True)],
    ids=["up-the-slope-level", "across-the-slope-parallel"],
)
def test_anymal_lands_on_a_10_deg_slope_and_stays_up(
    anymal: Vehicle, direction_deg: float, aligned: bool
) -> None:
    slope = Slope(angle_deg=10.0, direction_deg=direction_deg)
    q = _on_slope(anymal, slope, aligned, drop=0.02)
    sim = Simulation(anymal, slope, Physics.for_vehicle(anymal), dt=ANYMAL_DT)
    traj = sim.run((q, np.zeros(anymal.nv)), 1.5, log_rate=100.0, controller=StandingController())
    history = stability_history(
        traj.time, traj.footpad_positions, traj.com, traj.normal_force > 0.0
    )
    assert history.d_min[-1] > 0.05  # [m] the centre of mass well inside the four feet
    assert abs(_tilt_deg(traj) - 10.0) < TILT_MARGIN_DEG
    assert np.all(traj.normal_force[-1] > 0.0)
    assert float(np.max(np.abs(traj.v[-1]))) < 0.05  # [m/s, rad/s] at rest


# ---------------------------------------------------------------------------- by name
def test_a_controller_commands_joints_by_name(solo: Vehicle) -> None:
    """In flight without gravity, a target given by name is followed; the others hold."""
    q0 = solo.nominal_configuration()
    q0[2] = 1.0
    sim = Simulation(solo, Flat(), Physics(gravity=0.0), dt=SOLO_DT)
    traj = sim.run(
        (q0, np.zeros(solo.nv)),
        0.3,
        controller=lambda t, q, v: ServoCommand(targets={"FL_KFE": -1.0}),
        control_rate=100.0,
    )
    final = solo.joint_positions(traj.q[-1])
    assert final["FL_KFE"] == pytest.approx(-1.0, abs=1e-4)
    assert final["FR_KFE"] == pytest.approx(q0[7 + solo.joint_names.index("FR_KFE")], abs=1e-4)
    logged = dict(zip(traj.meta["servo_joints"], traj.servo_target[-1], strict=True))
    assert logged["FL_KFE"] == -1.0


def test_a_command_by_name_equals_the_array_form(paper_vehicle: Vehicle) -> None:
    sim = Simulation(paper_vehicle, Flat(), Physics(gravity=0.0))
    q0 = paper_vehicle.nominal_configuration()
    q0[2] += 1.0
    start = (q0, np.zeros(paper_vehicle.nv))
    array = np.zeros(len(sim.servo_joint_names))
    array[sim.servo_joint_names.index("leg2_knee")] = 2.0  # [N m]
    by_array = sim.run(start, 0.05, controller=lambda t, q, v: ServoCommand(torques=array))
    by_name = sim.run(
        start, 0.05, controller=lambda t, q, v: ServoCommand(torques={"leg2_knee": 2.0})
    )
    np.testing.assert_array_equal(by_array.q, by_name.q)


def test_unknown_joint_names_are_refused_by_name(solo: Vehicle) -> None:
    path, feet = quadruped_urdf("solo12")
    for kwargs in (
        {"servos": {"FL_KNEE": ServoParams()}},
        {"passive": ["FL_KNEE"]},
        {"pose": {"FL_KNEE": 0.1}},
    ):
        with pytest.raises(ParameterError, match="FL_KNEE"):
            Vehicle.from_urdf(path, feet, FOOT_RADIUS, **kwargs)  # type: ignore[arg-type]
    physics = Physics.for_vehicle(solo)
    with pytest.raises(ParameterError, match="FL_KNEE"):
        Simulation(solo, Flat(), physics, dt=SOLO_DT, targets={"FL_KNEE": 0.1})
    sim = Simulation(solo, Flat(), physics, dt=SOLO_DT)
    q0 = rest_on_terrain(solo, Flat())
    with pytest.raises(ParameterError, match="'FL_KNEE', 'XX'"):
        sim.run(
            (q0, np.zeros(solo.nv)),
            0.01,
            controller=lambda t, q, v: ServoCommand(targets={"FL_KNEE": 0.0, "XX": 1.0}),
        )
    with pytest.raises(ParameterError, match="FL_KNEE"):
        sim.run((q0, np.zeros(solo.nv)), 0.01, controller=StandingController({"FL_KNEE": 0.0}))
    with pytest.raises(ParameterError, match="FL_KNEE"):
        solo.joint_velocities(np.zeros(solo.nv), ["FL_KNEE"])


# ---------------------------------------------------------------------------- physics
@pytest.mark.parametrize("penetration", [5e-4, 2e-3])
def test_for_vehicle_gives_the_chosen_static_penetration(solo: Vehicle, penetration: float) -> None:
    physics = Physics.for_vehicle(solo, static_penetration=penetration)
    q = rest_on_terrain(solo, Flat())
    sim = Simulation(solo, Flat(), physics, dt=SOLO_DT)
    traj = sim.run((q, np.zeros(solo.nv)), 1.0, log_rate=100.0, controller=StandingController())
    depth = traj.penetration[-1]
    np.testing.assert_allclose(depth, penetration, rtol=STATIC_PENETRATION_REL_TOL)


def test_for_vehicle_formulas(solo: Vehicle) -> None:
    physics = Physics.for_vehicle(solo, static_penetration=1e-3, damping_ratio=0.5, mu=0.6)
    share = solo.total_mass * STANDARD_GRAVITY / 4
    assert physics.contact.stiffness == pytest.approx(share / 1e-3**1.5, rel=1e-12)
    m_eff = physics_module.footpad_effective_mass(solo)
    assert physics.contact.damping == pytest.approx(2 * 0.5 * math.sqrt(1.5 * share / 1e-3 * m_eff))
    assert (physics.friction.mu_s, physics.friction.mu_m) == pytest.approx((0.6, 0.45))
    with pytest.raises(ParameterError, match="static_penetration"):
        Physics.for_vehicle(solo, static_penetration=0.0)


def test_the_uavs_physics_on_another_mass_warns_once(
    solo: Vehicle, paper_vehicle: Vehicle, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(physics_module, "_warned", set())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        Simulation(solo, Flat(), dt=SOLO_DT)  # Physics.paper() by default
        Simulation(solo, Flat(), Physics.paper(), dt=SOLO_DT)
        Simulation(paper_vehicle, Flat(), Physics.paper())  # its own mass: silent
        Simulation(solo, Flat(), Physics.for_vehicle(solo), dt=SOLO_DT)  # fitted: silent
    mismatch = [w for w in caught if issubclass(w.category, PhysicsMismatchWarning)]
    assert len(mismatch) == 1
    assert "Physics.for_vehicle" in str(mismatch[0].message)
    assert "2.5 kg" in str(mismatch[0].message)
    assert mismatch[0].filename == __file__  # points at the caller's line


# ---------------------------------------------------------------------------- meshes
@pytest.mark.parametrize("name", ["solo12", "anymal"])
def test_package_dirs_find_the_meshes(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    robot = _robot(name)
    assert robot.package_dirs  # example-robot-data's share folder, by default
    visual = pin.buildGeomFromUrdfString(
        robot.model, robot.urdf_text, pin.GeometryType.VISUAL, package_dirs=list(robot.package_dirs)
    )
    # primitives (anymal's boxes, cylinders) have no file; the meshes are found as files
    meshes = [Path(g.meshPath) for g in visual.geometryObjects]
    meshes = [m for m in meshes if m.suffix.lower() in (".stl", ".dae", ".obj")]
    assert meshes and all(m.is_file() for m in meshes)
    pytest.importorskip("meshcat")
    from uavland.viz.meshcat import Replay

    q = rest_on_terrain(robot, Flat())
    sim = Simulation(robot, Flat(), Physics.for_vehicle(robot), dt=SOLO_DT)
    traj = sim.run((q, np.zeros(robot.nv)), 0.002)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # a mesh not found would warn
        replay = Replay(traj, robot, Flat())
    assert replay.visual_model.ngeoms == visual.ngeoms
