"""Faulty robot models are refused as they are loaded, with a message naming what is wrong.

Each faulty URDF is the package's own ``urdf/uav.urdf`` (or a fixture of ``tests/assets``)
with one fault written into it in ``tmp_path``: a negative, NaN or zero mass, an inertia that
is not positive semi-definite or breaks the triangle inequality, a moving link without
``<inertial>``, all masses zero, a joint whose parent link does not exist, a file that is not
XML. :meth:`Vehicle.from_urdf` must raise :class:`ModelError` naming the file, the link and
the value, and ``uavland info`` must exit 2 with that one line. The shipped URDFs, the test
assets and the example-robot-data robots must still load.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from uavland.cli import EXIT_BAD_INPUT, main
from uavland.errors import ModelError
from uavland.robots import QUADRUPEDS, quadruped_urdf
from uavland.vehicle import Vehicle
from uavland.vehicle.checks import INERTIA_REL_TOL
from uavland.vehicle.model import Footpad

ROOT = Path(__file__).resolve().parents[2]
ASSETS = ROOT / "tests" / "assets"
SHIPPED = {
    "adaptive": ROOT / "urdf" / "uav.urdf",
    "conventional": ROOT / "urdf" / "conventional.urdf",
}
FEET = [f"leg{leg}_footpad_contact" for leg in range(1, 5)]
ASSET_FRAMES = {
    "ball.urdf": ["ball_contact"],
    "box4.urdf": ["corner_fl", "corner_fr", "corner_hl", "corner_hr"],
    "quad_box.urdf": ["foot_fl", "foot_fr", "foot_hl", "foot_hr"],
}
#: The paper's UAV weighs 32.8 kg; masses are sums of two-digit decimals (see test_vehicle.py).
MASS_TOL = 1e-9
#: A flat plate's moments satisfy I1 + I2 = I3 exactly; the loader accepts a file that misses
#: it by rounding (below INERTIA_REL_TOL of I3) and refuses one that misses it by more. These
#: factors put the two test files a decade on either side of the tolerance.
WITHIN_TOL = 0.1
BEYOND_TOL = 10.0

Mutation = Callable[[ET.Element], None]


# ------------------------------------------------------------------------------------------
# Helpers: one fault written into a copy of a URDF
# ------------------------------------------------------------------------------------------


def _link(robot: ET.Element, name: str) -> ET.Element:
    link = robot.find(f"link[@name='{name}']")
    assert link is not None, name
    return link


def _set_mass(name: str, value: str) -> Mutation:
    def mutate(robot: ET.Element) -> None:
        mass = _link(robot, name).find("inertial/mass")
        assert mass is not None
        mass.set("value", value)

    return mutate


def _set_inertia(name: str, **values: str) -> Mutation:
    def mutate(robot: ET.Element) -> None:
        inertia = _link(robot, name).find("inertial/inertia")
        assert inertia is not None
        for key, value in values.items():
            inertia.set(key, value)

    return mutate


def _drop_inertial(name: str) -> Mutation:
    def mutate(robot: ET.Element) -> None:
        link = _link(robot, name)
        inertial = link.find("inertial")
        assert inertial is not None
        link.remove(inertial)

    return mutate


def _all_masses_zero(robot: ET.Element) -> None:
    for mass in robot.iter("mass"):
        mass.set("value", "0")


def _missing_parent(robot: ET.Element) -> None:
    parent = robot.find("joint[@name='leg1_hip1']/parent")
    assert parent is not None
    parent.set("link", "no_such_link")


def _write(tmp_path: Path, name: str, source: Path, mutate: Mutation) -> Path:
    robot = ET.parse(source).getroot()
    mutate(robot)
    path = tmp_path / name
    ET.ElementTree(robot).write(path, encoding="utf-8", xml_declaration=True)
    return path


def _load_error(path: Path, frames: list[str] | None = None) -> str:
    with pytest.raises(ModelError) as info:
        Vehicle.from_urdf(path, FEET if frames is None else frames)
    message = str(info.value)
    assert "\n" not in message  # the CLI prints it as one line
    return message


# Fault id: (gear of the shipped file, mutation, link the message names, value it shows).
FAULTS: dict[str, tuple[str, Mutation, str, str]] = {
    "negative-mass": ("adaptive", _set_mass("fuselage", "-16"), "fuselage", "mass -16 kg"),
    "nan-mass": ("adaptive", _set_mass("leg2_femur", "nan"), "leg2_femur", "'nan'"),
    "inf-mass": ("adaptive", _set_mass("leg2_tibia", "inf"), "leg2_tibia", "'inf'"),
    "zero-mass": ("adaptive", _set_mass("leg3_tibia", "0"), "leg3_tibia", "mass 0 kg"),
    "negative-mass-on-fixed-link": (
        "adaptive",
        _set_mass("leg4_knee_motor", "-0.9"),
        "leg4_knee_motor",
        "mass -0.9 kg",
    ),
    "not-positive-definite": (
        "adaptive",
        _set_inertia("fuselage", ixx="-0.2"),
        "fuselage",
        "ixx=-0.2",
    ),
    "indefinite-products": (
        "adaptive",
        _set_inertia("leg1_femur", ixy="1"),
        "leg1_femur",
        "ixy=1",
    ),
    "not-positive-definite-on-fixed-link": (
        "conventional",
        _set_inertia("leg2_hip2_motor", iyy="-1"),
        "leg2_hip2_motor",
        "iyy=-1",
    ),
    "triangle-inequality": (
        "adaptive",
        _set_inertia("fuselage", izz="0.5"),
        "fuselage",
        "izz=0.5",
    ),
    "nan-inertia": ("adaptive", _set_inertia("leg1_tibia", iyz="nan"), "leg1_tibia", "'nan'"),
    "root-without-inertial": (
        "adaptive",
        _drop_inertial("fuselage"),
        "fuselage",
        "no <inertial>",
    ),
    "root-without-inertial-conventional": (
        "conventional",
        _drop_inertial("fuselage"),
        "fuselage",
        "no <inertial>",
    ),
    "moving-link-without-inertial": (
        "adaptive",
        _drop_inertial("leg1_femur"),
        "leg1_femur",
        "revolute joint 'leg1_hip2'",
    ),
    "all-masses-zero": ("adaptive", _all_masses_zero, "fuselage", "mass 0 kg"),
    "missing-parent-link": (
        "adaptive",
        _missing_parent,
        "leg1_hip1",
        "parent link [no_such_link] of joint [leg1_hip1] not found",
    ),
}


# ------------------------------------------------------------------------------------------
# Faulty URDFs are refused
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("fault", list(FAULTS))
def test_a_faulty_urdf_is_refused(tmp_path: Path, fault: str) -> None:
    gear, mutate, link, value = FAULTS[fault]
    path = _write(tmp_path, f"{fault}.urdf", SHIPPED[gear], mutate)
    message = _load_error(path)
    assert str(path) in message
    assert repr(link) in message or f"[{link}]" in message
    assert value in message


def test_all_masses_zero_lists_the_first_links_and_counts_the_rest(tmp_path: Path) -> None:
    path = _write(tmp_path, "zero.urdf", SHIPPED["adaptive"], _all_masses_zero)
    message = _load_error(path)
    # The fuselage and the 16 moving leg links have mass 0; three are listed.
    assert message.count("must be > 0") == 3
    assert "and 14 more" in message


def test_an_unparseable_urdf_is_refused_with_urdfdoms_reason(tmp_path: Path) -> None:
    text = SHIPPED["adaptive"].read_text()
    path = tmp_path / "truncated.urdf"
    path.write_text(text[: len(text) // 2])
    message = _load_error(path)
    assert str(path) in message
    assert "cannot read" in message
    assert "urdfdom: " in message  # the parser's reason, not only "not a valid URDF model"


def test_a_wrong_value_in_an_inertial_is_refused(tmp_path: Path) -> None:
    path = _write(tmp_path, "abc.urdf", SHIPPED["adaptive"], _set_mass("leg1_hip_arm", "abc"))
    message = _load_error(path)
    assert "'leg1_hip_arm'" in message
    assert "'abc'" in message


def test_urdfdoms_complaint_joins_the_message(tmp_path: Path) -> None:
    # urdfdom drops an inertial whose mass it cannot parse and carries on; what it printed
    # explains the refusal and so is part of the message, not left on stderr.
    path = _write(tmp_path, "nan.urdf", SHIPPED["adaptive"], _set_mass("fuselage", "nan"))
    message = _load_error(path)
    assert "urdfdom: " in message
    assert "Link [fuselage]" in message


# ------------------------------------------------------------------------------------------
# Bodies: links merged over fixed joints
# ------------------------------------------------------------------------------------------


def _quad_box(tmp_path: Path, name: str, mutate: Mutation) -> Path:
    return _write(tmp_path, name, ASSETS / "quad_box.urdf", mutate)


def _add_massless_root(with_trunk_mass: bool) -> Mutation:
    """A bare root link welded to the real base (KDL's convention), whose mass may be gone."""

    def mutate(robot: ET.Element) -> None:
        if not with_trunk_mass:
            _drop_inertial("base")(robot)
        robot.insert(0, ET.Element("link", name="root_frame"))
        joint = ET.SubElement(robot, "joint", name="root_weld", type="fixed")
        ET.SubElement(joint, "parent", link="root_frame")
        ET.SubElement(joint, "child", link="base")

    return mutate


def test_a_massless_root_welded_to_the_base_is_accepted(tmp_path: Path) -> None:
    path = _quad_box(tmp_path, "kdl.urdf", _add_massless_root(with_trunk_mass=True))
    vehicle = Vehicle.from_urdf(path, ASSET_FRAMES["quad_box.urdf"])
    assert vehicle.total_mass == pytest.approx(2.5, abs=MASS_TOL)


def test_a_moving_body_without_mass_anywhere_is_refused(tmp_path: Path) -> None:
    path = _quad_box(tmp_path, "massless_body.urdf", _add_massless_root(with_trunk_mass=False))
    message = _load_error(path, ASSET_FRAMES["quad_box.urdf"])
    assert str(path) in message
    assert "link 'root_frame'" in message
    assert "mass 0 kg" in message
    assert "fixed-joint subtree" in message


def test_a_massless_leaf_frame_with_an_empty_inertial_is_accepted(tmp_path: Path) -> None:
    def mutate(robot: ET.Element) -> None:
        inertial = ET.SubElement(_link(robot, "foot_fl"), "inertial")
        ET.SubElement(inertial, "mass", value="0")
        ET.SubElement(inertial, "inertia", ixx="0", ixy="0", ixz="0", iyy="0", iyz="0", izz="0")

    vehicle = Vehicle.from_urdf(_quad_box(tmp_path, "leaf.urdf", mutate), ["foot_fl"])
    assert vehicle.total_mass == pytest.approx(2.5, abs=MASS_TOL)


@pytest.mark.parametrize(("factor", "accepted"), [(WITHIN_TOL, True), (BEYOND_TOL, False)])
def test_the_triangle_inequality_tolerates_rounding_only(
    tmp_path: Path, factor: float, accepted: bool
) -> None:
    # The leg as a flat plate (ixx + iyy = izz), izz written too large by factor * tolerance.
    izz = (0.002 + 0.0001) * (1.0 + factor * INERTIA_REL_TOL)
    mutate = _set_inertia("leg", ixx="0.002", iyy="0.0001", izz=repr(izz))
    path = _quad_box(tmp_path, "plate.urdf", mutate)
    if accepted:
        Vehicle.from_urdf(path, ["foot_fl"])
    else:
        message = _load_error(path, ["foot_fl"])
        assert "link 'leg'" in message and "triangle inequality" in message


def _one_body_model(mass: float, moments: tuple[float, float, float]) -> pin.Model:
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    # From dynamic parameters (m, m c, Ixx, Ixy, Iyy, Ixz, Iyz, Izz): Pinocchio's checks in
    # pin.Inertia(...) would refuse the faulty tensors before the Vehicle sees them.
    ixx, iyy, izz = moments
    params = np.array([mass, 0.0, 0.0, 0.0, ixx, 0.0, iyy, 0.0, 0.0, izz])
    inertia = pin.Inertia.FromDynamicParameters(params)
    model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
    model.addFrame(pin.Frame("pad", joint, 0, pin.SE3.Identity(), pin.OP_FRAME))
    return model


@pytest.mark.parametrize(
    ("mass", "moments"),
    [
        (0.0, (1.0, 1.0, 1.0)),
        (-1.0, (1.0, 1.0, 1.0)),
        (math.nan, (1.0, 1.0, 1.0)),
        (1.0, (0.0, 1.0, 1.0)),
        (1.0, (-1.0, 1.0, 1.0)),
        (1.0, (math.nan, 1.0, 1.0)),
    ],
    ids=["zero-mass", "negative-mass", "nan-mass", "singular", "indefinite", "nan-inertia"],
)
def test_the_constructor_refuses_a_body_that_cannot_be_simulated(
    mass: float, moments: tuple[float, float, float]
) -> None:
    model = _one_body_model(mass, moments)
    pad = Footpad("pad", int(model.getFrameId("pad")), 0.0, 1)
    with pytest.raises(ModelError, match="model 'bad'"):
        Vehicle(model, name="bad", footpads=[pad])


# ------------------------------------------------------------------------------------------
# File descriptor 2 around the parser
# ------------------------------------------------------------------------------------------


def test_stderr_is_restored_after_a_refused_file(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    path = _write(tmp_path, "bad.urdf", SHIPPED["adaptive"], _missing_parent)
    _load_error(path)
    os.write(2, b"after the load\n")
    err = capfd.readouterr().err
    assert err == "after the load\n"  # urdfdom's text went into the message, fd 2 works


def test_urdfdoms_warnings_on_an_accepted_file_still_reach_stderr(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    # A box without a size: urdfdom drops the visual with an error line and builds the model.
    def mutate(robot: ET.Element) -> None:
        visual = ET.SubElement(_link(robot, "ball_contact"), "visual")
        ET.SubElement(ET.SubElement(visual, "geometry"), "box")

    path = _write(tmp_path, "visual.urdf", ASSETS / "ball.urdf", mutate)
    Vehicle.from_urdf(path, ["ball_contact"])
    os.write(2, b"after the load\n")
    err = capfd.readouterr().err
    assert "Box shape has no size attribute" in err
    assert err.endswith("after the load\n")


# ------------------------------------------------------------------------------------------
# The command line
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "fault", ["negative-mass", "nan-mass", "root-without-inertial", "missing-parent-link"]
)
def test_info_on_a_faulty_urdf_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], fault: str
) -> None:
    gear, mutate, link, value = FAULTS[fault]
    path = _write(tmp_path, f"{fault}.urdf", SHIPPED[gear], mutate)
    argv = ["info", "--urdf", str(path), "--contact-frames", ",".join(FEET)]
    assert main(argv) == EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("uavland: error: ")
    assert str(path) in lines[0] and value in lines[0]


# ------------------------------------------------------------------------------------------
# Valid models still load
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("gear", list(SHIPPED))
def test_the_shipped_urdfs_load(gear: str) -> None:
    vehicle = Vehicle.from_urdf(SHIPPED[gear], FEET, 0.03)
    assert vehicle.total_mass == pytest.approx(32.8, abs=MASS_TOL)


@pytest.mark.parametrize("gear", ["adaptive", "conventional"])
def test_the_paper_vehicle_builds(gear: str) -> None:
    assert Vehicle.paper(gear=gear).total_mass == pytest.approx(32.8, abs=MASS_TOL)  # type: ignore[arg-type]


@pytest.mark.parametrize("name", sorted(ASSET_FRAMES))
def test_the_test_assets_load(name: str) -> None:
    assert Vehicle.from_urdf(ASSETS / name, ASSET_FRAMES[name]).total_mass > 0.0


@pytest.mark.parametrize("name", sorted(QUADRUPEDS))
def test_the_example_robot_data_robots_load(name: str) -> None:
    try:
        path, feet = quadruped_urdf(name)
    except ModelError as exc:
        pytest.skip(str(exc))
    vehicle = Vehicle.from_urdf(path, list(feet), 0.02)
    assert vehicle.total_mass > 0.0
