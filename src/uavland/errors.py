"""The exception hierarchy of uavland.

Every error raised on purpose by uavland derives from :class:`UavlandError`, so callers can
catch the whole family at once. Messages name the input, its value and the allowed range.
"""

from __future__ import annotations

import shlex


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
    """The integration produced NaN/Inf or a runaway velocity.

    The fields say where; they are ``None`` when the raiser does not know them (a synthetic
    divergence, the RK4 reference). They are instance attributes, so a pickled copy (a sweep's
    worker process) keeps them.

    Args:
        message: What happened, with the time, the step and the coordinate.
        time: Simulated time of the state that failed the guard [s].
        step: Index of that state's step since the run's start (0: the initial state).
        coordinate: The offending coordinate, named as the message names it, e.g.
            ``"v[1] (base vy)"`` (None for a tunnelling footpad, which the message names).
        value: Its value there: NaN, +-Inf or beyond the runaway bound [m, rad, m/s or rad/s].

    Attributes:
        time: As the argument [s].
        step: As the argument.
        coordinate: As the argument.
        value: As the argument.
    """

    def __init__(
        self,
        message: str,
        *,
        time: float | None = None,
        step: int | None = None,
        coordinate: str | None = None,
        value: float | None = None,
    ) -> None:
        super().__init__(message)
        self.time = time
        self.step = step
        self.coordinate = coordinate
        self.value = value


class ContactError(SimulationDiverged):
    """A contact left its valid range: a footpad tunnelled through the terrain."""


class InitialPenetrationError(ParameterError):
    """The initial state has a footpad inside the terrain."""

    def __init__(self, message: str) -> None:
        super().__init__("state", message)


class TaskTimeout(UavlandError):
    """A simulation ran past its wall-clock budget (a sweep task's ``timeout``)."""


class StoreError(ParameterError):
    """A results store (``--db``) cannot be used: damaged, another application's, locked.

    A :class:`ParameterError` (the command line exits with status 2): the file given is
    refused before any work, or the sweep stops at the first read or write that fails.

    Attributes:
        path: The store's file.
    """

    def __init__(self, path: str, message: str, field: str = "--db") -> None:
        super().__init__(field, message)
        self.path = path


class StoreCorruptError(StoreError):
    """The store's file is damaged (SQLite reports a malformed image or a failed check).

    The message says how to recover: another ``--db``, ``uavland store check`` and
    ``uavland store repair``.
    """

    def __init__(self, path: str, detail: str, field: str = "--db") -> None:
        where = shlex.quote(path)
        super().__init__(
            path,
            f"{path!r} is damaged ({detail}); uavland neither reads nor writes it. Give "
            f"{field} another file to start afresh, or see what is readable with 'uavland "
            f"store check {where}' and save it into a fresh store with 'uavland store repair "
            f"{where}' (which keeps the damaged file beside it)",
            field,
        )
        self.detail = detail


class ForeignStoreError(StoreError):
    """The file is not a uavland results store (another application's, or not SQLite).

    It is refused before anything is written to it.
    """

    def __init__(self, path: str, why: str, field: str = "--db") -> None:
        advice = (
            f". Give {field} a new file name (it is created) or an existing results store"
            if field == "--db"
            else ""
        )
        super().__init__(
            path,
            f"{path!r} is not a uavland results store ({why}); it was left untouched{advice}",
            field,
        )
        self.why = why


class StableStepWarning(UserWarning):
    """The time step exceeds the estimated stable step of the stiffest element."""


class PhysicsMismatchWarning(UserWarning):
    """Physics fitted to one vehicle (the paper's 32.8 kg UAV) is used on another's mass."""
