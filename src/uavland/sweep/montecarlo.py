"""Monte Carlo maps: the probability of a stable landing over uncertain parameters.

:func:`stability_probability` goes beyond the paper: it draws ``samples`` sets of uncertain
parameters (friction, mass, descent speed, or any physics or vehicle field, named as in
:mod:`uavland.sweep.parameters`) and gives, per cell, the probability of a stable landing with
a 95 % Wilson interval (:class:`ProbabilityMap`).

Monte Carlo rules:

* **Common random numbers**: the same ``samples`` parameter sets are used in every cell, so
  the map varies smoothly and two cells are compared on equal terms; they are drawn from
  ``numpy.random.default_rng(seed)``, in the order the parameters are given, so a rerun
  draws the same sets and resumes from the store.
* ``friction.mu_s`` (alias ``mu_s``) scales ``mu_m`` with it, which keeps the Stribeck
  curve's shape (``mu_m / mu_s``); ``mass`` is ``vehicle.fuselage_mass`` (the payload and
  batteries are lumped there); ``vz`` is the descent speed.
* Per cell the probability is over the samples that were simulated and did not fail:
  samples whose point is excluded at their own vz, and ``error``/``timeout`` results, are
  counted apart (``n_excluded``, ``n_failed``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavland.errors import ParameterError
from uavland.landing import LandingSpec
from uavland.sweep.boundary import _Session, prototype_task
from uavland.sweep.grid import (
    _cells,
    _settings_plain,
    check_simulation_count,
    grid_speeds,
    speeds_from,
)
from uavland.sweep.landing import FAILED, STABLE
from uavland.sweep.lattice import slope_list
from uavland.sweep.options import SweepOptions, resolve
from uavland.sweep.parameters import apply_parameters, parameter_path
from uavland.sweep.results import rows_to_csv
from uavland.sweep.runner import RunStats
from uavland.sweep.tasks import (
    LandingTask,
    Task,
    canonical_json,
    physics_dict,
    vehicle_params_dict,
)

#: Confidence level of the interval of each cell's probability.
CONFIDENCE = 0.95


@dataclass(frozen=True, slots=True)
class Uniform:
    """Uniform on [low, high]."""

    low: float
    high: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low <= self.high):
            raise ParameterError("uniform", f"needs finite LOW <= HIGH, got {self.low}:{self.high}")

    def sample(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """Draw n values."""
        return rng.uniform(self.low, self.high, n)

    def describe(self) -> str:
        """Text form (as parsed)."""
        return f"uniform:{self.low:g}:{self.high:g}"


@dataclass(frozen=True, slots=True)
class Normal:
    """Normal (mean, std), truncated to [low, high] by redrawing."""

    mean: float
    std: float
    low: float = -math.inf
    high: float = math.inf

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mean) and math.isfinite(self.std) and self.std >= 0.0):
            raise ParameterError("normal", f"needs a finite MEAN and STD >= 0, got {self.std!r}")
        if not self.low < self.high or not self.low <= self.mean <= self.high:
            raise ParameterError(
                "normal", f"needs LOW < HIGH around the mean, got {self.low}:{self.high}"
            )

    def sample(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """Draw n values (redrawn outside [low, high])."""
        out = rng.normal(self.mean, self.std, n)
        for _ in range(1000):
            bad = (out < self.low) | (out > self.high)
            if not bad.any():
                break
            out[bad] = rng.normal(self.mean, self.std, int(bad.sum()))
        return np.clip(out, self.low, self.high)

    def describe(self) -> str:
        """Text form (as parsed)."""
        tail = (
            "" if math.isinf(self.low) and math.isinf(self.high) else f":{self.low:g}:{self.high:g}"
        )
        return f"normal:{self.mean:g}:{self.std:g}{tail}"


Distribution = Uniform | Normal


def parse_distribution(text: str, name: str = "--uncertain") -> Distribution:
    """``uniform:LOW:HIGH`` or ``normal:MEAN:STD[:LOW:HIGH]``."""
    parts = str(text).split(":")
    try:
        kind, values = parts[0].lower(), [float(p) for p in parts[1:]]
        if kind == "uniform" and len(values) == 2:
            return Uniform(*values)
        if kind == "normal" and len(values) in (2, 4):
            return Normal(*values)
    except (ValueError, ParameterError) as exc:
        raise ParameterError(name, f"bad distribution {text!r}: {exc}") from None
    raise ParameterError(
        name, f"must be uniform:LOW:HIGH or normal:MEAN:STD[:LOW:HIGH], got {text!r}"
    )


def parse_uncertain(items: Sequence[str]) -> dict[str, Distribution]:
    """``NAME=DIST`` items (``--uncertain mu_s=uniform:0.6:1.0``) as a dict."""
    out: dict[str, Distribution] = {}
    for item in items:
        name, sep, dist = str(item).partition("=")
        if not sep or not name.strip():
            raise ParameterError("--uncertain", f"must be NAME=DISTRIBUTION, got {item!r}")
        out[name.strip()] = parse_distribution(dist)
    return out


def wilson_interval(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The Wilson score interval of a proportion k / n (nan for n = 0), SciPy's.

    Args:
        k: Successes (stable samples).
        n: Trials (samples that count).
        confidence: Confidence level of the two-sided interval.
    """
    if n == 0:
        return math.nan, math.nan
    from scipy.stats import binomtest

    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


@dataclass(frozen=True, slots=True)
class ProbabilityMap:
    """Probability of a stable landing per cell, over sampled parameters.

    Attributes:
        slopes_deg: Rows [deg].
        vys_mps: Columns [m/s].
        samples: The parameter sets, one dict per sample (name -> value).
        n_stable: Stable samples per cell.
        n_valid: Samples simulated without failing per cell (the denominator).
        n_excluded: Samples excluded at their own vz per cell.
        n_failed: Samples that failed (error, timeout) per cell.
        settings: The inputs (with the distributions and the seed).
        stats: What the sweep ran and reused.
    """

    slopes_deg: tuple[float, ...]
    vys_mps: tuple[float, ...]
    samples: tuple[dict[str, float], ...]
    n_stable: NDArray[np.int64]
    n_valid: NDArray[np.int64]
    n_excluded: NDArray[np.int64]
    n_failed: NDArray[np.int64]
    settings: dict[str, Any]
    stats: RunStats = field(default_factory=RunStats)

    @property
    def probability(self) -> NDArray[np.float64]:
        """P(stable) per cell (nan where no sample counts)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.n_valid > 0, self.n_stable / np.maximum(self.n_valid, 1), np.nan)

    def interval(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """95 % Wilson interval per cell (low, high)."""
        lo = np.full(self.n_stable.shape, np.nan)
        hi = np.full(self.n_stable.shape, np.nan)
        for idx in np.ndindex(self.n_stable.shape):
            lo[idx], hi[idx] = wilson_interval(int(self.n_stable[idx]), int(self.n_valid[idx]))
        return lo, hi

    def cells(self) -> list[dict[str, Any]]:
        """One dict per cell."""
        p = self.probability
        lo, hi = self.interval()
        out = []
        for i, s in enumerate(self.slopes_deg):
            for j, v in enumerate(self.vys_mps):
                out.append(
                    {
                        "slope_deg": s,
                        "vy_mps": v,
                        "p_stable": None if math.isnan(p[i, j]) else float(p[i, j]),
                        "ci95_low": None if math.isnan(lo[i, j]) else float(lo[i, j]),
                        "ci95_high": None if math.isnan(hi[i, j]) else float(hi[i, j]),
                        "n_stable": int(self.n_stable[i, j]),
                        "n_valid": int(self.n_valid[i, j]),
                        "n_excluded": int(self.n_excluded[i, j]),
                        "n_failed": int(self.n_failed[i, j]),
                    }
                )
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "cells": self.cells(),
            "slopes_deg": list(self.slopes_deg),
            "vys_mps": list(self.vys_mps),
            "samples": list(self.samples),
            "settings": self.settings,
            "run": self.stats.to_dict(),
        }

    def to_csv(self, path: str | Path | None = None) -> str:
        """One row per cell."""
        return rows_to_csv(self.cells(), path)

    def to_dataframe(self) -> Any:
        """One row per cell, as :meth:`cells` and :meth:`to_csv`, as a :class:`pandas.DataFrame`.

        Columns ``slope_deg``, ``vy_mps``, ``p_stable``, ``ci95_low``, ``ci95_high`` (NaN where
        no sample counts), ``n_stable``, ``n_valid``, ``n_excluded``, ``n_failed``;
        ``attrs["settings"]`` holds the inputs and ``attrs["samples"]`` the parameter sets
        (``pip install 'uavland[data]'``).

        Raises:
            ParameterError: pandas is not installed.
        """
        from uavland._optional import import_pandas

        pd = import_pandas("ProbabilityMap.to_dataframe")
        frame = pd.DataFrame(self.cells())
        for name in ("p_stable", "ci95_low", "ci95_high"):
            frame[name] = frame[name].astype(float)
        frame.attrs["settings"] = dict(self.settings)
        frame.attrs["samples"] = [dict(s) for s in self.samples]
        return frame

    def plot(self, path: str | Path | None = None, **kwargs: Any) -> Any:
        """P(stable) at each cell, a :class:`matplotlib.figure.Figure` (saved to ``path``).

        The keywords are :func:`uavland.sweep.plot.plot_probability`'s.
        """
        from uavland.sweep.plot import plot_probability

        return plot_probability(self, path, **kwargs)


def stability_probability(
    spec: LandingSpec | None = None,
    slopes_deg: ArrayLike | None = None,
    vys_mps: ArrayLike | None = None,
    *,
    uncertain: Mapping[str, Distribution | str],
    samples: int = 32,
    seed: int = 0,
    options: SweepOptions | None = None,
    simulate_excluded: bool = False,
    **deprecated: Any,
) -> ProbabilityMap:
    """Monte Carlo over uncertain parameters: P(stable landing) per (slope, vy) cell.

    Args:
        spec: The nominal landing (:class:`~uavland.landing.LandingSpec`; default the paper's
            UAV and physics); its descent speed is the nominal one when ``vz`` is not
            uncertain. A vehicle here, and the old keywords, are deprecated
            (:mod:`uavland.sweep.options`).
        slopes_deg: Rows [deg] (default 0 to 20 by 5).
        vys_mps: Columns [m/s] (default -15 to 15 by 1).
        uncertain: Parameter name -> distribution (a :class:`Uniform`, a :class:`Normal` or
            its text, e.g. ``"uniform:0.6:1.0"``); names: ``mu_s``, ``mass``, ``vz``, a
            physics field (``contact.damping``) or ``vehicle.FIELD``.
        samples: Parameter sets drawn (the same in every cell).
        seed: Seed of the draws.
        options: How the landings run (:class:`~uavland.sweep.options.SweepOptions`).
        simulate_excluded: Simulate excluded points.
        **deprecated: The old keywords (see ``spec`` and ``options``).
    """
    spec, options, _ = resolve("stability_probability", spec, options, deprecated)
    if isinstance(samples, bool) or int(samples) < 1:
        raise ParameterError("--samples", f"must be an integer >= 1, got {samples!r}")
    if not uncertain:
        raise ParameterError("--uncertain", "needs at least one NAME=DISTRIBUTION")
    dists = {
        name: parse_distribution(d) if isinstance(d, str) else d for name, d in uncertain.items()
    }
    for name in dists:
        parameter_path(name)
    slopes = slope_list(range(0, 21, 5) if slopes_deg is None else slopes_deg)
    vys = speeds_from(grid_speeds(-15.0, 15.0, 1.0) if vys_mps is None else vys_mps)
    check_simulation_count(
        len(slopes) * len(vys) * int(samples),
        "--samples",
        f"{len(slopes)} slopes x {len(vys)} speeds x {int(samples)} samples",
    )
    rng = np.random.default_rng(int(seed))
    draws = {name: d.sample(rng, int(samples)) for name, d in dists.items()}
    base = prototype_task(spec)
    assert isinstance(base, LandingTask)
    vz = spec.vz
    ph0, ve0 = physics_dict(spec.physics), vehicle_params_dict(spec.vehicle)
    parameter_sets: list[dict[str, float]] = []
    protos: list[LandingTask] = []
    for k in range(int(samples)):
        values = {name: float(v[k]) for name, v in draws.items()}
        ph, ve, vz_k = apply_parameters(ph0, ve0, vz, values)
        parameter_sets.append(values)
        protos.append(
            replace(base, vz=vz_k, physics_json=canonical_json(ph), vehicle_json=canonical_json(ve))
        )
    cells: dict[tuple[int, int, int], Task | None] = {}
    for k, proto in enumerate(protos):
        for (i, j), task in _cells(proto, slopes, vys, proto.vz, simulate_excluded).items():
            cells[i, j, k] = task
    with _Session(options) as session:
        results = session.runner.map([t for t in cells.values() if t is not None])
        stats = session.runner.stats
        where = session.executor.describe()  # type: ignore[union-attr]
    shape = (len(slopes), len(vys))
    n_stable = np.zeros(shape, dtype=np.int64)
    n_valid = np.zeros(shape, dtype=np.int64)
    n_excl = np.zeros(shape, dtype=np.int64)
    n_failed = np.zeros(shape, dtype=np.int64)
    for (i, j, _k), task in cells.items():
        if task is None:
            n_excl[i, j] += 1
            continue
        outcome = results[task.key].outcome
        if outcome in FAILED:
            n_failed[i, j] += 1
            continue
        n_valid[i, j] += 1
        n_stable[i, j] += outcome == STABLE
    for counts in (n_stable, n_valid, n_excl, n_failed):
        counts.setflags(write=False)
    settings = {
        **_settings_plain(base, vz, simulate_excluded, where),
        "mode": "monte-carlo",
        "uncertain": {name: d.describe() for name, d in dists.items()},
        "samples": int(samples),
        "seed": int(seed),
    }
    return ProbabilityMap(
        slopes_deg=tuple(slopes),
        vys_mps=tuple(vys),
        samples=tuple(parameter_sets),
        n_stable=n_stable,
        n_valid=n_valid,
        n_excluded=n_excl,
        n_failed=n_failed,
        settings=settings,
        stats=stats,
    )


__all__ = [
    "CONFIDENCE",
    "Distribution",
    "Normal",
    "ProbabilityMap",
    "Uniform",
    "parse_distribution",
    "parse_uncertain",
    "stability_probability",
    "wilson_interval",
]
