"""The mapping between uavland's axes and the paper's body axes, stated once.

uavland works in a z-up world frame (gravity along -z) and a body frame with x forward, y left
and z up (the ROS convention), with its origin at the fuselage reference point. The paper's body
axes have Z_b pointing down. Its figures fix the rest: the slope rises towards +Y_b, a positive
V_Y moves the vehicle towards the rising side, roll is positive about +X_b. uavland keeps the
paper's Y axis and turns the other two::

    X_b = -x        Y_b = +y        Z_b = -z

(a rotation by 180 degrees about y, so both frames are right-handed). It follows that

* the paper's horizontal speed V_Y is uavland's ``v_y``;
* the paper's vertical speed V_Z (positive down, +1.5 m/s is a descent) is ``-v_z``;
* a slope rising towards +Y_b rises towards world +y (:class:`uavland.terrain.Slope` default);
* the paper's roll angle is the negative of the roll about uavland's +x axis: a positive paper
  roll lowers the +y side of the vehicle.

The scenario functions and the command line speak the paper's language (``vz`` is the descent
speed, ``roll_deg`` is the paper's roll); the state vectors and Pinocchio quantities are
uavland's own.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Diagonal of the (involutive) matrix taking uavland body coordinates to the paper's.
PAPER_AXES_SIGNS = np.array([-1.0, 1.0, -1.0])


def to_paper_axes(vector: ArrayLike) -> NDArray[np.float64]:
    """Express vectors given in uavland's axes in the paper's body axes.

    Args:
        vector: Array of shape (..., 3) in uavland's axes (x forward, y left, z up).

    Returns:
        The same vectors in the paper's axes (X_b = -x, Y_b = y, Z_b = -z).
    """
    return np.asarray(vector, dtype=float) * PAPER_AXES_SIGNS


def from_paper_axes(vector: ArrayLike) -> NDArray[np.float64]:
    """Express vectors given in the paper's body axes in uavland's axes (the inverse map)."""
    return np.asarray(vector, dtype=float) * PAPER_AXES_SIGNS


def paper_roll(roll_about_x: ArrayLike) -> NDArray[np.float64]:
    """Convert a roll angle about uavland's +x axis to the paper's roll (about X_b = -x)."""
    return -np.asarray(roll_about_x, dtype=float)
