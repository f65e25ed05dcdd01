"""Shared fixtures: the tiny fixture URDFs of tests/assets and the paper's vehicle."""

from __future__ import annotations

from pathlib import Path

import pytest

from uavland.vehicle.model import Vehicle

ASSETS = Path(__file__).resolve().parent / "assets"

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
