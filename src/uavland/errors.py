"""The exception hierarchy of uavland.

Every error raised on purpose by uavland derives from :class:`UavlandError`, so callers can
catch the whole family at once. Messages name the input, its value and the allowed range.
"""

from __future__ import annotations


class UavlandError(Exception):
    """Root of all uavland errors."""


class ParameterError(UavlandError, ValueError):
    """A parameter is out of its allowed range or of the wrong shape.

    Attributes:
        field: Name of the offending parameter (dataclass field or argument).
    """

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field


class ModelError(UavlandError):
    """A robot model (URDF, frames, joints) is missing something uavland needs."""


class TerrainError(ParameterError):
    """A terrain definition is invalid (NaN heights, non-monotone grid axes, ...)."""


class KinematicsError(UavlandError):
    """A leg target is outside the reachable workspace or the joint limits."""


class AdaptationError(UavlandError):
    """The adaptive gear cannot put all footpads on the terrain within its limits.

    Attributes:
        leg: The leg number (1 to 4) that fails, or ``None`` when the terrain as a whole is
            beyond the limit (e.g. a slope steeper than the gear allows).
    """

    def __init__(self, message: str, leg: int | None = None) -> None:
        super().__init__(message)
        self.leg = leg


class SimulationDiverged(UavlandError):
    """The integration produced NaN/Inf or a runaway velocity."""


class ContactError(SimulationDiverged):
    """A contact left its valid range: a footpad tunnelled through the terrain."""


class InitialPenetrationError(ParameterError):
    """The initial state has a footpad inside the terrain."""

    def __init__(self, message: str) -> None:
        super().__init__("state", message)


class StableStepWarning(UserWarning):
    """The time step exceeds the estimated stable step of the stiffest element."""
