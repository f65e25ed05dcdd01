"""The physical parameters of a simulation, bundled: contact, friction, absorbers, servos.

The paper gives none of these values. The defaults are physically plausible starting values
(their reasons are in each class's docstring and in ``docs/physics.rst``); the calibration
against the paper's published figures replaces them in :meth:`Physics.paper`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from uavland.absorber import AbsorberParams
from uavland.actuators import ServoParams
from uavland.constants import STANDARD_GRAVITY
from uavland.contact import ContactParams, FrictionParams
from uavland.errors import ParameterError

#: Contact damping fitted to the paper's step peak (``uavland calibrate``, 2026-12-15) [N s/m].
PAPER_CONTACT_DAMPING = 1763.0


@dataclass(frozen=True, kw_only=True, slots=True)
class Physics:
    """Everything a :class:`~uavland.simulation.Simulation` needs beyond the vehicle.

    Attributes:
        contact: Normal contact law.
        friction: Stribeck friction.
        absorber: Shock-absorber law.
        servo: Motor joint control.
        gravity: Gravitational acceleration g [m/s^2], acting along -z.
        max_speed: Any generalized velocity beyond this is a runaway [m/s or rad/s].
    """

    contact: ContactParams = field(default_factory=ContactParams)
    friction: FrictionParams = field(default_factory=FrictionParams)
    absorber: AbsorberParams = field(default_factory=AbsorberParams)
    servo: ServoParams = field(default_factory=ServoParams)
    gravity: float = STANDARD_GRAVITY
    max_speed: float = 1.0e3

    def __post_init__(self) -> None:
        for name, kind in (
            ("contact", ContactParams),
            ("friction", FrictionParams),
            ("absorber", AbsorberParams),
            ("servo", ServoParams),
        ):
            if not isinstance(getattr(self, name), kind):
                raise ParameterError(
                    name, f"must be a {kind.__name__}, got {getattr(self, name)!r}"
                )
        if not (math.isfinite(self.gravity) and self.gravity >= 0.0):
            raise ParameterError("gravity", f"must be >= 0 [m/s^2], got {self.gravity!r}")
        if not (math.isfinite(self.max_speed) and self.max_speed > 0.0):
            raise ParameterError("max_speed", f"must be > 0, got {self.max_speed!r}")

    @classmethod
    def paper(cls) -> Physics:
        """The physics of the paper's UAV: the defaults with the calibrated values.

        Calibrated (``uavland calibrate``, see :mod:`uavland.calibration`): the contact
        damping D = 1763 N s/m, fitted to the leg-1 peak of the drop on the 0.05 m step
        (2644 N). The friction level could not be fitted to the flat-ground boundary (1.728
        m/s) within mu_s <= 1.2: uavland's vehicle stays up to several m/s (docs/validation),
        so the friction keeps its starting values.
        """
        return cls(contact=ContactParams(damping=PAPER_CONTACT_DAMPING))

    def replace(self, **changes: Any) -> Physics:
        """A copy with some fields changed."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Nested plain dictionary of all parameters."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Physics:
        """Rebuild from :meth:`to_dict` (a missing group keeps its defaults).

        Raises:
            ParameterError: An unknown group or field, or a value its class refuses.
        """
        groups = {
            "contact": ContactParams,
            "friction": FrictionParams,
            "absorber": AbsorberParams,
            "servo": ServoParams,
        }
        known = set(groups) | {"gravity", "max_speed"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ParameterError(unknown[0], f"is not a Physics field (known: {sorted(known)})")
        kwargs: dict[str, Any] = {}
        for name, kind in groups.items():
            if name in data:
                fields = dict(data[name])
                if name == "friction" and "v_eps" in fields:
                    # the regularised friction's speed band: the elasto-plastic friction needs
                    # none (a file written before it still loads, with the new model)
                    warnings.warn(
                        "friction.v_eps is ignored: friction now sticks through the pad's "
                        "tangential stiffness (FrictionParams.stiffness)",
                        DeprecationWarning,
                        stacklevel=2,
                    )
                    del fields["v_eps"]
                try:
                    kwargs[name] = kind(**fields)
                except TypeError as exc:
                    raise ParameterError(name, f"has an unknown field: {exc}") from exc
        for name in ("gravity", "max_speed"):
            if name in data:
                kwargs[name] = float(data[name])
        return cls(**kwargs)
