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
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from uavland.absorber import AbsorberParams
from uavland.actuators import ServoParams
from uavland.constants import STANDARD_GRAVITY
from uavland.contact import ContactParams, FrictionParams, _check
from uavland.errors import ParameterError, PhysicsMismatchWarning

if TYPE_CHECKING:
    from uavland.vehicle.model import Vehicle

#: Contact damping fitted to the paper's step peak (``uavland calibrate``, 2026-12-15) [N s/m].
PAPER_CONTACT_DAMPING = 1763.0
#: Mass of the vehicle :meth:`Physics.paper` was fitted to: the paper's UAV [kg].
PAPER_VEHICLE_MASS = 32.8
#: The fitted physics warns on a vehicle whose mass is off the fitted one by more than this
#: (relative) [-]: the static penetration goes as the load^(2/3) and the damping ratio as
#: 1 / sqrt(mass), so 20 % is a change of about 13 % and 10 % in each.
MASS_MISMATCH_TOLERANCE = 0.2
#: Default static penetration of :meth:`Physics.for_vehicle` [m]: 0.5 mm under the weight,
#: a hard ground and a firm footpad (the paper's fitted UAV sits 0.25 mm deep).
DEFAULT_STATIC_PENETRATION_M = 5e-4
#: Default damping ratio of the footpad's normal and tangential modes [-]: critical.
DEFAULT_CONTACT_DAMPING_RATIO = 1.0
#: Mindlin's ratio of tangential to normal stiffness of an elastic sphere contact,
#: 2 (1 - nu) / (2 - nu), at Poisson's ratio nu = 0.3 [-].
MINDLIN_STIFFNESS_RATIO = 2.0 * (1.0 - 0.3) / (2.0 - 0.3)
#: The kinetic friction coefficient of :meth:`Physics.for_vehicle`, relative to mu_s [-]: the
#: ratio of the defaults (0.6 / 0.8).
KINETIC_TO_STATIC_FRICTION = 0.75
_warned: set[tuple[str, float]] = set()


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

    @classmethod
    def for_vehicle(
        cls,
        vehicle: Vehicle,
        *,
        static_penetration: float = DEFAULT_STATIC_PENETRATION_M,
        damping_ratio: float = DEFAULT_CONTACT_DAMPING_RATIO,
        mu: float = FrictionParams().mu_s,
        gravity: float = STANDARD_GRAVITY,
        **changes: Any,
    ) -> Physics:
        """Contact and friction that fit a vehicle's weight and footpads.

        With W = m g / n the weight share of one of the n footpads [N]:

        * Hertz stiffness ``K = W / delta_s^1.5`` [N/m^1.5]: the vehicle at rest on level
          ground sinks ``delta_s`` into it (``F_n = K delta^1.5``, :mod:`uavland.contact`);
        * the normal law linearised there, ``k_n = dF_n/d delta = 1.5 W / delta_s`` [N/m];
        * Kelvin-Voigt damping ``D = 2 zeta sqrt(k_n m_eff)`` [N s/m], with ``m_eff`` the
          footpad's effective mass along the vertical [kg], ``1 / (e_z^T J M^-1 J^T e_z)`` at
          the nominal pose (J the footpad's translation Jacobian, M the mass matrix, the
          joints free), averaged over the footpads: the pad's normal mode has damping ratio
          zeta;
        * the pad's tangential stiffness ``k_t = 2 (1 - nu) / (2 - nu) k_n`` [N/m] (Mindlin's
          ratio for a sphere, nu = 0.3) and damping ``c_t = 2 zeta sqrt(k_t m_eff)`` [N s/m];
        * Stribeck friction ``mu_s = mu``, ``mu_m = 0.75 mu`` and the default ``v_m``.

        Everything else (absorbers, servos, max speed) keeps its default.

        Args:
            vehicle: The vehicle.
            static_penetration: delta_s [m], > 0 (default 0.5 mm; keep it well below the
                footpads' radius).
            damping_ratio: zeta [-], >= 0.
            mu: Static friction coefficient mu_s [-].
            gravity: g [m/s^2], > 0.
            **changes: Other :class:`Physics` fields (``servo=...``, ``absorber=...``).

        Raises:
            ParameterError: A value out of its range.
        """
        _check("static_penetration", static_penetration, positive=True, allow_zero=False)
        _check("damping_ratio", damping_ratio, positive=True)
        _check("mu", mu, positive=True)
        _check("gravity", gravity, positive=True, allow_zero=False)
        share = vehicle.total_mass * gravity / vehicle.n_footpads  # [N]
        stiffness = share / static_penetration**1.5
        k_normal = 1.5 * share / static_penetration
        m_eff = footpad_effective_mass(vehicle)
        k_tangent = MINDLIN_STIFFNESS_RATIO * k_normal
        contact = ContactParams(
            stiffness=stiffness, damping=2.0 * damping_ratio * math.sqrt(k_normal * m_eff)
        )
        friction = FrictionParams(
            mu_s=mu,
            mu_m=KINETIC_TO_STATIC_FRICTION * mu,
            stiffness=k_tangent,
            damping=2.0 * damping_ratio * math.sqrt(k_tangent * m_eff),
        )
        return cls(contact=contact, friction=friction, gravity=gravity, **changes)

    def check_fits(self, vehicle: Vehicle) -> None:
        """Warn (once per vehicle) when the paper's fitted contact is used on another mass.

        Warns with :class:`~uavland.errors.PhysicsMismatchWarning` when the contact is
        :meth:`paper`'s and the vehicle's mass is more than 20 % off the paper's 32.8 kg.
        """
        if self.contact != _PAPER_CONTACT:
            return
        mass = vehicle.total_mass
        if abs(mass / PAPER_VEHICLE_MASS - 1.0) <= MASS_MISMATCH_TOLERANCE:
            return
        key = (vehicle.name, round(mass, 9))
        if key in _warned:
            return
        _warned.add(key)
        share = mass * STANDARD_GRAVITY / vehicle.n_footpads  # [N] on one footpad
        sink = (share / self.contact.stiffness) ** (2.0 / 3.0)  # [m] Hertz at rest
        warnings.warn(
            f"Physics.paper() was fitted to the paper's {PAPER_VEHICLE_MASS:g} kg UAV, and "
            f"vehicle {vehicle.name!r} weighs {mass:.4g} kg: its contact would sink {sink:.3g}"
            " m and its damping would not fit; use Physics.for_vehicle(vehicle, "
            "static_penetration=..., damping_ratio=..., mu=...)",
            PhysicsMismatchWarning,
            stacklevel=3,
        )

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


_PAPER_CONTACT = Physics.paper().contact


def footpad_effective_mass(vehicle: Vehicle, q: Any = None) -> float:
    """Mean vertical effective mass of the footpads at a configuration [kg].

    ``1 / (e_z^T J M^-1 J^T e_z)`` for each footpad (J its translation Jacobian in the world
    frame, M the joint-space mass matrix, the joints free), averaged over the footpads.

    Args:
        vehicle: The vehicle.
        q: Configuration; default the nominal one.
    """
    model = vehicle.model
    data = model.createData()
    q = vehicle.nominal_configuration() if q is None else np.asarray(q, dtype=float)
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    mass_matrix = np.triu(pin.crba(model, data, q))  # the upper triangle is filled
    minv = np.linalg.inv(mass_matrix + np.triu(mass_matrix, 1).T)
    masses = []
    for pad in vehicle.footpads:
        jac = pin.getFrameJacobian(model, data, pad.frame_id, pin.LOCAL_WORLD_ALIGNED)[2]
        masses.append(1.0 / float(jac @ minv @ jac))
    return float(np.mean(masses))
