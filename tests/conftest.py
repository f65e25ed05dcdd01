"""Shared fixtures: the tiny fixture URDFs of tests/assets and the paper's vehicle.

Also a guard that the repository stands alone: an audit hook records every file this test
process opens *beside* the checkout (in its parent directory but outside it, where a
project's machines may keep folders that a fresh clone does not have), and any test that
opens one fails. Interpreter, virtual-environment, temporary and per-user dot
directories are not "beside" the checkout even when they happen to live in its parent.
"""

from __future__ import annotations

import os
import site
import sys
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from uavland.vehicle.model import Footpad, Vehicle

ASSETS = Path(__file__).resolve().parent / "assets"
ROOT = Path(__file__).resolve().parents[1]


def _allowed_prefixes() -> tuple[str, ...]:
    places = [sys.prefix, sys.base_prefix, sys.exec_prefix, tempfile.gettempdir()]
    places += site.getsitepackages() + [site.getusersitepackages()]
    home = Path.home()
    if home.is_dir():
        places += [str(p) for p in home.iterdir() if p.name.startswith(".")]
    prefixes = (os.path.realpath(p) + os.sep for p in places)
    # A place that holds the checkout's parent (a clone in /tmp) allows nothing beside it.
    return tuple(p for p in prefixes if not _BESIDE.startswith(p))


_BESIDE = os.path.realpath(ROOT.parent) + os.sep
_INSIDE = os.path.realpath(ROOT) + os.sep
_ALLOWED = _allowed_prefixes()
#: Files opened beside the checkout since the session started (see the module docstring).
OPENED_BESIDE: list[str] = []


def _audit(event: str, args: tuple[object, ...]) -> None:
    if event != "open" or not args or not isinstance(args[0], (str, bytes, os.PathLike)):
        return
    path = os.path.abspath(os.fsdecode(args[0]))
    if path.startswith(_BESIDE) and not path.startswith(_INSIDE):
        if not path.startswith(_ALLOWED):
            OPENED_BESIDE.append(path)


sys.addaudithook(_audit)


@pytest.fixture(autouse=True)
def _stays_in_repository(request: pytest.FixtureRequest) -> object:
    """Fail a test that opened a file beside the checkout (see the module docstring)."""
    before = len(OPENED_BESIDE)
    yield
    opened = OPENED_BESIDE[before:]
    if opened:
        pytest.fail(
            f"opened {sorted(set(opened))} beside the repository: a fresh clone has nothing "
            "there (use uavland's own data)"
        )


#: The ball fixture (ball.urdf): a 1 kg solid sphere of radius 0.05 m, contact frame at its centre.
BALL_RADIUS_M = 0.05
#: The box4 fixture (box4.urdf): a rigid 4 kg box with a contact frame at each bottom corner,
#: 0.05 m below the body origin; small contact spheres.
BOX4_CORNERS = ("corner_fl", "corner_fr", "corner_hl", "corner_hr")
BOX4_CONTACT_RADIUS_M = 0.01


@pytest.fixture(scope="session")
def assets() -> Path:
    """The folder of the fixture URDFs."""
    return ASSETS


@pytest.fixture(scope="session")
def ball() -> Vehicle:
    """The ball fixture as a vehicle with one contact sphere of the ball's radius."""
    return Vehicle.from_urdf(ASSETS / "ball.urdf", ["ball_contact"], BALL_RADIUS_M)


@pytest.fixture(scope="session")
def box4() -> Vehicle:
    """The box4 fixture as a vehicle with four small contact spheres at its bottom corners."""
    return Vehicle.from_urdf(ASSETS / "box4.urdf", list(BOX4_CORNERS), BOX4_CONTACT_RADIUS_M)


@pytest.fixture(scope="session")
def paper_vehicle() -> Vehicle:
    """The paper's UAV with its adaptive gear (built once: the URDF is generated)."""
    return Vehicle.paper()


@pytest.fixture(scope="session")
def every_joint_vehicle() -> Vehicle:
    """A free-flying trunk and a tree of every joint kind the kernel takes, one foot.

    See :func:`_every_joint_vehicle`.
    """
    return _every_joint_vehicle(branch_feet=False)


@pytest.fixture(scope="session")
def every_joint_three_feet_vehicle() -> Vehicle:
    """The same tree with three feet: at the end of each branch and halfway down the second.

    The second branch's two feet share two joints, so their Delassus block has terms from
    joints below the root.
    """
    return _every_joint_vehicle(branch_feet=True)


def _every_joint_vehicle(branch_feet: bool) -> Vehicle:
    """A free-flying trunk and a tree of every joint kind the kernel takes.

    Revolute and prismatic joints about coordinate axes and unaligned ones, rotated and
    unrotated placements, random inertias, and a second branch off the trunk.
    """
    model = pin.Model()
    rng = np.random.default_rng(3)
    pin.seed(3)  # Pinocchio's own generator (Inertia.Random, SE3.Random): the same model each run

    def inertia() -> pin.Inertia:
        return pin.Inertia.Random()

    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(root, inertia(), pin.SE3.Identity())
    joints = [
        pin.JointModelRX(),
        pin.JointModelRY(),
        pin.JointModelRZ(),
        pin.JointModelRevoluteUnaligned(*(rng.normal(size=3) / np.linalg.norm([1, 1, 1]))),
        pin.JointModelPX(),
        pin.JointModelPY(),
        pin.JointModelPZ(),
        pin.JointModelPrismaticUnaligned(*(np.array([1.0, 2.0, -0.5]) / np.sqrt(5.25))),
    ]
    parent = root
    ends = []
    for i, joint in enumerate(joints):
        placement = pin.SE3.Random() if i % 2 else pin.SE3(np.eye(3), rng.normal(size=3))
        # a second branch off the trunk halfway, so the tree is not a single chain
        jparent = root if i == 4 else parent
        parent = model.addJoint(jparent, joint, placement, f"j{i}")
        model.appendBodyToJoint(parent, inertia(), pin.SE3.Identity())
        ends.append(parent)
    model.lowerPositionLimit[7:] = -1.0  # [rad or m]
    model.upperPositionLimit[7:] = 1.0
    frame = model.addFrame(
        pin.Frame("foot", parent, 0, pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.1])), pin.OP_FRAME)
    )
    feet = [Footpad("foot", int(frame), 0.02, 1)]
    if branch_feet:
        for name, joint in (("foot_a", ends[3]), ("foot_b", ends[5])):
            placement = pin.SE3(np.eye(3), np.array([0.05, 0.0, -0.1]))
            f = model.addFrame(pin.Frame(name, joint, 0, placement, pin.OP_FRAME))
            feet.append(Footpad(name, int(f), 0.02, len(feet) + 1))
    return Vehicle(model, name="synthetic", footpads=feet)
