"""Unit tests of uavland.gear: the paper's adaptive strategy and resting a gear on terrain."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from uavland.errors import AdaptationError, ParameterError
from uavland.gear import adapt, adapted_or_rested, footpad_clearances, rest_on_terrain
from uavland.terrain import Compound, Flat, Heightfield, Slope, Step, Terrain
from uavland.vehicle.model import Vehicle
from uavland.vehicle.params import N_LEGS, VehicleParams

# Footpad clearance after adapt(): the bound asked for, a micrometre, far below any contact
# penetration of interest (0.1-1 mm); the footpads actually touch to ~1e-13 m (the 12-digit URDF
# and the IK's rounding).
CLEARANCE_TOL = 1e-6
# Clearance of the footpad(s) that rest_on_terrain() lowers onto the ground: it stops within
# gear.TOUCH_TOLERANCE_M (1e-9 m) and is exact on planes to ~1e-13 m.
REST_TOL = 1e-9
# Depth changes against the closed forms step / 2 and L tan(alpha): a handful of operations on
# heights of ~0.1 m, so a few ulp (~1e-16 m); 1e-12 m leaves a wide margin.
DEPTH_TOL = 1e-12
# Hinge targets against the forward kinematics of the joint targets: IK then FK, exact to a few
# ulp of 0.5 m; 1e-9 m as in test_kinematics.
HINGE_TOL = 1e-9
# Footpads stay this far from the heightfield's grid lines [m]: the bilinear normal jumps across
# a cell edge, and the FK's ~1e-12 m rounding must not move a footpad into the next cell.
GRID_MARGIN = 1e-6

N_POINTS = 6
RNG_SEED = 20240603
PARAMS = VehicleParams()
LOW_SIDE_LEGS = (1, 2)  # the -y side; the terrains here rise towards +y
HIGH_SIDE_LEGS = (3, 4)
HEIGHTFIELD = Heightfield.random(seed=7)

Sampler = Callable[[np.random.Generator], np.ndarray]


def rng(offset: int = 0) -> np.random.Generator:
    return np.random.default_rng(RNG_SEED + offset)


def _anywhere(gen: np.random.Generator) -> np.ndarray:
    return gen.uniform(-1.0, 1.0, 2)


def _edge_between_the_legs(gen: np.random.Generator) -> np.ndarray:
    # The step's edge is the line y = 0: legs 1 and 2 below it, legs 3 and 4 above it.
    return np.array([gen.uniform(-1.0, 1.0), gen.uniform(-0.25, 0.25)])


def _off_the_grid(gen: np.random.Generator) -> np.ndarray:
    # Inside the grid's square [-1, 1]^2 with every footpad inside a cell, not on its edges.
    spacing = float(HEIGHTFIELD.x[1] - HEIGHTFIELD.x[0])
    offsets = np.array([PARAMS.footpad_sole_nominal(leg)[:2] for leg in range(1, N_LEGS + 1)])
    while True:
        point = gen.uniform(-0.5, 0.5, 2)
        feet = point + offsets
        to_line = np.abs(feet / spacing - np.round(feet / spacing)) * spacing
        if to_line.min() > GRID_MARGIN:
            return point


# (terrain, sampler of touchdown points, expected Delta H of legs 1 and 2 or None)
CASES: list[tuple[str, Terrain, Sampler, float | None]] = [
    ("flat", Flat(), _anywhere, 0.0),
    ("flat-raised", Flat(base_height=0.3), _anywhere, 0.0),
    ("step-0.05", Step(step_height=0.05), _edge_between_the_legs, 0.025),
    ("slope-10", Slope(angle_deg=10), _anywhere, PARAMS.footpad_l * math.tan(math.radians(10))),
    ("slope-20", Slope(angle_deg=20), _anywhere, PARAMS.footpad_l * math.tan(math.radians(20))),
    (
        "step-0.05-on-slope-10",
        Compound.step_on_slope(0.05, 10),
        _edge_between_the_legs,
        0.025 + PARAMS.footpad_l * math.tan(math.radians(10)),
    ),
    ("heightfield", HEIGHTFIELD, _off_the_grid, None),
]
ALL_CASES = [pytest.param(t, s, dh, id=name) for name, t, s, dh in CASES]
SYMMETRIC_CASES = [pytest.param(t, s, dh, id=name) for name, t, s, dh in CASES if dh is not None]


@pytest.fixture(scope="module")
def vehicle() -> Vehicle:
    return Vehicle.paper()


@pytest.fixture(scope="module")
def conventional() -> Vehicle:
    return Vehicle.conventional()


def _points(sampler: Sampler, offset: int) -> list[np.ndarray]:
    gen = rng(offset)
    return [sampler(gen) for _ in range(N_POINTS)]


# ------------------------------------------------------------------------------------------
# adapt(): every footpad on the ground, fuselage level
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("terrain", "sampler", "delta_h"), ALL_CASES)
def test_adapt_puts_every_footpad_on_the_terrain(
    vehicle: Vehicle, terrain: Terrain, sampler: Sampler, delta_h: float | None
) -> None:
    for point in _points(sampler, 0):
        adaptation = adapt(vehicle, terrain, point)
        q = adaptation.configuration(vehicle)
        np.testing.assert_allclose(
            footpad_clearances(vehicle, terrain, q), 0.0, rtol=0, atol=CLEARANCE_TOL
        )
        assert tuple(q[3:7]) == (0.0, 0.0, 0.0, 1.0)
        assert tuple(q[0:2]) == tuple(point)
        assert q[2] == adaptation.base_height
        # The fuselage height makes the depths average H (the paper's symmetric H +- Delta H).
        assert abs(float(np.mean(adaptation.depth_changes))) < DEPTH_TOL


@pytest.mark.parametrize(("terrain", "sampler", "delta_h"), SYMMETRIC_CASES)
def test_depth_changes_are_the_papers_plus_minus_delta_h(
    vehicle: Vehicle, terrain: Terrain, sampler: Sampler, delta_h: float
) -> None:
    for point in _points(sampler, 1):
        changes = adapt(vehicle, terrain, point).depth_changes
        # Legs 1 and 2 (low, -y side) extended by Delta H, legs 3 and 4 shortened by it.
        expected = [delta_h if leg in LOW_SIDE_LEGS else -delta_h for leg in range(1, 5)]
        np.testing.assert_allclose(changes, expected, rtol=0, atol=DEPTH_TOL)


@pytest.mark.parametrize(("terrain", "sampler", "delta_h"), ALL_CASES)
def test_targets_are_consistent_and_within_limits(
    vehicle: Vehicle, terrain: Terrain, sampler: Sampler, delta_h: float | None
) -> None:
    point = _points(sampler, 2)[0]
    adaptation = adapt(vehicle, terrain, point)
    assert adaptation.joint_targets.shape == (N_LEGS, 3)
    for leg in vehicle.legs:
        angles = adaptation.joint_targets[leg.number - 1]
        leg.geometry.check_limits(angles)
        np.testing.assert_allclose(
            leg.geometry.forward(angles),
            adaptation.hinge_targets_body[leg.number - 1],
            rtol=0,
            atol=HINGE_TOL,
        )
        # The footpads keep their horizontal positions (+-W, +-L).
        sole = PARAMS.footpad_sole_nominal(leg.number)
        hinge_depth = -PARAMS.footpad_h + PARAMS.footpad_radius
        np.testing.assert_allclose(
            adaptation.hinge_targets_body[leg.number - 1],
            (sole[0], sole[1], hinge_depth - adaptation.depth_changes[leg.number - 1]),
            rtol=0,
            atol=DEPTH_TOL,
        )
    assert adaptation.motor_targets(vehicle).shape == (vehicle.nq - 7,)


def test_flat_ground_keeps_the_nominal_pose(vehicle: Vehicle) -> None:
    adaptation = adapt(vehicle, Flat())
    np.testing.assert_allclose(adaptation.depth_changes, 0.0, atol=DEPTH_TOL)
    expected = vehicle.nominal_configuration()
    expected[2] = PARAMS.footpad_h  # the soles at -H touch z = 0
    np.testing.assert_allclose(adaptation.configuration(vehicle), expected, rtol=0, atol=HINGE_TOL)
    assert adaptation.base_height == pytest.approx(PARAMS.footpad_h, abs=DEPTH_TOL)
    assert adaptation.slope_deg == 0.0


@pytest.mark.parametrize("angle", [10.0, 20.0])
def test_slope_angle_is_reported(vehicle: Vehicle, angle: float) -> None:
    assert adapt(vehicle, Slope(angle_deg=angle)).slope_deg == pytest.approx(angle, abs=1e-9)


def test_configuration_accepts_a_drop_height(vehicle: Vehicle) -> None:
    adaptation = adapt(vehicle, Slope(angle_deg=10))
    q = adaptation.configuration(vehicle, base_height=adaptation.base_height + 0.1)
    clearances = footpad_clearances(vehicle, Slope(angle_deg=10), q)
    # Raised by 0.1 m: each sphere is 0.1 cos(10 deg) above its tangent plane.
    np.testing.assert_allclose(clearances, 0.1 * math.cos(math.radians(10)), atol=CLEARANCE_TOL)


def test_adaptation_arrays_are_read_only(vehicle: Vehicle) -> None:
    adaptation = adapt(vehicle, Step(step_height=0.05))
    for array in (
        adaptation.depth_changes,
        adaptation.hinge_targets_body,
        adaptation.joint_targets,
    ):
        with pytest.raises(ValueError):
            array[0] = 1.0


@pytest.mark.parametrize(
    "terrain",
    [Step(step_height=0.2), Step(step_height=-0.2), Slope(angle_deg=20.0)],
    ids=["step-0.2", "drop-0.2", "slope-20"],
)
def test_the_limits_themselves_are_accepted(vehicle: Vehicle, terrain: Terrain) -> None:
    adapt(vehicle, terrain)


# ------------------------------------------------------------------------------------------
# adapt(): beyond the limits
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("terrain", "limit_text"),
    [
        (Slope(angle_deg=21), "20 deg"),
        (Slope(angle_deg=-21), "20 deg"),
        (Step(step_height=0.25), "0.1 m"),
        (Step(step_height=-0.25), "0.1 m"),
        (Compound.step_on_slope(0.25, 5), "0.1 m"),
        # Delta H = 0.075 + 0.053 = 0.128 m: within the step limit, beyond the legs' reach.
        (Compound.step_on_slope(0.15, 10), "0.1092 m"),
    ],
    ids=["slope-21", "slope-minus-21", "step-0.25", "drop-0.25", "step-on-slope", "reach"],
)
def test_beyond_the_limits_raises_naming_leg_and_limit(
    vehicle: Vehicle, terrain: Terrain, limit_text: str
) -> None:
    with pytest.raises(AdaptationError) as info:
        adapt(vehicle, terrain)
    error = info.value
    assert error.leg in range(1, N_LEGS + 1)
    message = str(error)
    assert message.startswith(f"leg {error.leg}:")
    assert limit_text in message
    assert "\n" not in message


def test_ik_failure_becomes_an_adaptation_error() -> None:
    # Limits raised so that only the legs' geometry stops a 0.25 m Delta H.
    lenient = Vehicle.paper(params=PARAMS.replace(max_height_difference=0.3, max_slope_deg=40))
    with pytest.raises(AdaptationError, match="out of reach") as info:
        adapt(lenient, Step(step_height=0.5))
    assert info.value.leg in range(1, N_LEGS + 1)


def test_conventional_gear_does_not_adapt(conventional: Vehicle) -> None:
    with pytest.raises(AdaptationError, match="rest_on_terrain") as info:
        adapt(conventional, Flat())
    assert info.value.leg is None
    assert "conventional" in str(info.value)


@pytest.mark.parametrize(
    "point", [(math.nan, 0.0), (0.0, math.inf), (1.0,), (1.0, 2.0, 3.0, 4.0)], ids=str
)
def test_bad_touchdown_point_raises(vehicle: Vehicle, point: tuple[float, ...]) -> None:
    with pytest.raises(ParameterError) as info:
        adapt(vehicle, Flat(), point)
    assert info.value.field == "touchdown_point"


# ------------------------------------------------------------------------------------------
# rest_on_terrain()
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("direction_deg", [90.0, 60.0, -30.0])
def test_rest_conventional_on_a_10_deg_slope(conventional: Vehicle, direction_deg: float) -> None:
    terrain = Slope(angle_deg=10.0, direction_deg=direction_deg)
    alpha = math.radians(10.0)
    u = np.array([math.cos(math.radians(direction_deg)), math.sin(math.radians(direction_deg))])
    for point in _points(_anywhere, 3):
        q = rest_on_terrain(conventional, terrain, point)
        assert tuple(q[3:7]) == (0.0, 0.0, 0.0, 1.0)
        clearances = footpad_clearances(conventional, terrain, q)
        assert abs(clearances.min()) < REST_TOL
        # A rigid level gear touches with its uphill footpad(s); footpad i stands
        # sin(alpha) * (d_max - d_i) above the plane, d the footpad's distance along u.
        d = conventional.footpad_soles_body()[:, :2] @ u
        np.testing.assert_allclose(clearances, math.sin(alpha) * (d.max() - d), atol=REST_TOL)
        touching = np.isclose(d, d.max(), rtol=0, atol=1e-12)
        assert np.all(clearances[~touching] > 0.0)
        if direction_deg == 90.0:  # the paper's '2-2' form: legs 3 and 4 on the high side
            assert list(np.flatnonzero(touching) + 1) == list(HIGH_SIDE_LEGS)


def test_rest_on_flat_ground_touches_with_all_four(conventional: Vehicle) -> None:
    q = rest_on_terrain(conventional, Flat(base_height=0.2), (0.3, -0.4))
    np.testing.assert_allclose(
        footpad_clearances(conventional, Flat(base_height=0.2), q), 0.0, atol=REST_TOL
    )
    assert q[2] == pytest.approx(0.2 + PARAMS.footpad_h, abs=REST_TOL)


def test_rest_on_a_heightfield(conventional: Vehicle) -> None:
    point = _off_the_grid(rng(4))
    q = rest_on_terrain(conventional, HEIGHTFIELD, point)
    clearances = footpad_clearances(conventional, HEIGHTFIELD, q)
    assert abs(clearances.min()) < REST_TOL
    assert np.all(clearances > -REST_TOL)


def test_adapted_or_rested_picks_by_gear(vehicle: Vehicle, conventional: Vehicle) -> None:
    terrain = Slope(angle_deg=10)
    np.testing.assert_array_equal(
        adapted_or_rested(vehicle, terrain), adapt(vehicle, terrain).configuration(vehicle)
    )
    np.testing.assert_array_equal(
        adapted_or_rested(conventional, terrain), rest_on_terrain(conventional, terrain)
    )
