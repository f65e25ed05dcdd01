"""Unit tests of uavland.vehicle.kinematics: closed-form leg FK/IK, limits, and Pinocchio."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from uavland.errors import KinematicsError, ParameterError
from uavland.vehicle.kinematics import LEG_JOINTS, MOTOR_JOINTS, LegGeometry, leg_geometries
from uavland.vehicle.model import Vehicle
from uavland.vehicle.params import N_LEGS, VehicleParams

# FK -> IK -> FK positions: the chain is a dozen trigonometric terms on arms of ~0.3 m, so the
# round trip is exact to a few ulp of 0.5 m (~1e-16 m, 2e-16 seen); 1e-9 m is the bound the
# specification asks for, a nanometre, far below any physical effect.
POSITION_TOL = 1e-9
# IK angles against the sampled ones: acos amplifies rounding by 1 / sin(gamma), at most 1e3
# with the branch margin below, so ~1e-13 rad (1.7e-13 seen); 1e-9 rad keeps a wide margin.
ANGLE_TOL = 1e-9
# A sample is on the knee-up branch when gamma (the angle between the femur and the
# knee-to-hinge segment) is in (0, pi); samples within this of 0 or pi are left out of the
# angle comparison, where the two branches meet and acos is ill-conditioned [rad].
BRANCH_MARGIN = 1e-3
# IK takes the hinge to lie outboard of hip joint 1 along the leg's azimuth. Samples whose
# hinge is within this of the hip-1 axis or inboard of it are not "reachable targets" of this
# IK (it would answer with hip1 + pi, outside the limits) [m].
OUTBOARD_MARGIN = 1e-3
# Closed-form FK against Pinocchio: the URDF stores 12 significant digits, so the two agree to
# ~1e-12 m (1.3e-12 seen); 1e-9 m is the bound asked for, with a margin of ~1000.
PINOCCHIO_TOL = 1e-9
# Nominal footpad soles against (+-W, +-L, -H): the nominal angles come from the same IK and go
# through the 12-digit URDF, so ~1e-12 m; 1e-9 m as above.
NOMINAL_TOL = 1e-9

N_SAMPLES = 600  # per leg; >= 200 survive each filter (asserted)
MIN_SAMPLES = 200
RNG_SEED = 20240601

PARAMS = VehicleParams()
GEOMETRIES = leg_geometries(PARAMS)
LEGS = [pytest.param(g, id=f"leg{g.leg}") for g in GEOMETRIES]


def rng(offset: int = 0) -> np.random.Generator:
    return np.random.default_rng(RNG_SEED + offset)


def _random_angles(geo: LegGeometry, n: int, gen: np.random.Generator) -> np.ndarray:
    """Angles (hip1, hip2, knee, ankle) uniform within the joint limits, shape (n, 4)."""
    limits = np.array(geo.limits)
    return gen.uniform(limits[:, 0], limits[:, 1], size=(n, 4))


def _planar(geo: LegGeometry, q: np.ndarray) -> tuple[float, float]:
    """(u, gamma): hinge distance from the hip-1 axis in the leg plane, and the knee-up angle."""
    _, hip2, knee, ankle = q
    u = (
        geo.hip_arm
        + geo.femur * math.cos(hip2)
        + geo.tibia * math.cos(hip2 + knee)
        + geo.metatarsus * math.cos(hip2 + knee + ankle)
    )
    offset = math.atan2(
        geo.metatarsus * math.sin(ankle), geo.tibia + geo.metatarsus * math.cos(ankle)
    )
    return u, knee + offset


@pytest.fixture(scope="module")
def vehicle() -> Vehicle:
    return Vehicle.paper()


# ------------------------------------------------------------------------------------------
# Round trip
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("geo", LEGS)
def test_fk_ik_fk_round_trip(geo: LegGeometry) -> None:
    samples = _random_angles(geo, N_SAMPLES, rng(geo.leg))
    n_positions = n_angles = 0
    for q in samples:
        u, gamma = _planar(geo, q)
        if u <= OUTBOARD_MARGIN:
            continue
        target = geo.forward(q)
        q_ik = geo.inverse(target, ankle=q[3], check_limits=False)
        np.testing.assert_allclose(geo.forward(q_ik, ankle=q[3]), target, rtol=0, atol=POSITION_TOL)
        n_positions += 1
        if BRANCH_MARGIN < gamma < math.pi - BRANCH_MARGIN:
            np.testing.assert_allclose(q_ik, q[:3], rtol=0, atol=ANGLE_TOL)
            geo.check_limits(q_ik)  # the knee-up solution of an in-limit sample is in limits
            n_angles += 1
    assert n_positions >= MIN_SAMPLES
    assert n_angles >= MIN_SAMPLES


@pytest.mark.parametrize("geo", LEGS)
def test_ik_at_the_rest_ankle_by_default(geo: LegGeometry) -> None:
    gen = rng(10 + geo.leg)
    for q in _random_angles(geo, 50, gen):
        q[3] = geo.ankle_rest
        u, gamma = _planar(geo, q)
        if u <= OUTBOARD_MARGIN or not BRANCH_MARGIN < gamma < math.pi - BRANCH_MARGIN:
            continue
        # forward() with three angles holds the ankle at rest, and so does inverse().
        target = geo.forward(q[:3])
        np.testing.assert_allclose(target, geo.forward(q), rtol=0, atol=0)
        np.testing.assert_allclose(geo.inverse(target), q[:3], rtol=0, atol=ANGLE_TOL)


@pytest.mark.parametrize("geo", LEGS)
def test_ik_of_a_fully_stretched_leg(geo: LegGeometry) -> None:
    # gamma = 0: the knee-to-hinge segment continues the femur (knee ~13 deg, inside limits).
    gen = rng(20 + geo.leg)
    _, offset = _planar(geo, np.array([0.0, 0.0, 0.0, geo.ankle_rest]))  # gamma at knee = 0
    for hip1, hip2 in zip(
        gen.uniform(*geo.limits[0], 20), gen.uniform(*geo.limits[1], 20), strict=True
    ):
        q = np.array([hip1, hip2, -offset])
        target = geo.forward(q)
        np.testing.assert_allclose(geo.forward(geo.inverse(target)), target, atol=POSITION_TOL)


# ------------------------------------------------------------------------------------------
# Errors
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("geo", LEGS)
@pytest.mark.parametrize("where", ["too-far", "too-near", "on-hip1-axis", "nan", "wrong-size"])
def test_unreachable_target_raises_naming_the_leg(geo: LegGeometry, where: str) -> None:
    hip = np.asarray(geo.hip_position_body)
    outward = np.array([math.cos(geo.azimuth), math.sin(geo.azimuth), 0.0])
    target = {
        "too-far": hip + outward * 2.0 + np.array([0.0, 0.0, -0.5]),
        # At hip joint 2 itself: nearer than |femur - knee-to-hinge| (0.17 m).
        "too-near": hip + outward * (geo.hip_arm + 1e-3),
        "on-hip1-axis": hip + np.array([0.0, 0.0, -0.3]),
        "nan": np.array([0.2, math.nan, -0.4]),
        "wrong-size": np.array([0.2, -0.3]),
    }[where]
    with pytest.raises(KinematicsError, match=f"leg {geo.leg}"):
        geo.inverse(target)


@pytest.mark.parametrize("geo", LEGS)
@pytest.mark.parametrize("joint", MOTOR_JOINTS)
@pytest.mark.parametrize("side", ["below", "above"])
def test_joint_limit_violation_names_the_joint(geo: LegGeometry, joint: str, side: str) -> None:
    index = MOTOR_JOINTS.index(joint)
    q = np.array([np.mean(lim) for lim in geo.limits[:3]])
    lo, hi = geo.limits[index]
    q[index] = lo - 0.01 if side == "below" else hi + 0.01
    with pytest.raises(KinematicsError) as info:
        geo.check_limits(q)
    message = str(info.value)
    assert f"leg {geo.leg}" in message
    assert f"joint {joint}" in message


@pytest.mark.parametrize("geo", LEGS)
@pytest.mark.parametrize(
    ("joint", "q"),
    [
        # Reachable targets whose knee-up solution breaks one limit (degrees).
        ("hip1", (55.0, 20.0, 60.0)),
        ("hip1", (-55.0, 20.0, 60.0)),
        ("hip2", (0.0, 70.0, 30.0)),
        ("knee", (0.0, -85.0, 175.0)),
    ],
)
def test_ik_raises_when_the_solution_breaks_a_limit(
    geo: LegGeometry, joint: str, q: tuple[float, float, float]
) -> None:
    target = geo.forward(np.radians(q))
    with pytest.raises(KinematicsError, match=f"leg {geo.leg}: joint {joint}"):
        geo.inverse(target)
    # Without the check the same target is solved exactly.
    np.testing.assert_allclose(geo.inverse(target, check_limits=False), np.radians(q), atol=1e-9)


@pytest.mark.parametrize("geo", LEGS)
def test_limits_are_inclusive(geo: LegGeometry) -> None:
    for corner in ((0, 0, 0), (1, 1, 1), (0, 1, 0)):
        geo.check_limits([geo.limits[j][k] for j, k in enumerate(corner)])


@pytest.mark.parametrize("size", [2, 5])
def test_forward_needs_three_or_four_angles(size: int) -> None:
    with pytest.raises(KinematicsError, match="3 or 4"):
        GEOMETRIES[0].forward(np.zeros(size))


@pytest.mark.parametrize("leg", [0, 5])
def test_geometry_of_a_bad_leg_raises(leg: int) -> None:
    with pytest.raises(ParameterError):
        LegGeometry.from_params(PARAMS, leg)


# ------------------------------------------------------------------------------------------
# Against Pinocchio
# ------------------------------------------------------------------------------------------


def _random_leg_configuration(vehicle: Vehicle, gen: np.random.Generator) -> np.ndarray:
    q = vehicle.nominal_configuration()
    for leg in vehicle.legs:
        q[list(leg.idx_q)] = _random_angles(leg.geometry, 1, gen)[0]
    return q


def test_closed_form_fk_matches_pinocchio(vehicle: Vehicle) -> None:
    model = vehicle.model
    data = model.createData()
    gen = rng(100)
    for _ in range(50):
        q = _random_leg_configuration(vehicle, gen)  # base at the origin, level
        pin.framesForwardKinematics(model, data, q)
        for leg in vehicle.legs:
            frame = model.getFrameId(f"leg{leg.number}_footpad_contact")
            np.testing.assert_allclose(
                data.oMf[frame].translation,
                leg.geometry.forward(q[list(leg.idx_q)]),
                rtol=0,
                atol=PINOCCHIO_TOL,
            )


def test_closed_form_fk_matches_pinocchio_with_a_moving_base(vehicle: Vehicle) -> None:
    model = vehicle.model
    data = model.createData()
    gen = rng(101)
    for _ in range(20):
        q = _random_leg_configuration(vehicle, gen)
        quat = gen.normal(size=4)
        q[:3] = gen.uniform(-1.0, 1.0, 3)
        q[3:7] = quat / np.linalg.norm(quat)
        base = pin.XYZQUATToSE3(q[:7])
        pin.framesForwardKinematics(model, data, q)
        for leg in vehicle.legs:
            frame = model.getFrameId(f"leg{leg.number}_footpad_contact")
            expected = base.act(leg.geometry.forward(q[list(leg.idx_q)]))
            np.testing.assert_allclose(
                data.oMf[frame].translation, expected, rtol=0, atol=PINOCCHIO_TOL
            )


def test_leg_joint_order_and_limits_match_the_model(vehicle: Vehicle) -> None:
    model = vehicle.model
    for leg, geo in zip(vehicle.legs, GEOMETRIES, strict=True):
        assert leg.joint_names == tuple(f"leg{leg.number}_{j}" for j in LEG_JOINTS)
        lower = model.lowerPositionLimit[list(leg.idx_q)]
        upper = model.upperPositionLimit[list(leg.idx_q)]
        # The URDF stores 12 significant digits of each limit in radians.
        np.testing.assert_allclose(lower, [lo for lo, _ in geo.limits], atol=1e-11)
        np.testing.assert_allclose(upper, [hi for _, hi in geo.limits], atol=1e-11)


# ------------------------------------------------------------------------------------------
# Nominal pose
# ------------------------------------------------------------------------------------------


def test_nominal_pose_puts_the_soles_at_w_l_h(vehicle: Vehicle) -> None:
    q = vehicle.nominal_configuration()
    centres = vehicle.footpad_positions(q)
    soles = centres - np.array([0.0, 0.0, PARAMS.footpad_radius])
    for leg in range(1, N_LEGS + 1):
        sx, sy = ((-1, -1), (1, -1), (1, 1), (-1, 1))[leg - 1]
        expected = (sx * PARAMS.footpad_w, sy * PARAMS.footpad_l, -PARAMS.footpad_h)
        np.testing.assert_allclose(soles[leg - 1], expected, rtol=0, atol=NOMINAL_TOL)
    np.testing.assert_allclose(vehicle.footpad_soles_body(), soles, rtol=0, atol=NOMINAL_TOL)


def test_nominal_pose_is_within_limits_and_closed_form(vehicle: Vehicle) -> None:
    q = vehicle.nominal_configuration()
    for leg in vehicle.legs:
        angles = q[list(leg.idx_q)]
        leg.geometry.check_limits(angles[:3])
        assert angles[3] == leg.geometry.ankle_rest
        sole = np.asarray(PARAMS.footpad_sole_nominal(leg.number))
        hinge = sole + np.array([0.0, 0.0, PARAMS.footpad_radius])
        np.testing.assert_allclose(leg.geometry.forward(angles), hinge, rtol=0, atol=POSITION_TOL)


def test_nominal_configuration_is_a_copy(vehicle: Vehicle) -> None:
    q = vehicle.nominal_configuration()
    q[:] = 0.0
    assert vehicle.nominal_configuration()[6] == 1.0
