"""Dotted parameter paths: set ``friction.mu_s``, ``vehicle.fuselage_mass`` or ``vz``.

A sweep's uncertain parameters (:mod:`uavland.sweep.montecarlo`) and a sensitivity study's
varied ones (:mod:`uavland.sensitivity`) are named the same way: ``GROUP.FIELD`` of the
physics (``contact``, ``friction``, ``absorber``, ``servo``), ``vehicle.FIELD`` of the
:class:`~uavland.vehicle.params.VehicleParams`, a top-level physics field (``gravity``,
``max_speed``), the descent speed ``vz``, or one of the :data:`ALIASES`.
:func:`apply_parameters` sets them on the JSON forms of the physics and the vehicle, and
validates the result.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

from uavland.errors import ParameterError
from uavland.sweep.tasks import physics_from_dict
from uavland.vehicle.params import VehicleParams

#: Short names of uncertain parameters.
ALIASES = {"mu_s": "friction.mu_s", "mass": "vehicle.fuselage_mass", "vz": "vz"}
_PHYSICS_GROUPS = ("contact", "friction", "absorber", "servo")


def parameter_path(name: str) -> str:
    """The dotted path a parameter name stands for (validated; an alias expanded)."""
    path = ALIASES.get(name, name)
    head, _, tail = path.partition(".")
    if path == "vz":
        return path
    if head == "vehicle" and tail in VehicleParams.__dataclass_fields__:
        return path
    if head in _PHYSICS_GROUPS and tail:
        return path
    if head in ("gravity", "max_speed") and not tail:
        return path
    raise ParameterError(
        "--uncertain",
        f"unknown parameter {name!r}: use mu_s, mass, vz, a physics field such as "
        "contact.damping, or vehicle.FIELD",
    )


def apply_parameters(
    physics: Mapping[str, Any], vehicle: Mapping[str, Any], vz: float, values: Mapping[str, float]
) -> tuple[dict[str, Any], dict[str, Any], float]:
    """Physics dict, vehicle dict and vz with some parameters set (validated)."""
    ph = json.loads(json.dumps(physics))
    ve = dict(vehicle)
    for name, value in values.items():
        path = parameter_path(name)
        head, _, tail = path.partition(".")
        if path == "vz":
            vz = float(value)
        elif head == "vehicle":
            ve[tail] = float(value)
        elif not tail:
            ph[head] = float(value)
        else:
            if tail == "mu_s" and head == "friction":
                old = float(ph["friction"]["mu_s"])
                if old > 0.0:
                    ph["friction"]["mu_m"] = float(ph["friction"]["mu_m"]) * float(value) / old
            if tail not in ph[head]:
                raise ParameterError("--uncertain", f"{head} has no field {tail!r}")
            ph[head][tail] = float(value)
    # Validate now (a bad draw is an input error, not a failed simulation).
    physics_from_dict(ph)
    VehicleParams.from_dict(ve)
    if not (math.isfinite(vz) and vz >= 0.0):
        raise ParameterError("vz", f"must be a descent speed >= 0 [m/s], got {vz!r}")
    return ph, ve, vz


__all__ = ["ALIASES", "apply_parameters", "parameter_path"]
