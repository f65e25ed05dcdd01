"""Unit tests of uavland.axes: the map between uavland's axes and the paper's body axes."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from uavland.axes import PAPER_AXES_SIGNS, from_paper_axes, paper_roll, to_paper_axes

# The maps only flip signs, so they are exact; the rotation-matrix comparisons go through
# sin/cos of pi (1.2e-16), hence a few ulp.
ROTATION_TOL = 1e-15
RNG_SEED = 20240604


def rng(offset: int = 0) -> np.random.Generator:
    return np.random.default_rng(RNG_SEED + offset)


@pytest.mark.parametrize("shape", [(3,), (5, 3), (2, 4, 3)])
def test_to_and_from_are_inverses(shape: tuple[int, ...]) -> None:
    vectors = rng().normal(size=shape)
    np.testing.assert_array_equal(from_paper_axes(to_paper_axes(vectors)), vectors)
    np.testing.assert_array_equal(to_paper_axes(from_paper_axes(vectors)), vectors)
    assert to_paper_axes(vectors).shape == shape


def test_the_paper_axes_are_x_b_minus_x_y_b_y_z_b_minus_z() -> None:
    np.testing.assert_array_equal(to_paper_axes([1.0, 2.0, 3.0]), [-1.0, 2.0, -3.0])
    # The paper's vertical speed V_Z is positive down: a descent at 1.5 m/s.
    assert to_paper_axes([0.0, 0.0, -1.5])[2] == 1.5


def test_the_map_is_a_proper_rotation_about_y() -> None:
    matrix = np.diag(PAPER_AXES_SIGNS)
    assert np.linalg.det(matrix) == 1.0  # both frames are right-handed
    np.testing.assert_allclose(matrix, pin.utils.rpyToMatrix(0.0, np.pi, 0.0), atol=ROTATION_TOL)


def test_lists_and_ints_are_accepted_and_inputs_are_not_modified() -> None:
    vector = np.array([1.0, 2.0, 3.0])
    result = to_paper_axes(vector)
    assert result is not vector
    np.testing.assert_array_equal(vector, [1.0, 2.0, 3.0])
    assert to_paper_axes([1, 2, 3]).dtype == np.float64


@pytest.mark.parametrize("roll", [0.1, -0.3, 1.2])
def test_paper_roll_sign(roll: float) -> None:
    assert paper_roll(roll) == -roll
    # A positive paper roll lowers the vehicle's +y side: rotate the body about uavland's +x.
    angle = -roll  # the uavland roll that gives a paper roll of `roll`
    assert paper_roll(angle) == roll
    left_side = pin.utils.rpyToMatrix(angle, 0.0, 0.0) @ np.array([0.0, 1.0, 0.0])
    assert np.sign(left_side[2]) == -np.sign(roll)


def test_paper_roll_is_vectorised() -> None:
    rolls = rng(1).uniform(-1.0, 1.0, 7)
    np.testing.assert_array_equal(paper_roll(rolls), -rolls)
    np.testing.assert_array_equal(paper_roll(paper_roll(rolls)), rolls)
