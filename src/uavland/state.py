"""A simulation state (:class:`State`): time, configuration, velocity, the footpads' contact.

Its own module, below the engine (:mod:`uavland.simulation` runs from one) and the
trajectory (:meth:`uavland.trajectory.Trajectory.state` gives one back), so that neither
imports the other for it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, slots=True)
class State:
    """A simulation state.

    Attributes:
        t: Time [s].
        q: Configuration (Pinocchio's: base position, base quaternion x y z w, joints).
        v: Velocity (Pinocchio's: base linear and angular velocity in the base frame, joints).
        contact: The footpads' contact state, (n_footpads, 8): friction mode (-1 no contact, 0
            sticking, 1 sliding), the anchor of the pad's tangential spring (world, 3), the
            slider's velocity (3) [m/s] and the contact's age [s], see
            :mod:`uavland.contact_step`; None for a state without contact (its footpads must
            start clear of the terrain).

    The arrays are read-only copies of those given (floats).
    """

    t: float
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    contact: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        """Hold read-only float copies of the arrays (a state never changes once made)."""
        for name in ("q", "v", "contact"):
            value = getattr(self, name)
            if value is not None:
                array = np.array(value, dtype=float)
                array.flags.writeable = False
                object.__setattr__(self, name, array)


__all__ = ["State"]
