"""The landing classifier of a sweep's points: :mod:`uavland.landing`, re-exported.

The classifier (:func:`~uavland.landing.classify`, :func:`~uavland.landing.simulate_landing`,
its watch and certificate, the outcomes and the exclusion rule) lives in the experiments
layer, where the calibration and the scenarios use it too; this module keeps the names that
``uavland.sweep.landing`` always had.
"""

from __future__ import annotations

from uavland.errors import TaskTimeout
from uavland.landing import (
    _SIMULATIONS,
    BEYOND_LIMIT,
    CERTIFICATE_EVERY,
    CERTIFICATE_MARGIN,
    CHECK_RATE_HZ,
    DIVERGED,
    DURATION_S,
    ERROR,
    FAILED,
    OUTCOMES,
    OVERTURNED,
    SCAN_MPS,
    SETTLE_SPEED,
    SETTLE_TIME_S,
    SIMULATIONS_KEPT,
    STABLE,
    TIMEOUT,
    LandingSpec,
    OverturnProbe,
    _hull_order,
    _landing_setup,
    _trajectory_metrics,
    _Watch,
    classify,
    exclusion_edge,
    is_excluded,
    simulate_landing,
    terrain_for,
    tipping_barrier,
    upslope_trend_vy,
)
from uavland.stability import stability_distance_fast

__all__ = [
    "BEYOND_LIMIT",
    "CERTIFICATE_EVERY",
    "CERTIFICATE_MARGIN",
    "CHECK_RATE_HZ",
    "DIVERGED",
    "DURATION_S",
    "ERROR",
    "FAILED",
    "OUTCOMES",
    "OVERTURNED",
    "SCAN_MPS",
    "SETTLE_SPEED",
    "SETTLE_TIME_S",
    "SIMULATIONS_KEPT",
    "STABLE",
    "TIMEOUT",
    "LandingSpec",
    "OverturnProbe",
    "TaskTimeout",
    "_SIMULATIONS",
    "_Watch",
    "_hull_order",
    "_landing_setup",
    "_trajectory_metrics",
    "classify",
    "exclusion_edge",
    "is_excluded",
    "simulate_landing",
    "stability_distance_fast",
    "terrain_for",
    "tipping_barrier",
    "upslope_trend_vy",
]
