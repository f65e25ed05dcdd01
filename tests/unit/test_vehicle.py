"""Unit tests of uavland.vehicle.model: masses, structure, Pinocchio identities, URDF loading."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from uavland.axes import to_paper_axes
from uavland.errors import ModelError, ParameterError
from uavland.paper import targets as paper_targets
from uavland.vehicle.kinematics import LEG_JOINTS
from uavland.vehicle.model import Footpad, Vehicle
from uavland.vehicle.params import N_LEGS, VehicleParams

ROOT = Path(__file__).resolve().parents[2]
URDF_DIR = ROOT / "urdf"
URDF_FILES = {"adaptive": URDF_DIR / "uav.urdf", "conventional": URDF_DIR / "conventional.urdf"}
ASSETS = Path(__file__).resolve().parents[1] / "assets"

# Masses read back from Pinocchio: the 12-digit URDF holds the Table 1 masses exactly (one or
# two digits), and Pinocchio's merging of fixed links adds and subtracts a few inertias of up to
# 16 kg, so the error is a few ulp of 16 kg (1.8e-14 seen); 1e-9 kg is the bound asked for.
MASS_TOL = 1e-9
# Footpad soles against (+-W, +-L, H): the nominal angles pass through 12-digit numbers in the
# URDF and summary() rounds to 12 decimals, so ~1e-12 m; 1e-9 m leaves a margin of ~1000.
POSITION_TOL = 1e-9
# ABA against a dense solve of CRBA + nonlinear effects, relative to max |a|. Both are backward
# stable; their difference is bounded by cond(M) * eps * |a|. cond(M) of the adaptive model is
# ~3e4 at random states (asserted below against COND_BOUND), so ~1e-11 at worst (2e-15 seen);
# 1e-10 is the bound asked for and still far below a modelling error (a missing term is O(1)).
ABA_REL_TOL = 1e-10
# cond(M) bound under which ABA_REL_TOL is justified: light footpads (0.1 kg, 3 cm) on a 16 kg
# fuselage make M poorly scaled but not ill-conditioned.
COND_BOUND = 1e6
# RNEA(q, v, ABA(q, v, tau)) against tau, relative to the size of the torque terms (max |tau|,
# |M a|, |nle|): RNEA recomputes M a + nle with a relative rounding of ~1e-15 (7e-14 seen
# relative to max |tau| alone); 1e-10 as for ABA.
RNEA_REL_TOL = 1e-10

N_STATES = 25
RNG_SEED = 20240602
GEARS = ["adaptive", "conventional"]

PAPER_COMPONENT_KEYS = {
    "Fuselage": "fuselage_mass_kg",
    "Hip arm": "hip_arm_mass_kg",
    "Femur arm": "femur_arm_mass_kg",
    "Tibia arm": "tibia_arm_mass_kg",
    "Metatarsus arm": "metatarsus_arm_mass_kg",
    "Shock absorber": "shock_absorber_mass_kg",
    "Footpad": "footpad_mass_kg",
    "Motor": "motor_mass_kg",
}
PAPER_COMPONENT_COUNTS = {name: (1 if name == "Fuselage" else 4) for name in PAPER_COMPONENT_KEYS}
PAPER_COMPONENT_COUNTS["Motor"] = 12
CONTACT_FRAMES = [f"leg{leg}_footpad_contact" for leg in range(1, N_LEGS + 1)]
SUMMARY_KEYS = {"total_mass_kg", "nq", "nv", "legs", "footpad_positions_body_m", "joint_names"}


def _paper_vehicle() -> Mapping[str, Any]:
    """Table 1 and section 3.1, from the project's transcription of the paper's figures."""
    return paper_targets()["vehicle"]


@pytest.fixture(scope="module")
def vehicles() -> dict[str, Vehicle]:
    return {"adaptive": Vehicle.paper(), "conventional": Vehicle.conventional()}


@pytest.fixture(params=GEARS)
def vehicle(request: pytest.FixtureRequest, vehicles: dict[str, Vehicle]) -> Vehicle:
    return vehicles[request.param]


def _random_state(
    model: pin.Model, gen: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random (q, v, tau): base anywhere with a random unit quaternion, joints within limits.

    q is built by hand because the free-flyer's position limits are infinite, which
    pin.randomConfiguration refuses; numpy's seeded generator also makes it reproducible.
    """
    q = np.empty(model.nq)
    q[:3] = gen.uniform(-1.0, 1.0, 3)
    quaternion = gen.normal(size=4)
    q[3:7] = quaternion / np.linalg.norm(quaternion)
    q[7:] = gen.uniform(model.lowerPositionLimit[7:], model.upperPositionLimit[7:])
    v = gen.normal(scale=2.0, size=model.nv)
    tau = gen.normal(scale=20.0, size=model.nv)
    return q, v, tau


# ------------------------------------------------------------------------------------------
# Masses
# ------------------------------------------------------------------------------------------


def test_total_mass_read_back_from_pinocchio(vehicle: Vehicle) -> None:
    assert pin.computeTotalMass(vehicle.model) == pytest.approx(32.8, abs=MASS_TOL)
    assert vehicle.total_mass == pytest.approx(_paper_vehicle()["total_mass_kg"], abs=MASS_TOL)


def test_mass_table_rows_equal_table_1(vehicle: Vehicle) -> None:
    paper = _paper_vehicle()
    rows = vehicle.mass_table()
    assert [row[0] for row in rows] == list(PAPER_COMPONENT_KEYS)
    for component, number, mass_each in rows:
        assert number == PAPER_COMPONENT_COUNTS[component], component
        assert mass_each == pytest.approx(paper[PAPER_COMPONENT_KEYS[component]], abs=MASS_TOL)


def test_link_masses_add_up_to_the_total(vehicle: Vehicle) -> None:
    masses = vehicle.link_masses()
    assert sum(masses.values()) == pytest.approx(vehicle.total_mass, abs=MASS_TOL)
    for frame in CONTACT_FRAMES:
        assert masses[frame] == 0.0  # the contact frames are massless


def test_conventional_has_the_same_mass_distribution(vehicles: dict[str, Vehicle]) -> None:
    adaptive, conventional = vehicles["adaptive"], vehicles["conventional"]
    assert conventional.total_mass == pytest.approx(adaptive.total_mass, abs=MASS_TOL)
    com_a = adaptive.center_of_mass(adaptive.nominal_configuration())
    com_c = conventional.center_of_mass(conventional.nominal_configuration())
    np.testing.assert_allclose(com_c, com_a, rtol=0, atol=POSITION_TOL)


# ------------------------------------------------------------------------------------------
# Structure
# ------------------------------------------------------------------------------------------


def test_adaptive_model_structure(vehicles: dict[str, Vehicle]) -> None:
    vehicle = vehicles["adaptive"]
    assert (vehicle.nq, vehicle.nv) == (23, 22)
    expected = tuple(f"leg{leg}_{j}" for leg in range(1, N_LEGS + 1) for j in LEG_JOINTS)
    assert vehicle.joint_names == expected
    assert vehicle.model.joints[1].shortname() == "JointModelFreeFlyer"
    assert [leg.number for leg in vehicle.legs] == [1, 2, 3, 4]
    for leg in vehicle.legs:
        for name, iq, iv in zip(leg.joint_names, leg.idx_q, leg.idx_v, strict=True):
            joint = vehicle.model.joints[vehicle.model.getJointId(name)]
            assert (joint.idx_q, joint.idx_v, joint.nq) == (iq, iv, 1)
    assert len(vehicle.absorbers) == N_LEGS
    assert [f.name for f in vehicle.footpads] == CONTACT_FRAMES
    assert all(f.radius == VehicleParams().footpad_radius for f in vehicle.footpads)


def test_conventional_model_structure(vehicles: dict[str, Vehicle]) -> None:
    vehicle = vehicles["conventional"]
    assert (vehicle.nq, vehicle.nv) == (7, 6)
    assert vehicle.joint_names == ()
    assert vehicle.legs == ()
    assert [f.name for f in vehicle.footpads] == CONTACT_FRAMES


def test_footpads_at_the_nominal_positions(vehicle: Vehicle) -> None:
    params = VehicleParams()
    expected = np.array([params.footpad_sole_nominal(leg) for leg in range(1, N_LEGS + 1)])
    np.testing.assert_allclose(vehicle.footpad_soles_body(), expected, rtol=0, atol=POSITION_TOL)


def test_conventional_footpads_equal_adaptive_nominal(vehicles: dict[str, Vehicle]) -> None:
    adaptive, conventional = vehicles["adaptive"], vehicles["conventional"]
    np.testing.assert_allclose(
        conventional.footpad_positions(conventional.nominal_configuration()),
        adaptive.footpad_positions(adaptive.nominal_configuration()),
        rtol=0,
        atol=POSITION_TOL,
    )


def test_footpad_positions_follow_the_base(vehicle: Vehicle) -> None:
    gen = np.random.default_rng(RNG_SEED + 1)
    q = vehicle.nominal_configuration()
    body = vehicle.footpad_positions(q)
    quaternion = gen.normal(size=4)
    q[:3] = gen.uniform(-1.0, 1.0, 3)
    q[3:7] = quaternion / np.linalg.norm(quaternion)
    placement = pin.XYZQUATToSE3(q[:7])
    expected = body @ placement.rotation.T + placement.translation
    np.testing.assert_allclose(vehicle.footpad_positions(q), expected, rtol=0, atol=1e-12)


# ------------------------------------------------------------------------------------------
# Pinocchio identities
# ------------------------------------------------------------------------------------------


def test_aba_equals_crba_solve_and_rnea_inverts_it(vehicle: Vehicle) -> None:
    model = vehicle.model
    data = model.createData()
    gen = np.random.default_rng(RNG_SEED + (0 if vehicle.gear == "adaptive" else 1))
    for _ in range(N_STATES):
        q, v, tau = _random_state(model, gen)
        a = pin.aba(model, data, q, v, tau).copy()
        mass_matrix = pin.crba(model, data, q).copy()
        mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T  # crba fills the upper
        np.linalg.cholesky(mass_matrix)  # symmetric positive definite
        assert np.linalg.cond(mass_matrix) < COND_BOUND
        nle = pin.nonLinearEffects(model, data, q, v).copy()
        a_ref = np.linalg.solve(mass_matrix, tau - nle)
        scale_a = np.max(np.abs(a_ref))
        np.testing.assert_allclose(a, a_ref, rtol=0, atol=ABA_REL_TOL * scale_a)
        tau_back = pin.rnea(model, data, q, v, a).copy()
        scale_tau = max(np.max(np.abs(tau)), np.max(np.abs(mass_matrix @ a)), np.max(np.abs(nle)))
        np.testing.assert_allclose(tau_back, tau, rtol=0, atol=RNEA_REL_TOL * scale_tau)


# ------------------------------------------------------------------------------------------
# The committed URDF files
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("gear", GEARS)
def test_committed_urdf_loads_in_pinocchio(gear: str) -> None:
    model = pin.buildModelFromUrdf(str(URDF_FILES[gear]), pin.JointModelFreeFlyer())
    assert model.nq == (23 if gear == "adaptive" else 7)
    assert pin.computeTotalMass(model) == pytest.approx(32.8, abs=MASS_TOL)
    for frame in CONTACT_FRAMES:
        assert model.existFrame(frame)


@pytest.mark.parametrize("gear", GEARS)
def test_committed_urdf_loads_in_yourdfpy(gear: str) -> None:
    yourdfpy = pytest.importorskip("yourdfpy")
    robot = yourdfpy.URDF.load(str(URDF_FILES[gear]), load_meshes=False)
    links = {link.name for link in robot.robot.links}
    assert set(CONTACT_FRAMES) <= links
    movable = [j.name for j in robot.robot.joints if j.type != "fixed"]
    assert len(movable) == (16 if gear == "adaptive" else 0)


@pytest.mark.parametrize("gear", GEARS)
def test_from_urdf_on_the_committed_files(gear: str) -> None:
    vehicle = Vehicle.from_urdf(URDF_FILES[gear], CONTACT_FRAMES, contact_radius=0.03)
    assert vehicle.total_mass == pytest.approx(32.8, abs=MASS_TOL)
    assert vehicle.n_footpads == N_LEGS
    assert vehicle.gear == "custom"
    assert vehicle.name == ("uavland_uav" if gear == "adaptive" else "uavland_uav_conventional")
    assert [f.leg for f in vehicle.footpads] == [1, 2, 3, 4]
    assert vehicle.urdf_text == URDF_FILES[gear].read_text()
    if gear == "conventional":  # neutral q is the nominal pose only without leg joints
        soles = vehicle.footpad_soles_body()
        expected = [VehicleParams().footpad_sole_nominal(leg) for leg in range(1, 5)]
        np.testing.assert_allclose(soles, expected, rtol=0, atol=POSITION_TOL)


def test_from_urdf_takes_one_radius_per_frame() -> None:
    radii = [0.01, 0.02, 0.03, 0.04]
    vehicle = Vehicle.from_urdf(URDF_FILES["conventional"], CONTACT_FRAMES, radii, name="x")
    assert [f.radius for f in vehicle.footpads] == radii
    assert vehicle.name == "x"


def test_from_urdf_on_a_foreign_urdf() -> None:
    frames = ["foot_fl", "foot_fr", "foot_hl", "foot_hr"]
    vehicle = Vehicle.from_urdf(ASSETS / "quad_box.urdf", frames, contact_radius=0.01)
    assert (vehicle.nq, vehicle.nv) == (8, 7)
    assert vehicle.total_mass == pytest.approx(2.5, abs=MASS_TOL)
    assert vehicle.mass_table() == [("Other", 2, pytest.approx(1.25, abs=MASS_TOL))]
    summary = vehicle.summary()
    assert summary["legs"] == 4
    assert summary["joint_names"] == ["leg_joint"]


def test_from_urdf_missing_file_raises_model_error(tmp_path: Path) -> None:
    with pytest.raises(ModelError, match="not found"):
        Vehicle.from_urdf(tmp_path / "nope.urdf", CONTACT_FRAMES)


def test_from_urdf_malformed_file_raises_model_error(tmp_path: Path) -> None:
    path = tmp_path / "bad.urdf"
    path.write_text("<robot name='broken'><link name='a'>")
    with pytest.raises(ModelError, match="cannot read"):
        Vehicle.from_urdf(path, CONTACT_FRAMES)


def test_from_urdf_missing_frame_raises_model_error() -> None:
    with pytest.raises(ModelError, match="leg9_footpad_contact"):
        Vehicle.from_urdf(URDF_FILES["adaptive"], [*CONTACT_FRAMES[:3], "leg9_footpad_contact"])


@pytest.mark.parametrize(
    "radius",
    [-0.01, float("nan"), float("inf"), [0.01, 0.02], [0.01] * 5, [0.01, 0.01, -1.0, 0.01]],
    ids=["negative", "nan", "inf", "too-few", "too-many", "one-negative"],
)
def test_from_urdf_bad_radius_raises_parameter_error(radius: Any) -> None:
    with pytest.raises(ParameterError) as info:
        Vehicle.from_urdf(URDF_FILES["conventional"], CONTACT_FRAMES, contact_radius=radius)
    assert info.value.field == "contact_radius"


def test_from_urdf_without_frames_raises_parameter_error() -> None:
    with pytest.raises(ParameterError) as info:
        Vehicle.from_urdf(URDF_FILES["conventional"], [])
    assert info.value.field == "contact_frames"


def test_from_urdf_accepts_a_numpy_scalar_radius() -> None:
    vehicle = Vehicle.from_urdf(URDF_FILES["conventional"], CONTACT_FRAMES, np.float32(0.03))
    assert vehicle.footpads[0].radius == pytest.approx(0.03)


def test_from_urdf_string_radius_raises_parameter_error() -> None:
    with pytest.raises(ParameterError):
        Vehicle.from_urdf(URDF_FILES["conventional"], CONTACT_FRAMES, "0.03")  # type: ignore[arg-type]


# ------------------------------------------------------------------------------------------
# The constructor's checks
# ------------------------------------------------------------------------------------------


def _footpad(model: pin.Model) -> Footpad:
    return Footpad(CONTACT_FRAMES[0], model.getFrameId(CONTACT_FRAMES[0]), 0.03, 1)


def test_constructor_needs_a_free_flyer_root() -> None:
    model = pin.buildModelFromUrdf(str(URDF_FILES["adaptive"]))  # root joint: leg1_hip1
    with pytest.raises(ModelError, match="free flyer"):
        Vehicle(model, name="x", footpads=[_footpad(model)])


def test_constructor_rejects_a_model_without_joints() -> None:
    model = pin.buildModelFromUrdf(str(URDF_FILES["conventional"]))
    with pytest.raises(ModelError):
        Vehicle(model, name="x", footpads=[_footpad(model)])


def test_constructor_needs_footpads(vehicles: dict[str, Vehicle]) -> None:
    with pytest.raises(ModelError, match="footpad"):
        Vehicle(vehicles["adaptive"].model, name="x", footpads=[])


def test_constructor_checks_the_nominal_shape(vehicles: dict[str, Vehicle]) -> None:
    model = vehicles["adaptive"].model
    with pytest.raises(ModelError, match="nominal_q"):
        Vehicle(model, name="x", footpads=[_footpad(model)], nominal_q=np.zeros(7))


# ------------------------------------------------------------------------------------------
# summary()
# ------------------------------------------------------------------------------------------


def test_summary_fields(vehicle: Vehicle) -> None:
    summary = vehicle.summary()
    assert SUMMARY_KEYS <= set(summary)
    json.dumps(summary)  # machine-readable as it is
    assert summary["total_mass_kg"] == pytest.approx(32.8, abs=MASS_TOL)
    assert (summary["nq"], summary["nv"]) == (vehicle.nq, vehicle.nv)
    assert summary["legs"] == N_LEGS
    assert summary["joint_names"] == list(vehicle.joint_names)


def test_summary_footpads_in_paper_axes(vehicle: Vehicle) -> None:
    params = VehicleParams()
    soles = np.array(vehicle.summary()["footpad_positions_body_m"])
    assert soles.shape == (N_LEGS, 3)
    # Paper axes X_b = -x, Y_b = y, Z_b = -z: the soles read (+-W, +-L, +H), leg 1 at (+W, -L).
    w, half_l, h = params.footpad_w, params.footpad_l, params.footpad_h
    expected = [(w, -half_l, h), (-w, -half_l, h), (-w, half_l, h), (w, half_l, h)]
    np.testing.assert_allclose(soles, expected, rtol=0, atol=POSITION_TOL)
    np.testing.assert_allclose(
        soles, to_paper_axes(vehicle.footpad_soles_body()), rtol=0, atol=POSITION_TOL
    )


# ------------------------------------------------------------------------------------------
# example-robot-data quadrupeds
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["solo12", "anymal"])
def test_from_urdf_loads_an_example_robot_data_quadruped(name: str) -> None:
    from uavland.errors import ModelError
    from uavland.robots import quadruped_urdf

    try:
        path, feet = quadruped_urdf(name)
    except ModelError as exc:
        pytest.skip(str(exc))
    vehicle = Vehicle.from_urdf(path, feet, contact_radius=0.02)
    assert vehicle.n_footpads == 4
    assert vehicle.nq == 7 + 12
    assert vehicle.total_mass > 0.0
    assert np.all(np.isfinite(vehicle.footpad_positions(vehicle.nominal_configuration())))
