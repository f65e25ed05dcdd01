"""The shock absorber across each ankle (paper eq. 4), with preload and end stops.

The absorber is a spring-damper between its two attachment points, on the tibia and on the
metatarsus. Its stroke delta [m] is positive in compression: delta = L0 - L with L0 the length
at full extension (the ankle at rest) and L the current length. The force, positive when it
pushes the attachments apart, is

    F = F0 + K delta + D delta_dot                       (paper eq. 4 with a preload F0)
      + K_stop * min(delta, 0) + D_stop * delta_dot * [delta < 0]         extension stop
      + K_stop * max(delta - s_max, 0) + D_stop * delta_dot * [delta > s_max]   compression stop

The preload holds the unloaded leg on the extension stop, where the ankle rests, so the leg
keeps its shape in flight; the stiff stops bound the stroke to [0, s_max]. Its generalized force
goes through the Jacobians of the two attachment points (the step kernel does that).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb

from uavland.contact import _check


@dataclass(frozen=True, kw_only=True, slots=True)
class AbsorberParams:
    """Spring-damper law of the shock absorbers (same for the four legs).

    Attributes:
        stiffness: Spring rate K [N/m].
        damping: Damping D [N s/m].
        preload: Spring force at full extension F0 [N].
        stop_stiffness: Rate of both end stops [N/m].
        stop_damping: Damping of both end stops while engaged [N s/m].
    """

    stiffness: float = 2.0e4
    damping: float = 300.0
    preload: float = 60.0
    stop_stiffness: float = 2.0e6
    stop_damping: float = 500.0

    def __post_init__(self) -> None:
        _check("stiffness", self.stiffness, positive=True)
        _check("damping", self.damping, positive=True)
        _check("preload", self.preload, positive=True)
        _check("stop_stiffness", self.stop_stiffness, positive=True, allow_zero=False)
        _check("stop_damping", self.stop_damping, positive=True)


@nb.njit(cache=True)
def absorber_force_scalar(
    stroke: float,
    rate: float,
    max_stroke: float,
    stiffness: float,
    damping: float,
    preload: float,
    stop_k: float,
    stop_d: float,
) -> float:
    """Absorber force [N], positive pushing the attachments apart."""
    force = preload + stiffness * stroke + damping * rate
    if stroke < 0.0:
        force += stop_k * stroke + stop_d * rate
    elif stroke > max_stroke:
        force += stop_k * (stroke - max_stroke) + stop_d * rate
    return force


@nb.njit(cache=True)
def absorber_energy_scalar(
    stroke: float, max_stroke: float, stiffness: float, preload: float, stop_k: float
) -> float:
    """Elastic energy [J] stored in the absorber and its stops, zero at full extension."""
    energy = preload * stroke + 0.5 * stiffness * stroke * stroke
    if stroke < 0.0:
        energy += 0.5 * stop_k * stroke * stroke
    elif stroke > max_stroke:
        over = stroke - max_stroke
        energy += 0.5 * stop_k * over * over
    return energy


def absorber_force(stroke: float, rate: float, max_stroke: float, params: AbsorberParams) -> float:
    """Absorber force [N] for a stroke [m] and its rate [m/s] (positive pushes apart)."""
    if not (math.isfinite(max_stroke) and max_stroke > 0.0):
        from uavland.errors import ParameterError

        raise ParameterError("max_stroke", f"must be > 0 [m], got {max_stroke!r}")
    return float(
        absorber_force_scalar(
            stroke,
            rate,
            max_stroke,
            params.stiffness,
            params.damping,
            params.preload,
            params.stop_stiffness,
            params.stop_damping,
        )
    )
