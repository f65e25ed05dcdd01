"""The stability distance (paper eq. 5) against hand-computed polygons."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pinocchio as pin
import pytest

from uavland.errors import ParameterError
from uavland.stability import (
    convex_hull_ccw,
    stability_distance,
    stability_distances,
    stability_history,
)
from uavland.vehicle.model import Vehicle

#: Hand-computed distances are exact in binary up to a few ulps of 0.1-1 m.
EXACT_M = 1e-12

SQUARE = np.array([[-0.2, -0.3], [0.2, -0.3], [0.2, 0.3], [-0.2, 0.3]])  # the paper's W, L


def test_centre_of_the_paper_footprint() -> None:
    # distances to the four sides: 0.3, 0.2, 0.3, 0.2 [m]
    d = stability_distances(SQUARE, (0.0, 0.0))
    assert sorted(d) == pytest.approx([0.2, 0.2, 0.3, 0.3], abs=EXACT_M)
    assert stability_distance(SQUARE, (0.0, 0.0)) == pytest.approx(0.2, abs=EXACT_M)


@pytest.mark.parametrize(
    ("com", "expected"),
    [
        ((0.05, 0.1), 0.15),  # inside: nearest side x = 0.2
        ((0.2, 0.0), 0.0),  # on an edge
        ((0.2, 0.3), 0.0),  # on a vertex
        ((0.25, 0.0), -0.05),  # outside, beyond x = 0.2
        ((0.0, -0.4), -0.1),  # outside, beyond y = -0.3
    ],
)
def test_inside_edge_and_outside(com: tuple[float, float], expected: float) -> None:
    assert stability_distance(SQUARE, com) == pytest.approx(expected, abs=EXACT_M)


def test_any_vertex_order_gives_the_same_distance() -> None:
    rng = np.random.default_rng(3)
    com = (0.03, -0.07)
    reference = stability_distance(SQUARE, com)
    for perm in itertools.permutations(range(4)):
        assert stability_distance(SQUARE[list(perm)], com) == pytest.approx(reference, abs=EXACT_M)
    # a random quadrilateral: the support polygon is its convex hull
    pts = rng.uniform(-1, 1, size=(4, 2))
    hull = convex_hull_ccw(pts)
    area2 = sum(
        hull[i, 0] * hull[(i + 1) % len(hull), 1] - hull[(i + 1) % len(hull), 0] * hull[i, 1]
        for i in range(len(hull))
    )
    assert area2 > 0.0  # counter-clockwise


def test_a_triangle_against_the_formula() -> None:
    tri = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    # point (0.2, 0.2): distances 0.2 (y=0), 0.2 (x=0), (1 - 0.4)/sqrt 2 to the hypotenuse
    d = stability_distances(tri, (0.2, 0.2))
    assert sorted(d) == pytest.approx(sorted([0.2, 0.2, 0.6 / math.sqrt(2.0)]), abs=EXACT_M)


def test_degenerate_polygons_are_rejected() -> None:
    with pytest.raises(ParameterError):
        stability_distance([[0.0, 0.0], [1.0, 0.0]], (0.0, 0.0))
    with pytest.raises(ParameterError):
        stability_distance([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], (0.0, 0.0))


def _tipped(vehicle: Vehicle, roll: float) -> tuple[np.ndarray, np.ndarray]:
    """Footpads and centre of mass of the vehicle rolled about the x axis through leg 1-2's
    footpads (the side at y = -L), resting on that side."""
    q = vehicle.nominal_configuration()
    q[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(roll, 0.0, 0.0)).coeffs()
    model = vehicle.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    feet = np.array([data.oMf[f.frame_id].translation for f in vehicle.footpads])
    com = pin.centerOfMass(model, data, q, False)
    return feet, com


@pytest.mark.parametrize("gear", ["conventional", "adaptive"])
def test_overturn_detected_past_the_tipping_angle(gear: str) -> None:
    vehicle = Vehicle.paper(gear=gear)  # type: ignore[arg-type]
    feet, com = _tipped(vehicle, 0.0)
    # the tipping angle about the -y side: atan(horizontal / vertical) from its line to the CoM
    side = feet[:, 1].min()
    height = com[2] - feet[:, 2].min()
    tip = math.atan2(com[1] - side, height)
    for roll, stable in ((-tip + 0.01, True), (-tip - 0.01, False)):
        feet, com = _tipped(vehicle, roll)
        history = stability_history(np.array([0.0]), feet[None], com[None])
        assert bool(history.d_min[0] > 0.0) is stable
        assert history.overturned is (not stable)
    # the paper's rule of thumb for the conventional gear: atan(L / H) with H from the CoM
    if gear == "conventional":
        assert tip == pytest.approx(math.atan2(0.3, height), abs=1e-9)


def test_history_with_contact_flags() -> None:
    feet = np.zeros((2, 4, 3))
    feet[:, :, :2] = SQUARE
    com = np.zeros((2, 3))
    flags = np.array([[True] * 4, [True, True, False, False]])
    h = stability_history([0.0, 0.1], feet, com, contact=flags)
    assert h.d_min[0] == pytest.approx(0.2, abs=EXACT_M)
    assert h.d_min[1] == -np.inf  # two footpads span no polygon
    assert h.overturned and h.overturn_time == pytest.approx(0.1)
