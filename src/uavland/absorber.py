"""The shock absorber across each ankle (paper eq. 4), with preload and end stops.

The absorber is a spring-damper between its two attachment points, on the tibia and on the
metatarsus. Its stroke delta [m] is positive in compression: delta = L0 - L with L0 the length
at full extension (the ankle at rest) and L the current length. Its spring is preloaded by F0
against an internal extension stop, so the unloaded strut carries no force at full extension
and keeps the leg's shape in flight; a load must exceed the preload before the spring moves.
The elastic force, positive when it pushes the attachments apart, is

    F_el = min(K_stop delta, F0 + K delta)          (the stop, then the paper's eq. 4 spring)
         + K_stop max(delta - s_max, 0)            (compression end stop)

The first term is continuous: the stiff stop carries the load up to F0, reached at
delta_s = F0 / (K_stop - K), after which the spring (F0 + K delta) does. The damping
D delta_dot acts always, and the stops' damping D_stop delta_dot while a stop is engaged
(delta < delta_s or delta > s_max). The generalized force goes through the Jacobians of the
two attachment points (the step kernel does that).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb

from uavland.contact import _check
from uavland.errors import ParameterError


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
        if self.stop_stiffness <= self.stiffness:
            raise ParameterError(
                "stop_stiffness",
                f"must exceed stiffness = {self.stiffness} [N/m], got {self.stop_stiffness!r}",
            )

    @property
    def knee_stroke(self) -> float:
        """Stroke where the spring takes over from the extension stop, F0 / (K_stop - K) [m]."""
        return self.preload / (self.stop_stiffness - self.stiffness)


@nb.njit(cache=True, error_model="numpy")
def absorber_force_parts_scalar(
    stroke: float,
    rate: float,
    max_stroke: float,
    stiffness: float,
    damping: float,
    preload: float,
    stop_k: float,
    stop_d: float,
) -> tuple[float, float]:
    """Absorber force [N] (positive pushing the attachments apart) and its dissipative part [N].

    The dissipative part is the damping: D delta_dot, plus the stops' D_stop delta_dot while one
    is engaged; the rest is the elastic force of :func:`absorber_energy_scalar`'s energy.
    """
    spring = preload + stiffness * stroke
    stop = stop_k * stroke
    dissipative = damping * rate
    if stop < spring:  # on the extension stop
        elastic = stop
        dissipative += stop_d * rate
    else:
        elastic = spring
    if stroke > max_stroke:  # on the compression stop
        elastic += stop_k * (stroke - max_stroke)
        dissipative += stop_d * rate
    return elastic + dissipative, dissipative


@nb.njit(cache=True, error_model="numpy")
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
    return absorber_force_parts_scalar(
        stroke, rate, max_stroke, stiffness, damping, preload, stop_k, stop_d
    )[0]


@nb.njit(cache=True, error_model="numpy")
def absorber_energy_scalar(
    stroke: float, max_stroke: float, stiffness: float, preload: float, stop_k: float
) -> float:
    """Elastic energy [J] stored in the absorber and its stops, zero at full extension."""
    knee = preload / (stop_k - stiffness)
    if stroke <= knee:
        energy = 0.5 * stop_k * stroke * stroke
    else:
        energy = (
            0.5 * stop_k * knee * knee
            + preload * (stroke - knee)
            + 0.5 * stiffness * (stroke * stroke - knee * knee)
        )
    if stroke > max_stroke:
        over = stroke - max_stroke
        energy += 0.5 * stop_k * over * over
    return energy


def absorber_force(stroke: float, rate: float, max_stroke: float, params: AbsorberParams) -> float:
    """Absorber force [N] for a stroke [m] and its rate [m/s] (positive pushes apart)."""
    if not (math.isfinite(max_stroke) and max_stroke > 0.0):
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
