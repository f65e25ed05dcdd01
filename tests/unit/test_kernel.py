"""Unit tests of uavland.kernel: the compiled step kernel against the Pinocchio it replaces.

The kernel reads its model from the flat arrays a :class:`~uavland.simulation.Simulation`
packs (copies from ``Simulation.engine_arrays()``; offsets in the header slots
``uavland.layout.Header``). Its points of interest are the contact frames first, then the upper and
lower attachment frame of each absorber.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from uavland import aba as compiled
from uavland import kernel
from uavland.gear import adapt
from uavland.layout import ContactOut, Header
from uavland.physics import Physics
from uavland.simulation import Simulation
from uavland.terrain import Compound, Flat, Heightfield, Slope, Step, Terrain
from uavland.vehicle.model import Vehicle

RNG_SEED = 20240612
N_STATES = 25

# Placements, point velocities and Jacobians: the kernel and Pinocchio compose the same
# dozen-odd rotations and translations of O(1) numbers in a different order, so they agree to a
# few ulp of the O(1 m) coordinates (1.3e-15 seen); 1e-12 is the bound asked for.
KINEMATICS_TOL = 1e-12
# J^T f against Pinocchio's Jacobians, relative to max |tau| (forces of O(100 N) on lever arms
# of O(1 m) summed over 12 points): a few ulp of the largest term (5e-16 seen); 1e-10 asked.
GENERALIZED_FORCE_REL_TOL = 1e-10
# integrate_freeflyer against pin.integrate: the same SE(3) exponential; the kernel switches
# to Taylor series below |w dt| = 1e-6 where their truncation error is < 1e-18 (2.2e-16 seen).
INTEGRATE_TOL = 1e-12


def rng(offset: int = 0) -> np.random.Generator:
    return np.random.default_rng(RNG_SEED + offset)


def _model_case(name: str, assets: Path, request: pytest.FixtureRequest) -> Vehicle:
    if name == "paper":
        return request.getfixturevalue("paper_vehicle")
    if name == "ball":
        return Vehicle.from_urdf(assets / "ball.urdf", ["ball_contact"], 0.05)
    if name == "every_joint":
        return request.getfixturevalue("every_joint_vehicle")
    return Vehicle.from_urdf(
        assets / "quad_box.urdf", ["foot_fl", "foot_fr", "foot_hl", "foot_hr"], 0.01
    )


@pytest.fixture(scope="module", params=["paper", "ball", "quad_box", "every_joint"])
def case(request: pytest.FixtureRequest, assets: Path) -> tuple[Vehicle, Simulation]:
    vehicle = _model_case(request.param, assets, request)
    return vehicle, Simulation(vehicle, Flat(), Physics(), warn_stable_step=False)


def _point_frames(vehicle: Vehicle, sim: Simulation) -> list[int]:
    """Frame ids (in sim.model) of the kernel's points, in the kernel's order."""
    ids = [f.frame_id for f in vehicle.footpads]
    for a in vehicle.absorbers:
        ids += [a.upper_frame_id, a.lower_frame_id]
    return [int(sim.model.getFrameId(vehicle.model.frames[i].name)) for i in ids]


def _random_state(model: pin.Model, r: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Random base position and unit quaternion, joints within their limits, random v."""
    q = pin.neutral(model)
    q[:3] = r.uniform(-2.0, 2.0, 3)
    quat = r.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    if model.nq > 7:
        q[7:] = r.uniform(model.lowerPositionLimit[7:], model.upperPositionLimit[7:])
    v = r.normal(size=model.nv) * 2.0
    return q, v


def test_placements_and_point_velocities_match_pinocchio(
    case: tuple[Vehicle, Simulation],
) -> None:
    vehicle, sim = case
    engine = sim.engine_arrays()
    model = sim.model
    data = model.createData()
    nj = model.njoints
    frames = _point_frames(vehicle, sim)
    r = rng(1)
    for _ in range(N_STATES):
        q, v = _random_state(model, r)
        kernel.kinematics(q, v, *engine.arrays)
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        rot = engine.block(Header.W_JOINT_ROT, 9 * nj).reshape(nj, 3, 3)
        pos = engine.block(Header.W_JOINT_POS, 3 * nj).reshape(nj, 3)
        for j in range(nj):
            np.testing.assert_allclose(rot[j], data.oMi[j].rotation, rtol=0, atol=KINEMATICS_TOL)
            np.testing.assert_allclose(pos[j], data.oMi[j].translation, rtol=0, atol=KINEMATICS_TOL)
        npt = len(frames)
        ptpos = engine.block(Header.W_POINT_POS, 3 * npt).reshape(npt, 3)
        ptvel = engine.block(Header.W_POINT_VEL, 3 * npt).reshape(npt, 3)
        for i, fid in enumerate(frames):
            np.testing.assert_allclose(
                ptpos[i], data.oMf[fid].translation, rtol=0, atol=KINEMATICS_TOL
            )
            expected = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
            np.testing.assert_allclose(ptvel[i], expected, rtol=0, atol=KINEMATICS_TOL)


def test_footpad_frames_match_frames_forward_kinematics(
    case: tuple[Vehicle, Simulation],
) -> None:
    # The same check through the public path: Vehicle.footpad_positions uses
    # pin.framesForwardKinematics on the vehicle's own model.
    vehicle, sim = case
    engine = sim.engine_arrays()
    r = rng(2)
    for _ in range(5):
        q, v = _random_state(sim.model, r)
        kernel.kinematics(q, v, *engine.arrays)
        centres = engine.point_positions[sim._contact_points]
        np.testing.assert_allclose(
            centres, vehicle.footpad_positions(q), rtol=0, atol=KINEMATICS_TOL
        )


def test_point_jacobians_match_pinocchio(case: tuple[Vehicle, Simulation]) -> None:
    # Pinocchio's free-flyer velocity is in the base frame; the LOCAL_WORLD_ALIGNED frame
    # Jacobian maps that v to the world velocity of the frame origin, as the kernel's does.
    vehicle, sim = case
    engine = sim.engine_arrays()
    model = sim.model
    data = model.createData()
    frames = _point_frames(vehicle, sim)
    points = np.arange(len(frames), dtype=np.int64)
    jac = np.zeros((len(frames), 3, model.nv))
    r = rng(3)
    for _ in range(N_STATES):
        q, v = _random_state(model, r)
        kernel.kinematics(q, v, *engine.arrays)
        kernel.point_jacobians(*engine.arrays, points, jac)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for i, fid in enumerate(frames):
            expected = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
            np.testing.assert_allclose(jac[i], expected, rtol=0, atol=KINEMATICS_TOL)
            # and J v is the point velocity
            np.testing.assert_allclose(
                jac[i] @ v, engine.point_velocities[i], rtol=0, atol=10 * KINEMATICS_TOL
            )


def test_generalized_forces_are_the_jacobian_transpose(case: tuple[Vehicle, Simulation]) -> None:
    vehicle, sim = case
    engine = sim.engine_arrays()
    model = sim.model
    data = model.createData()
    frames = _point_frames(vehicle, sim)
    npt = len(frames)
    r = rng(4)
    for trial in range(N_STATES):
        q, v = _random_state(model, r)
        kernel.kinematics(q, v, *engine.arrays)
        forces = r.normal(size=(npt, 3)) * 100.0  # [N]
        if trial % 3 == 0 and npt > 1:
            forces[0] = 0.0  # the kernel skips unloaded points
        engine.block(Header.W_POINT_FORCE, 3 * npt)[:] = forces.ravel()
        tau = np.zeros(model.nv)
        kernel._generalized_forces(*engine.arrays, tau)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        expected = sum(
            pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3].T @ forces[i]
            for i, fid in enumerate(frames)
        )
        scale = float(np.max(np.abs(expected)))
        np.testing.assert_allclose(tau, expected, rtol=0, atol=GENERALIZED_FORCE_REL_TOL * scale)


def test_the_stages_assemble_contact_absorber_and_servo_forces(paper_vehicle: Vehicle) -> None:
    # The stages of one step without advancing, at states pressed into the ground so that the
    # contact laws, the friction, the absorbers and the servos all act: stage_forces' tau is
    # J^T (the absorbers' point forces) plus the servo torques; the contacts' mean forces
    # are what the footpads' outputs report, their J^T f is Pinocchio's, and the compiled
    # resolution of M^-1 J^T f equals pin.aba's response to that J^T f.
    vehicle = paper_vehicle
    terrain = Flat()
    sim = Simulation(vehicle, terrain, Physics())
    engine = sim.engine_arrays()
    model = sim.model
    data = model.createData()
    frames = _point_frames(vehicle, sim)
    npt = len(frames)
    nc = vehicle.n_footpads
    ints, reals, work = engine.arrays
    touchdown = adapt(vehicle, terrain)
    r = rng(5)
    in_contact = 0

    def jacobian_transpose(q: np.ndarray, pf: np.ndarray) -> np.ndarray:
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        return sum(
            pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3].T @ pf[i]
            for i, fid in enumerate(frames)
        )

    for _ in range(N_STATES):
        q = touchdown.configuration(vehicle, touchdown.base_height - r.uniform(0.0, 4e-3))
        q[7:] += r.normal(size=model.nq - 7) * 0.01
        v = r.normal(size=model.nv) * 0.5
        kernel.kinematics(q, v, ints, reals, work)
        sim.refresh_effective_masses(q, engine=engine)  # the contacts' sub-steps use these
        engine.friction_state[
            :
        ] = -1.0  # no friction state: each touching footpad anchors where it is
        tau = np.zeros(model.nv)
        assert kernel.stage_forces(q, v, tau, ints, reals, work, False) == kernel.STATUS_OK
        # absorbers and servos
        pf = engine.block(Header.W_POINT_FORCE, 3 * npt).reshape(npt, 3).copy()
        assert np.all(pf[:nc] == 0.0)  # the contacts are not in tau
        expected = jacobian_transpose(q, pf)
        ns = int(ints[Header.N_SERVOS])
        sv = ints[ints[Header.I_SERVO_IDX_V] : ints[Header.I_SERVO_IDX_V] + ns]
        np.add.at(expected, sv, engine.block(Header.W_SERVO_TORQUE, ns))
        scale = float(np.max(np.abs(expected)))
        np.testing.assert_allclose(tau, expected, rtol=0, atol=GENERALIZED_FORCE_REL_TOL * scale)
        for k in range(len(vehicle.absorbers)):  # equal and opposite, along each absorber
            up, lo = nc + 2 * k, nc + 2 * k + 1
            np.testing.assert_allclose(pf[up], -pf[lo], rtol=0, atol=1e-12 * scale)
            axis = engine.point_positions[lo] - engine.point_positions[up]
            assert np.linalg.norm(np.cross(pf[lo], axis)) <= 1e-12 * scale
        # the contacts over the step
        a = np.zeros(model.nv)
        compiled.aba_world(q, v, tau, a, ints, reals, work)
        kernel.foot_accelerations(ints, reals, work)
        assert kernel.stage_contacts(ints, reals, work)
        in_contact += int(np.sum(engine.contact_out[:, ContactOut.APPLIED_NORMAL_FORCE] > 0.0))
        mean = engine.block(Header.W_CONTACT_FORCE, 3 * nc).reshape(nc, 3).copy()
        c = engine.contact_out
        reported = (
            c[:, ContactOut.APPLIED_NORMAL_FORCE, None]
            * c[:, ContactOut.NORMAL_X : ContactOut.NORMAL_Z + 1]
            + c[:, ContactOut.FRICTION_X : ContactOut.FRICTION_Z + 1]
        )
        np.testing.assert_allclose(reported, mean, rtol=0, atol=1e-12 * np.max(np.abs(mean)))
        tau_c = np.zeros(model.nv)
        kernel.contact_generalized_forces(ints, reals, work, tau_c, int(Header.W_CONTACT_FORCE))
        points = np.zeros((npt, 3))
        points[:nc] = mean
        expected_c = jacobian_transpose(q, points)
        scale_c = float(np.max(np.abs(expected_c)))
        np.testing.assert_allclose(
            tau_c, expected_c, rtol=0, atol=GENERALIZED_FORCE_REL_TOL * scale_c
        )
        response = np.zeros(model.nv)
        compiled.resolve_contacts(ints, work, mean.ravel().copy(), response)
        ref = pin.aba(model, data, q, v, tau + tau_c) - pin.aba(model, data, q, v, tau)
        np.testing.assert_allclose(
            response, ref, rtol=0, atol=GENERALIZED_FORCE_REL_TOL * np.max(np.abs(ref))
        )
    assert in_contact >= 2 * N_STATES  # most footpads of most samples are loaded


# ----------------------------------------------------------------------------- integrate
ROTATION_STEPS = [
    pytest.param(1e-12, id="w_dt=1e-12"),
    pytest.param(5e-8, id="w_dt=5e-8"),  # tiny: |w dt| < 1e-7, the Taylor branch
    pytest.param(9.9e-7, id="w_dt=9.9e-7"),  # just below the branch switch
    pytest.param(1.01e-6, id="w_dt=1.01e-6"),  # just above it
    pytest.param(1e-3, id="w_dt=1e-3"),
    pytest.param(0.5, id="w_dt=0.5"),
    pytest.param(3.0, id="w_dt=3"),  # large: near a half turn
]


@pytest.mark.parametrize("w_dt", ROTATION_STEPS)
def test_integrate_freeflyer_matches_pin_integrate(w_dt: float, ball: Vehicle) -> None:
    model = ball.model  # a bare free flyer: nq = 7, nv = 6
    r = rng(6)
    for _ in range(50):
        q = pin.neutral(model)
        q[:3] = r.uniform(-3.0, 3.0, 3)
        quat = r.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        dt = 10.0 ** r.uniform(-5.0, -2.0)
        v = np.empty(6)
        v[:3] = r.normal(size=3) * 3.0
        axis = r.normal(size=3)
        v[3:] = axis / np.linalg.norm(axis) * w_dt / dt
        expected = pin.integrate(model, q, v * dt)
        got = q.copy()
        kernel.integrate_freeflyer(got, v, dt)
        np.testing.assert_allclose(got[:3], expected[:3], rtol=0, atol=INTEGRATE_TOL)
        # a quaternion and its negative are the same rotation
        sign = 1.0 if float(got[3:] @ expected[3:]) >= 0.0 else -1.0
        np.testing.assert_allclose(sign * got[3:], expected[3:], rtol=0, atol=INTEGRATE_TOL)
        assert abs(float(np.linalg.norm(got[3:])) - 1.0) < INTEGRATE_TOL


def test_integrate_freeflyer_zero_velocity_is_identity(ball: Vehicle) -> None:
    q = pin.neutral(ball.model)
    q[:3] = (0.1, -0.2, 0.3)
    q[3:7] = np.array([0.1, 0.2, 0.3, 0.9]) / np.linalg.norm([0.1, 0.2, 0.3, 0.9])
    got = q.copy()
    kernel.integrate_freeflyer(got, np.zeros(6), 1e-3)
    np.testing.assert_allclose(got, q, rtol=0, atol=1e-16)


# ----------------------------------------------------------------------------- terrain parity
def _parity_terrains() -> list[Terrain]:
    rng_ = rng(9)
    x = np.array([-1.0, -0.4, 0.1, 0.5, 1.2])
    y = np.array([-0.8, -0.1, 0.3, 1.0])
    field = Heightfield(x, y, rng_.normal(size=(x.size, y.size)) * 0.05)
    return [
        Flat(base_height=0.03),
        Step(step_height=0.05, edge=0.1, direction_deg=30.0, base_height=-0.01),
        Slope(angle_deg=12.0, direction_deg=-40.0, origin=(0.2, -0.3), base_height=0.02),
        field,
        Compound(Slope(angle_deg=5.0), Step(step_height=-0.04, edge=0.3), field),
    ]


@pytest.mark.parametrize("index", range(5), ids=["flat", "step", "slope", "heightfield", "sum"])
def test_the_kernels_terrain_is_terrain_py(paper_vehicle: Vehicle, index: int) -> None:
    """One source of the ground: the kernel's packed terrain gives terrain.py's heights and
    gradients, at random points, on a heightfield's grid lines and nodes, its borders and
    beyond them, and on a step's edge (round-off: 1e-15 m, 1e-13 for the gradients)."""
    terrain = _parity_terrains()[index]
    sim = Simulation(paper_vehicle, terrain, Physics(), warn_stable_step=False)
    engine = sim.engine_arrays()
    r = rng(10 + index)
    pts = [tuple(p) for p in r.uniform(-2.0, 2.0, size=(400, 2))]
    fields = [terrain] if isinstance(terrain, Heightfield) else []
    if isinstance(terrain, Compound):
        fields = [t for t in terrain.terrains if isinstance(t, Heightfield)]
    for f in fields:  # grid lines, nodes, borders, beyond
        for gx in f.x:
            pts += [(gx, yy) for yy in (*f.y, f.y[0] - 0.5, f.y[-1] + 0.5, 0.0)]
        for gy in f.y:
            pts += [(xx, gy) for xx in (f.x[0] - 0.5, f.x[-1] + 0.5, 0.05)]
    if isinstance(terrain, Step):  # on the edge itself
        ux, uy = terrain.direction
        pts += [(terrain.edge * ux - s * uy, terrain.edge * uy + s * ux) for s in (-1, 0, 1)]
    xs = np.array([p[0] for p in pts])
    ys = np.array([p[1] for p in pts])
    expected_h = terrain.height(xs, ys)
    expected_g = terrain.gradient(xs, ys)
    for k in range(xs.size):
        h, gx, gy = kernel._terrain(float(xs[k]), float(ys[k]), engine.ints, engine.reals)
        assert h == pytest.approx(float(expected_h[k]), abs=1e-15), (xs[k], ys[k])
        np.testing.assert_allclose(
            (gx, gy), expected_g[k], rtol=0, atol=1e-13, err_msg=f"at ({xs[k]}, {ys[k]})"
        )


# A step is a solid: the kernel's sphere contact is terrain.py's, bit for bit (the same
# arithmetic), at points spread around the edge, the riser and the treads, for a step up, a
# drop and a step summed with a flat part (round-off of the two evaluations: 1e-15).
STEP_CONTACT_TOL = 1e-15
STEP_SOLIDS = [
    pytest.param(Step(step_height=0.05, edge=0.1, direction_deg=30.0), id="up"),
    pytest.param(Step(step_height=-0.07, edge=-0.2, direction_deg=90.0), id="drop"),
    pytest.param(Compound(Flat(base_height=0.02), Step(step_height=0.04)), id="with-flat"),
]


@pytest.mark.parametrize("terrain", STEP_SOLIDS)
def test_the_kernels_step_contact_is_terrain_py(paper_vehicle: Vehicle, terrain: Terrain) -> None:
    sim = Simulation(paper_vehicle, terrain, Physics(), warn_stable_step=False)
    step = terrain if isinstance(terrain, Step) else terrain.terrains[1]
    assert isinstance(step, Step)
    engine = sim.engine_arrays()
    offset = kernel._lone_step(engine.ints, engine.reals)
    assert offset >= 0
    ux, uy = step.direction
    r = rng(31)
    n = 2000
    s = r.uniform(-0.12, 0.12, n)  # from the edge [m]
    along = r.uniform(-1.0, 1.0, n)  # along the edge [m]
    x = (step.edge + s) * ux - along * uy
    y = (step.edge + s) * uy + along * ux
    low = float(np.min(terrain.height(np.array([x.min(), x.max()]), np.array([y.min(), y.max()]))))
    z = low + r.uniform(-0.05, 0.2, n)
    radius = 0.03
    depth, normal = terrain.sphere_contact(x, y, z, radius)
    kinds = set()
    for k in range(n):
        h, _, _ = kernel._terrain(float(x[k]), float(y[k]), engine.ints, engine.reals)
        tread = radius - (float(z[k]) - h) * 1.0
        got = kernel._step_contact(
            tread, h, float(x[k]), float(y[k]), float(z[k]), radius, engine.reals, offset
        )
        assert got[0] == pytest.approx(float(depth[k]), abs=STEP_CONTACT_TOL), k
        np.testing.assert_allclose(got[1:], normal[k], rtol=0, atol=STEP_CONTACT_TOL)
        assert abs(float(np.linalg.norm(normal[k])) - 1.0) < 1e-12
        kinds.add("tread" if normal[k][2] == 1.0 else ("riser" if normal[k][2] == 0.0 else "edge"))
    assert kinds == {"tread", "riser", "edge"}  # every feature was exercised


def test_a_slope_is_no_step_solid(paper_vehicle: Vehicle) -> None:
    """Only one Step with flat parts is a solid; a step on a slope keeps the height map."""
    for terrain in (Compound(Slope(angle_deg=5.0), Step(step_height=0.05)), Flat()):
        sim = Simulation(paper_vehicle, terrain, Physics(), warn_stable_step=False)
        engine = sim.engine_arrays()
        assert kernel._lone_step(engine.ints, engine.reals) == -1


# The compiled stability distance (the classifier's overturn probe) against Pinocchio's
# placements and centre of mass, at random configurations around the nominal pose (round-off
# of two sums over 17 bodies: 1e-14 m).
PROBE_TOL_M = 1e-14


def test_the_compiled_stability_distance_is_pinocchios(paper_vehicle: Vehicle) -> None:
    from uavland.landing import OverturnProbe
    from uavland.stability import stability_distance_fast

    sim = Simulation(paper_vehicle, Flat(), Physics(), warn_stable_step=False)
    probe = OverturnProbe.of(sim)
    model, data = sim.model, sim.model.createData()
    frames = [model.getFrameId(f.name) for f in paper_vehicle.footpads]
    r = rng(41)
    q0 = paper_vehicle.nominal_configuration()
    signs = set()
    for _ in range(200):
        q = q0.copy()
        q[:3] = r.uniform(-1.0, 1.0, 3)
        quat = np.array([*r.normal(scale=0.3, size=3), 1.0])
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] += r.uniform(-0.5, 0.5, q.size - 7)
        com = pin.centerOfMass(model, data, q, False)
        feet = np.array([pin.updateFramePlacement(model, data, f).translation for f in frames])
        expected = stability_distance_fast(np.ascontiguousarray(feet[:, :2]), com[0], com[1])
        got = probe.distance(q)
        assert got == pytest.approx(expected, abs=PROBE_TOL_M)
        np.testing.assert_allclose(probe.com, com, rtol=0, atol=PROBE_TOL_M)
        np.testing.assert_allclose(probe.feet, feet, rtol=0, atol=PROBE_TOL_M)
        signs.add(expected > 0.0)
    assert signs == {True, False}  # stable and overturned configurations both met
