"""The inputs a sweep shares: slopes, the lattice of speeds, and what is read off its points.

Every search and map works on the lattice of speeds ``vy = k * resolution``
(:func:`lattice_speed`, rounded so that keys are exactly reproducible); :class:`SearchSpec` is
the lattice and the rules of one search. :func:`stable_runs` and :func:`segments` read the
evaluated ``(vy, outcome)`` points of one slope, and :data:`EXCLUDED` labels a point the paper
excludes. The slope and range parsers are those of ``uavland boundary``.

This module is below every user of these (the search, the grids, the results, the envelope,
the plots), so none of them imports another to get them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from uavland.errors import ParameterError
from uavland.landing import SCAN_MPS  # the scan step of one slope on its own [m/s]
from uavland.sweep.landing import STABLE, is_excluded

#: Pseudo-outcome of a point the paper excludes (not simulated).
EXCLUDED = "excluded"
#: Default bisection resolution [m/s]: the paper quotes its boundaries to 1 mm/s.
RESOLUTION_MPS = 1e-3
#: Default scan step of a map of at least :data:`MAP_MIN_SLOPES` slopes [m/s] (the safety
#: scan, staggered: every other slope's shifted by half a step, so neighbouring slopes sample
#: every 1.5 m/s together): with the map search's propagation it finds every transition that
#: the exhaustive 0.25 m/s scan finds on the paper's map, in 857 landings (2 m/s unstaggered:
#: 1058; benchmarks/bench_boundary.py, part D).
MAP_SCAN_MPS = 3.0
#: Slopes from which the map's scan step is the default (each has a neighbour on both sides).
MAP_MIN_SLOPES = 3
#: The paper's range of horizontal speeds [m/s] (section 4.3).
VY_RANGE_MPS = (-15.0, 15.0)
#: The paper's slopes: 0 to 20 deg by 0.5 deg [deg].
PAPER_SLOPES_DEG = tuple(0.5 * i for i in range(41))
#: Most lattice points one slope may have (1 mm/s over +-15 m/s is 30001).
MAX_LATTICE_POINTS = 10_000_001
#: Decimals kept of a lattice speed (k * resolution, so that keys are exactly reproducible).
DECIMALS = 10


def lattice_speed(index: int, resolution: float) -> float:
    """The speed of a lattice point [m/s]: ``index * resolution``, rounded to 1e-10."""
    return round(index * resolution, DECIMALS) + 0.0


def midpoint(low: float, high: float) -> float:
    """The middle of a bracket of two lattice speeds [m/s], rounded to 1e-11.

    Half a step of the lattice's own rounding, so that an estimate prints as the decimal it is.
    """
    return round(0.5 * (low + high), DECIMALS + 1) + 0.0


def stable_runs(points: Sequence[tuple[float, str]]) -> list[tuple[float, float]]:
    """Runs of neighbouring stable points in (vy, outcome) pairs sorted by vy."""
    runs: list[tuple[float, float]] = []
    start: float | None = None
    last = 0.0
    for vy, outcome in points:
        if outcome == STABLE:
            if start is None:
                start = vy
            last = vy
        elif start is not None:
            runs.append((start, last))
            start = None
    if start is not None:
        runs.append((start, last))
    return runs


def segments(
    points: Sequence[tuple[float, str]],
    vy_range: tuple[float, float],
    edge: float | None,
    include_excluded: bool = True,
) -> list[tuple[float, float, str]]:
    """Cut a range into (from, to, outcome) from evaluated points (see SlopeBoundary)."""
    lo, hi = vy_range
    out: list[tuple[float, float, str]] = []
    pts = list(points)
    start = lo
    if include_excluded and edge is not None and edge > lo:
        out.append((lo, min(edge, hi), EXCLUDED))
        start = min(edge, hi)
        pts = [(v, o) for v, o in pts if v >= edge or o != EXCLUDED]
    pts = [(v, o) for v, o in pts if v >= start]
    if not pts:
        return out
    current = pts[0][1]
    for (v0, o0), (v1, o1) in zip(pts, pts[1:], strict=False):
        if o1 != o0:
            cut = 0.5 * (v0 + v1)
            out.append((start, cut, current))
            start, current = cut, o1
    out.append((start, hi, current))
    return [s for s in out if s[1] > s[0]]


def _index_range(lo: float, hi: float, resolution: float) -> tuple[int, int]:
    eps = 1e-9
    return math.ceil(lo / resolution - eps), math.floor(hi / resolution + eps)


@dataclass(frozen=True, slots=True)
class SearchSpec:
    """The lattice and the rules of one search (validated).

    Attributes:
        vy_range: (lowest, highest) speed [m/s].
        resolution: Lattice step [m/s].
        scan: Scan step [m/s] (rounded to a whole number of lattice steps; at most the
            range's width).
        vz: Descent speed [m/s] (for the excluded region).
        simulate_excluded: Simulate excluded points instead of leaving them out.
    """

    vy_range: tuple[float, float] = VY_RANGE_MPS
    resolution: float = RESOLUTION_MPS
    scan: float = SCAN_MPS
    vz: float = 1.5
    simulate_excluded: bool = False

    def __post_init__(self) -> None:
        lo, hi = (float(v) for v in self.vy_range)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ParameterError(
                "--vy-range", f"must be MIN:MAX with MIN < MAX [m/s], got {lo:g}:{hi:g}"
            )
        if not (math.isfinite(self.resolution) and self.resolution > 0.0):
            raise ParameterError(
                "--resolution", f"must be > 0 [m/s], got {self.resolution!r} (e.g. 0.001)"
            )
        if (hi - lo) / self.resolution > MAX_LATTICE_POINTS:
            raise ParameterError(
                "--resolution",
                f"{self.resolution:g} m/s gives {(hi - lo) / self.resolution:.3g} lattice "
                f"points over {lo:g}:{hi:g} m/s; allowed at most {MAX_LATTICE_POINTS}",
            )
        if not (math.isfinite(self.scan) and self.scan >= self.resolution):
            raise ParameterError(
                "--scan",
                f"must be >= the resolution {self.resolution:g} [m/s], got {self.scan!r}",
            )
        # A scan step wider than the range scans its two ends.
        object.__setattr__(self, "scan", min(float(self.scan), hi - lo))
        if not (math.isfinite(self.vz) and self.vz >= 0.0):
            raise ParameterError("--vz", f"must be a descent speed >= 0 [m/s], got {self.vz!r}")
        object.__setattr__(self, "vy_range", (lo, hi))

    @property
    def scan_step(self) -> int:
        """Scan step in lattice steps."""
        return max(1, round(self.scan / self.resolution))

    def indices(self) -> tuple[int, int]:
        """First and last lattice index of the range."""
        return _index_range(*self.vy_range, self.resolution)

    def excluded_index(self, slope_deg: float) -> Callable[[int], bool]:
        """Whether a lattice index is left out at this slope."""
        if self.simulate_excluded:
            return lambda _i: False
        return lambda i: is_excluded(slope_deg, lattice_speed(i, self.resolution), self.vz)


def slopes_from_spec(text: str) -> list[float]:
    """Slopes of ``START:STOP:STEP`` [deg], STOP included (e.g. ``0:20:0.5``), or ``A,B,C``."""
    text = str(text).strip()
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) == 2:
                parts.append(1.0)
            if len(parts) != 3:
                raise ValueError
            start, stop, step = parts
        else:
            values = [float(p) for p in text.split(",") if p.strip()]
            if not values:
                raise ValueError
    except ValueError:
        raise ParameterError(
            "--slopes", f"must be START:STOP:STEP or A,B,C in degrees, got {text!r}"
        ) from None
    if ":" not in text:
        return check_slopes(values)  # its own message: which slope, and the range allowed
    if not (math.isfinite(step) and step > 0.0) or not (math.isfinite(start) and stop >= start):
        raise ParameterError(
            "--slopes", f"needs STEP > 0 and STOP >= START [deg], got {text!r} (e.g. 0:20:0.5)"
        )
    n = math.floor((stop - start) / step + 1e-9)
    if n > 100_000:
        raise ParameterError("--slopes", f"gives {n + 1} slopes; allowed at most 100001")
    return check_slopes([round(start + i * step, 9) + 0.0 for i in range(n + 1)])


def slope_list(slopes_deg: ArrayLike | None) -> list[float]:
    """Validated slopes from any sequence (None: the paper's)."""
    if slopes_deg is None:
        return list(PAPER_SLOPES_DEG)
    return check_slopes(np.atleast_1d(np.asarray(slopes_deg, dtype=float)).tolist())


def check_slopes(slopes: Iterable[float]) -> list[float]:
    """Validate slopes: finite, 0 <= slope < 90 [deg], no repeats; sorted."""
    out = []
    for s in slopes:
        s = float(s)
        if not (math.isfinite(s) and 0.0 <= s < 90.0):
            raise ParameterError(
                "--slopes",
                f"each slope must be in [0, 90) deg (the map uses the symmetry of +-alpha), "
                f"got {s!r}",
            )
        out.append(s + 0.0)
    if not out:
        raise ParameterError("--slopes", "needs at least one slope")
    if len(set(out)) != len(out):
        raise ParameterError("--slopes", f"has repeated slopes: {out}")
    return sorted(out)


def range_from_spec(text: str, name: str = "--vy-range") -> tuple[float, float]:
    """``MIN:MAX`` [m/s] as a pair."""
    try:
        lo, hi = (float(p) for p in str(text).split(":"))
    except ValueError:
        raise ParameterError(name, f"must be MIN:MAX in m/s, got {text!r} (e.g. -15:15)") from None
    return lo, hi


__all__ = [
    "EXCLUDED",
    "MAP_MIN_SLOPES",
    "MAP_SCAN_MPS",
    "MAX_LATTICE_POINTS",
    "PAPER_SLOPES_DEG",
    "RESOLUTION_MPS",
    "SCAN_MPS",
    "VY_RANGE_MPS",
    "SearchSpec",
    "check_slopes",
    "lattice_speed",
    "midpoint",
    "range_from_spec",
    "segments",
    "slope_list",
    "slopes_from_spec",
    "stable_runs",
]
