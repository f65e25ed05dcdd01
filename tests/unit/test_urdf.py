"""Unit tests of uavland.vehicle.urdf: the committed files, structure and inertias."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from uavland.errors import ParameterError
from uavland.vehicle.checks import check_body_inertias, check_urdf_links
from uavland.vehicle.kinematics import LEG_JOINTS
from uavland.vehicle.params import N_LEGS, VehicleParams
from uavland.vehicle.urdf import save_urdf, write_urdf

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = {"adaptive": ROOT / "urdf/uav.urdf", "conventional": ROOT / "urdf/conventional.urdf"}
GEARS = list(COMMITTED)
EXTRA_FRAMES = ("footpad_contact", "absorber_upper", "absorber_lower")

# Inertia checks, relative to the largest principal moment: the URDF stores 12 significant
# digits, so a tensor that satisfies the triangle inequality with equality (a thin rod's
# I_axial + I_perp = I_perp) may miss it by ~1e-12 of its scale; 1e-9 tolerates that rounding
# and nothing physical (a real violation is a fraction of the moment).
INERTIA_REL_TOL = 1e-9
# Sum of the masses written in the XML: two-digit decimals, exact to 12 digits, added 53 times
# within half an ulp of 32 kg each (~4e-15 kg); 1e-9 kg is the mass tolerance used throughout.
MASS_TOL = 1e-9


def _tree(gear: str) -> ET.Element:
    return ET.fromstring(write_urdf(gear=gear))  # type: ignore[arg-type]


def _joints(root: ET.Element) -> dict[str, ET.Element]:
    return {j.get("name", ""): j for j in root.iter("joint")}


# ------------------------------------------------------------------------------------------
# The committed files are the writer's output
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("gear", GEARS)
def test_committed_urdf_is_up_to_date(gear: str) -> None:
    generated = write_urdf(VehicleParams(), gear)  # type: ignore[arg-type]
    committed = COMMITTED[gear].read_bytes()
    assert generated.encode() == committed, (
        f"{COMMITTED[gear].relative_to(ROOT)} is out of date with uavland.vehicle.urdf: "
        "run `make urdf` to regenerate it and commit the result"
    )


@pytest.mark.parametrize("gear", GEARS)
def test_output_is_deterministic(gear: str) -> None:
    assert write_urdf(gear=gear) == write_urdf(gear=gear)  # type: ignore[arg-type]
    assert write_urdf(VehicleParams(), gear) == write_urdf(None, gear)  # type: ignore[arg-type]


def test_default_gear_is_adaptive() -> None:
    assert write_urdf() == write_urdf(gear="adaptive")


@pytest.mark.parametrize("gear", GEARS)
def test_save_urdf_writes_the_same_text(tmp_path: Path, gear: str) -> None:
    path = save_urdf(tmp_path / "sub" / "uav.urdf", gear=gear)  # type: ignore[arg-type]
    assert path.read_text() == write_urdf(gear=gear)  # type: ignore[arg-type]


@pytest.mark.parametrize("gear", ["legged", "", "Adaptive", None])
def test_bad_gear_raises(gear: object) -> None:
    with pytest.raises(ParameterError) as info:
        write_urdf(gear=gear)  # type: ignore[arg-type]
    assert info.value.field == "gear"
    assert repr(gear) in str(info.value)


def test_params_change_the_output() -> None:
    heavier = VehicleParams().replace(fuselage_mass=17.0)
    assert write_urdf(heavier) != write_urdf()
    assert '<mass value="17"/>' in write_urdf(heavier)


# ------------------------------------------------------------------------------------------
# Structure
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("gear", GEARS)
def test_each_leg_has_its_four_joints(gear: str) -> None:
    joints = _joints(_tree(gear))
    expected_type = "revolute" if gear == "adaptive" else "fixed"
    for leg in range(1, N_LEGS + 1):
        for name in LEG_JOINTS:
            joint = joints[f"leg{leg}_{name}"]
            assert joint.get("type") == expected_type
            if gear == "adaptive":
                limit = joint.find("limit")
                assert limit is not None
                assert float(limit.get("lower", "nan")) < float(limit.get("upper", "nan"))
                axis = joint.find("axis")
                assert axis is not None
                assert axis.get("xyz") == ("0 0 1" if name == "hip1" else "0 1 0")
    movable = [n for n, j in joints.items() if j.get("type") != "fixed"]
    assert len(movable) == (4 * N_LEGS if gear == "adaptive" else 0)


@pytest.mark.parametrize("gear", GEARS)
def test_named_frames_exist(gear: str) -> None:
    root = _tree(gear)
    links = {link.get("name") for link in root.iter("link")}
    model = pin.buildModelFromXML(write_urdf(gear=gear), pin.JointModelFreeFlyer())  # type: ignore[arg-type]
    for leg in range(1, N_LEGS + 1):
        for suffix in EXTRA_FRAMES:
            name = f"leg{leg}_{suffix}"
            assert name in links
            assert model.existFrame(name)


@pytest.mark.parametrize("gear", GEARS)
def test_links_and_joints_form_a_tree(gear: str) -> None:
    root = _tree(gear)
    links = [link.get("name") for link in root.iter("link")]
    assert len(links) == len(set(links))
    children = [j.find("child").get("link") for j in root.iter("joint")]  # type: ignore[union-attr]
    parents = {j.find("parent").get("link") for j in root.iter("joint")}  # type: ignore[union-attr]
    assert len(children) == len(set(children)) == len(links) - 1
    assert set(links) - set(children) == {"fuselage"}
    assert parents <= set(links)


@pytest.mark.parametrize("gear", GEARS)
def test_every_massive_link_has_a_physical_inertia(gear: str) -> None:
    root = _tree(gear)
    massive = 0
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass = float(inertial.find("mass").get("value"))  # type: ignore[union-attr,arg-type]
        if mass <= 0.0:
            continue
        massive += 1
        element = inertial.find("inertia")
        assert element is not None, link.get("name")
        c = {k: float(element.get(k, "nan")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        tensor = np.array(
            [
                [c["ixx"], c["ixy"], c["ixz"]],
                [c["ixy"], c["iyy"], c["iyz"]],
                [c["ixz"], c["iyz"], c["izz"]],
            ]
        )
        principal = np.linalg.eigvalsh(tensor)
        assert principal.min() > 0.0, f"{link.get('name')}: not positive definite"
        a, b, cc = principal
        slack = INERTIA_REL_TOL * principal.max()
        for i1, i2, i3 in ((a, b, cc), (b, cc, a), (cc, a, b)):
            assert i1 + i2 >= i3 - slack, f"{link.get('name')}: triangle inequality"
    assert massive == 1 + N_LEGS * 9  # fuselage; per leg 6 parts and 3 motors


@pytest.mark.parametrize("gear", GEARS)
def test_the_written_urdf_passes_the_loaders_checks(gear: str) -> None:
    text = write_urdf(gear=gear)  # type: ignore[arg-type]
    model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    check_urdf_links(text, model, "write_urdf")  # raises ModelError on a fault
    check_body_inertias(model, "write_urdf")


@pytest.mark.parametrize("gear", GEARS)
def test_masses_in_the_xml_add_up_to_table_1(gear: str) -> None:
    total = sum(float(m.get("value", "nan")) for m in _tree(gear).iter("mass"))
    assert total == pytest.approx(VehicleParams().total_mass, abs=MASS_TOL)


def test_header_says_how_to_regenerate() -> None:
    text = write_urdf()
    assert text.startswith('<?xml version="1.0"?>\n')
    assert "Do not edit" in text.splitlines()[1]
