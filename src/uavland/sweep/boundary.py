"""The stability boundary (paper section 4.3, Figure 10): every transition, at every slope.

For each slope the search works on the lattice of speeds ``vy = k * resolution`` (1 mm/s by
default) inside the requested range, and the slopes are searched together
(:func:`map_search`), each using what its neighbours found:

1. **Scan**: every ``scan``-th lattice point, the range's ends, vy = 0, and the first speed
   past the excluded region: the safety scan (by default 2 m/s on a map of three slopes or
   more, 0.25 m/s on fewer).
2. **Bisect** every neighbouring pair of known points of which one is stable and the other
   not, until the two ends are neighbours on the lattice. Each transition is then known
   exactly to the resolution: the lower end and the upper end are one lattice step apart and
   both were simulated. Slopes are bisected in tiers, and a later tier's first probes are a
   nearby slope's transitions (the boundary moves little from one slope to the next).
3. **Propagate**: a transition or an island that a neighbouring slope has inside a stretch
   this slope saw as uniform is looked for here too. The outcome need not be monotone in vy:
   an island narrower than the scan is found where a scan point falls into it at some slope,
   and spreads from there to every slope it spans; one that no scan point meets at any slope
   is missed (make ``scan`` smaller to resolve it). ``benchmarks/bench_boundary.py`` checks
   the search against the exhaustive one (``scan`` 0.25 m/s, every slope on its own) on the
   paper's map.

Excluded points (the paper's red region, :func:`~uavland.sweep.landing.is_excluded`) are not
simulated unless ``simulate_excluded``: they count as not stable, and the stable interval
that reaches them ends at the first lattice speed past the edge (reported exactly too, as
``excluded_below_mps``).

Reported per slope (:class:`SlopeBoundary`): the stable interval that contains vy = 0,
``[vy_min_mps, vy_max_mps]``, whose ends are the outermost speeds *simulated stable* (so the
true boundary lies within one resolution step outside them), what limits each end
(``transition``, ``excluded`` or ``range``), and every transition found.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections import Counter
from collections.abc import Callable, Generator, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uavland._version import __version__
from uavland.errors import ParameterError
from uavland.physics import Physics
from uavland.simulation import DEFAULT_DT
from uavland.sweep.executors import SweepExecutor, make_executor
from uavland.sweep.landing import (
    DURATION_S,
    SCAN_MPS,  # the default scan step of one slope searched on its own [m/s]
    SETTLE_SPEED,
    SETTLE_TIME_S,
    STABLE,
    exclusion_edge,
    is_excluded,
    upslope_trend_vy,
)
from uavland.sweep.progress import Progress
from uavland.sweep.runner import DEFAULT_TIMEOUT_S, Runner, RunStats, Search
from uavland.sweep.store import ResultStore
from uavland.sweep.tasks import FunctionTask, LandingTask, Result, Task
from uavland.vehicle.model import Vehicle
from uavland.vehicle.params import VehicleParams

#: Pseudo-outcome of a point the paper excludes (not simulated).
EXCLUDED = "excluded"
#: Default bisection resolution [m/s]: the paper quotes its boundaries to 1 mm/s.
RESOLUTION_MPS = 1e-3
#: Default scan step of a map of at least :data:`MAP_MIN_SLOPES` slopes [m/s] (the safety
#: scan): with the map search's propagation it finds every transition that the exhaustive
#: 0.25 m/s scan finds on the paper's map (benchmarks/bench_boundary.py, part D).
MAP_SCAN_MPS = 2.0
#: Slopes from which the map's scan step is the default (each has a neighbour on both sides).
MAP_MIN_SLOPES = 3
#: The paper's range of horizontal speeds [m/s] (section 4.3).
VY_RANGE_MPS = (-15.0, 15.0)
#: The paper's slopes: 0 to 20 deg by 0.5 deg [deg].
PAPER_SLOPES_DEG = tuple(0.5 * i for i in range(41))
#: Most lattice points one slope may have (1 mm/s over +-15 m/s is 30001).
MAX_LATTICE_POINTS = 10_000_001
#: Decimals kept of a lattice speed (k * resolution, so that keys are exactly reproducible).
_DECIMALS = 10


def lattice_speed(index: int, resolution: float) -> float:
    """The speed of a lattice point [m/s]: ``index * resolution``, rounded to 1e-10."""
    return round(index * resolution, _DECIMALS) + 0.0


# ------------------------------------------------------------------------------ results
@dataclass(frozen=True, slots=True)
class Transition:
    """A change between stable and not stable, bracketed to one lattice step.

    Attributes:
        vy_mps: Its estimate, the middle of the bracket [m/s].
        vy_below_mps: The bracket's lower end (simulated) [m/s].
        vy_above_mps: The bracket's upper end (simulated, or excluded) [m/s].
        below: Outcome at the lower end.
        above: Outcome at the upper end.
    """

    vy_mps: float
    vy_below_mps: float
    vy_above_mps: float
    below: str
    above: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "vy_mps": self.vy_mps,
            "vy_below_mps": self.vy_below_mps,
            "vy_above_mps": self.vy_above_mps,
            "below": self.below,
            "above": self.above,
        }


@dataclass(frozen=True, slots=True)
class SlopeBoundary:
    """The outcome of the search at one slope.

    Attributes:
        slope_deg: Slope [deg].
        vy_min_mps: Lowest speed simulated stable of the stable interval containing vy = 0
            [m/s] (None when vy = 0 is not stable or not in the range).
        vy_max_mps: Highest one [m/s].
        min_limited_by: What ends the interval below: ``transition``, ``excluded`` or
            ``range``.
        max_limited_by: ... above.
        transitions: Every transition found, by increasing speed.
        points: Every point evaluated, (vy [m/s], outcome), by increasing speed (excluded
            points that were not simulated are left out).
        excluded_below_mps: The edge of the excluded region, -vz / tan(alpha) [m/s] (None on
            flat ground).
        upslope_trend_mps: The paper's up-slope trend line at this slope, vz tan(alpha) [m/s].
        vy_range_mps: The searched range [m/s].
    """

    slope_deg: float
    vy_min_mps: float | None
    vy_max_mps: float | None
    min_limited_by: str | None
    max_limited_by: str | None
    transitions: tuple[Transition, ...]
    points: tuple[tuple[float, str], ...]
    excluded_below_mps: float | None
    upslope_trend_mps: float
    vy_range_mps: tuple[float, float]

    @property
    def evaluations(self) -> int:
        """Points evaluated at this slope."""
        return len(self.points)

    def outcome_counts(self) -> dict[str, int]:
        """Evaluated points per outcome."""
        return dict(Counter(o for _, o in self.points))

    def stable_intervals(self) -> list[tuple[float, float]]:
        """Every run of neighbouring points simulated stable, as (lowest, highest) [m/s]."""
        return stable_runs(self.points)

    def segments(self) -> list[tuple[float, float, str]]:
        """The range cut into (from, to, outcome) [m/s]: the map of this slope.

        Neighbouring evaluated points of the same outcome form a segment; two segments meet
        half-way between their closest points, and the excluded region at its exact edge.
        """
        return segments(
            self.points, self.vy_range_mps, self.excluded_below_mps, include_excluded=True
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (the entries of ``uavland boundary --json``'s ``boundaries``)."""
        return {
            "slope_deg": self.slope_deg,
            "vy_min_mps": self.vy_min_mps,
            "vy_max_mps": self.vy_max_mps,
            "min_limited_by": self.min_limited_by,
            "max_limited_by": self.max_limited_by,
            "transitions": [t.to_dict() for t in self.transitions],
            "excluded_below_mps": self.excluded_below_mps,
            "upslope_trend_mps": self.upslope_trend_mps,
            "evaluations": self.evaluations,
            "outcomes": self.outcome_counts(),
        }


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


# ------------------------------------------------------------------------------- search
def _index_range(lo: float, hi: float, resolution: float) -> tuple[int, int]:
    eps = 1e-9
    return math.ceil(lo / resolution - eps), math.floor(hi / resolution + eps)


def search_indices(
    lo_index: int,
    hi_index: int,
    scan_step: int,
    excluded: Callable[[int], bool] = lambda _i: False,
) -> Generator[list[int], Mapping[int, str], dict[int, str]]:
    """The search on a lattice of integers: yields indices to evaluate, is sent outcomes.

    Args:
        lo_index: First lattice index of the range.
        hi_index: Last one.
        scan_step: Scan every this many indices (>= 1).
        excluded: Whether an index is excluded (not evaluated; counts as not stable).

    Returns:
        Every index it knows, with its outcome (:data:`EXCLUDED` for excluded ones).
    """
    todo, known = scan_points(lo_index, hi_index, scan_step, excluded)
    ask = sorted(todo)
    while ask:
        got = yield ask
        for i in ask:
            known[i] = got[i]
        ask = _next_round(known, excluded)
    return known


def _next_round(known: dict[int, str], excluded: Callable[[int], bool]) -> list[int]:
    """The middles of every open bracket; excluded ones are settled without evaluation."""
    while True:
        order = sorted(known)
        mids = [
            (a + b) // 2
            for a, b in zip(order, order[1:], strict=False)
            if b - a > 1 and (known[a] == STABLE) != (known[b] == STABLE)
        ]
        free = [m for m in mids if excluded(m)]
        if not free:
            return mids
        for m in free:
            known[m] = EXCLUDED


def _summarise(
    slope_deg: float,
    known: Mapping[int, str],
    resolution: float,
    vy_range: tuple[float, float],
    vz: float,
) -> SlopeBoundary:
    order = sorted(known)
    speed = {i: lattice_speed(i, resolution) for i in order}
    transitions = []
    for a, b in zip(order, order[1:], strict=False):
        if (known[a] == STABLE) != (known[b] == STABLE):
            transitions.append(
                Transition(
                    vy_mps=round(0.5 * (speed[a] + speed[b]), _DECIMALS + 1),
                    vy_below_mps=speed[a],
                    vy_above_mps=speed[b],
                    below=known[a],
                    above=known[b],
                )
            )
    vy_min = vy_max = None
    min_by = max_by = None
    if known.get(0) == STABLE:
        pos = order.index(0)
        j = pos
        while j > 0 and known[order[j - 1]] == STABLE:
            j -= 1
        k = pos
        while k < len(order) - 1 and known[order[k + 1]] == STABLE:
            k += 1
        vy_min, vy_max = speed[order[j]], speed[order[k]]
        min_by = (
            "range" if j == 0 else (EXCLUDED if known[order[j - 1]] == EXCLUDED else "transition")
        )
        max_by = "range" if k == len(order) - 1 else "transition"
    points = tuple((speed[i], known[i]) for i in order if known[i] != EXCLUDED)
    return SlopeBoundary(
        slope_deg=float(slope_deg),
        vy_min_mps=vy_min,
        vy_max_mps=vy_max,
        min_limited_by=min_by,
        max_limited_by=max_by,
        transitions=tuple(transitions),
        points=points,
        excluded_below_mps=exclusion_edge(slope_deg, vz),
        upslope_trend_mps=upslope_trend_vy(slope_deg, vz),
        vy_range_mps=(float(vy_range[0]), float(vy_range[1])),
    )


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


def find_transitions(
    outcome: Callable[[float], bool | str],
    *,
    slope_deg: float = 0.0,
    spec: SearchSpec | None = None,
) -> SlopeBoundary:
    """The search at one slope with a plain callable, in this process (no store).

    Args:
        outcome: ``f(vy) -> bool or outcome``: True or ``"stable"`` for a stable landing.
        slope_deg: The slope [deg] (for the excluded region and the report).
        spec: Lattice and rules.
    """
    spec = spec or SearchSpec()
    lo, hi = spec.indices()
    core = search_indices(lo, hi, spec.scan_step, spec.excluded_index(slope_deg))

    def classify(vy: float) -> str:
        value = outcome(vy)
        if isinstance(value, (bool, np.bool_)):
            return STABLE if value else "overturned"
        return str(value)

    try:
        ask = next(core)
        while True:
            ask = core.send({i: classify(lattice_speed(i, spec.resolution)) for i in ask})
    except StopIteration as stop:
        known = stop.value
    return _summarise(slope_deg, known, spec.resolution, spec.vy_range, spec.vz)


def slope_search(
    slope_deg: float, prototype: LandingTask | FunctionTask, spec: SearchSpec
) -> Search[tuple[SlopeBoundary, dict[str, Result]]]:
    """The search at one slope as a runner search over tasks like ``prototype``."""
    lo, hi = spec.indices()
    core = search_indices(lo, hi, spec.scan_step, spec.excluded_index(slope_deg))
    results: dict[str, Result] = {}
    try:
        ask = next(core)
        while True:
            tasks = {
                i: prototype.with_point(slope_deg, lattice_speed(i, spec.resolution)) for i in ask
            }
            got = yield list(tasks.values())
            outcomes = {}
            for i, task in tasks.items():
                results[task.key] = got[task.key]
                outcomes[i] = got[task.key].outcome
            ask = core.send(outcomes)
    except StopIteration as stop:
        known = stop.value
    return _summarise(slope_deg, known, spec.resolution, spec.vy_range, spec.vz), results


#: Tiers of the map search: slopes ``0, TIER_SPACING, 2 TIER_SPACING, ...`` (and the last) are
#: searched first; the others start their bisections once the slopes of the tiers before them
#: have finished theirs, guided by their transitions (see :func:`map_search`).
TIER_SPACING = 4
#: A guided bisection's second probe is this many lattice steps per slope of distance from the
#: guide's transition (16 mm/s at 1 mm/s): the paper's boundary moves by about 15 mm/s from one
#: 0.5 deg slope to the next (docs/boundary.rst).
GUIDE_STEP = 16


def _tier(i: int, n: int) -> int:
    """Tier of slope ``i`` of ``n``: 0 for every TIER_SPACING-th slope and the last one."""
    if i % TIER_SPACING == 0 or i == n - 1:
        return 0
    return 1 if i % (TIER_SPACING // 2) == 0 else 2


def scan_points(
    lo_index: int,
    hi_index: int,
    scan_step: int,
    excluded: Callable[[int], bool] = lambda _i: False,
) -> tuple[set[int], dict[int, str]]:
    """The scan of one slope: the indices to evaluate, and the excluded ones it settles.

    Every ``scan_step``-th index, the range's ends, vy = 0, and both sides of the excluded
    region's edge (so that a stable interval reaching it ends exactly there).
    """
    first = math.ceil(lo_index / scan_step) * scan_step
    scan = set(range(first, hi_index + 1, scan_step)) | {lo_index, hi_index}
    if lo_index <= 0 <= hi_index:
        scan.add(0)
    # The excluded region is an interval from the bottom of the range: find its edge and scan
    # both sides of it, so that a stable interval reaching it ends exactly there.
    if excluded(lo_index):
        a, b = lo_index, hi_index + 1  # excluded(a); b: not excluded (or past the end)
        while b - a > 1:
            mid = (a + b) // 2
            if excluded(mid):
                a = mid
            else:
                b = mid
        scan |= {a, b} if b <= hi_index else {a}
    settled = {i: EXCLUDED for i in scan if excluded(i)}
    return {i for i in scan if i not in settled}, settled


def _stable(outcome: str) -> bool:
    return outcome == STABLE


def _brackets(known: Mapping[int, str]) -> list[tuple[int, int]]:
    """Neighbouring known indices of which one is stable and the other not, still apart."""
    order = sorted(known)
    return [
        (a, b)
        for a, b in zip(order, order[1:], strict=False)
        if b - a > 1 and _stable(known[a]) != _stable(known[b])
    ]


def _transitions(known: Mapping[int, str]) -> list[tuple[int, bool]]:
    """Resolved transitions: (lower index, stable below) of lattice neighbours that differ."""
    order = sorted(known)
    return [
        (a, _stable(known[a]))
        for a, b in zip(order, order[1:], strict=False)
        if b - a == 1 and _stable(known[a]) != _stable(known[b])
    ]


def _islands(known: Mapping[int, str]) -> list[tuple[int, bool]]:
    """Runs of one class with the other class on both sides: (middle index, stable)."""
    order = sorted(known)
    runs: list[tuple[int, int, bool]] = []
    for i in order:
        c = _stable(known[i])
        if runs and runs[-1][2] == c:
            runs[-1] = (runs[-1][0], i, c)
        else:
            runs.append((i, i, c))
    return [((a + b) // 2, c) for a, b, c in runs[1:-1]]


def _enclosing(known: Mapping[int, str], index: int) -> tuple[int | None, int | None]:
    below = [k for k in known if k <= index]
    above = [k for k in known if k >= index]
    return (max(below) if below else None), (min(above) if above else None)


def _guided_probe(
    a: int, b: int, stable_below: bool, guides: Sequence[tuple[int, int]]
) -> int | None:
    """The probe of bracket (a, b) that a neighbour's transition suggests, if any.

    ``guides``: (lower index of a resolved transition with the same orientation, slope
    distance) of the nearest slopes. The first probe is the guide's transition itself; once a
    bracket ends on one, the second is :data:`GUIDE_STEP` per slope of distance past it.
    """
    for x, distance in guides:
        step = GUIDE_STEP * distance
        if a < x < b:
            return x
        if a < x + 1 < b:
            return x + 1
        if x == a or x + 1 == a:  # the transition lies above the guide: step up from it
            probe = a + step
            return probe if probe < b else None
        if x == b or x + 1 == b:  # below it: step down
            probe = b - step
            return probe if probe > a else None
    return None


def _next_map_round(
    known: list[dict[int, str]],
    excluded: list[Callable[[int], bool]],
    tiers: list[int],
    guided: bool,
) -> dict[int, set[int]]:
    """The indices to evaluate next at every slope (see :func:`map_search`)."""
    n = len(known)
    asks: dict[int, set[int]] = {}
    brackets = [_brackets(k) for k in known]
    resolved = [None if brackets[j] else _transitions(known[j]) for j in range(n)]
    open_tiers = {tiers[i] for i in range(n) if brackets[i]}
    for i in range(n):
        ask: set[int] = set()
        # A slope waits for the slopes of the tiers before it (their transitions guide it).
        if not guided or not any(t < tiers[i] for t in open_tiers):
            guides_by_distance = sorted(
                (abs(j - i), j) for j in range(n) if j != i and resolved[j] is not None
            )[:2]
            for a, b in brackets[i]:
                below = _stable(known[i][a])
                guides = [
                    (x, d)
                    for d, j in guides_by_distance
                    for x, c in resolved[j] or ()
                    if c == below
                ]
                probe = _guided_probe(a, b, below, guides) if guided else None
                ask.add(probe if probe is not None else (a + b) // 2)
        # What a neighbour sees inside a stretch that this slope saw as uniform: the middle of
        # each of its islands, and the side of each of its transitions that differs from the
        # stretch. Evaluated here too: a transition found spreads on to the next slope.
        for j in (i - 1, i + 1):
            if not 0 <= j < n:
                continue
            seen = [(middle, c) for middle, c in _islands(known[j])]
            for x, below in _transitions(known[j]):
                seen += [(x, below), (x + 1, not below)]
            for point, c in seen:
                if point in known[i] or point in ask:
                    continue
                lo, hi = _enclosing(known[i], point)
                if lo is None or hi is None:
                    continue
                if _stable(known[i][lo]) == _stable(known[i][hi]) != c:
                    ask.add(point)
        for k in list(ask):
            if excluded[i](k):
                known[i][k] = EXCLUDED
                ask.discard(k)
        if ask:
            asks[i] = ask
    if not asks and any(_brackets(k) for k in known):
        # settled by exclusion only: go on
        return _next_map_round(known, excluded, tiers, guided)
    return asks


def map_search(
    slopes_deg: Sequence[float],
    prototype: LandingTask | FunctionTask,
    spec: SearchSpec,
    *,
    guided: bool = True,
) -> Search[tuple[list[SlopeBoundary], dict[str, Result]]]:
    """The search over every slope at once, each slope using what its neighbours know.

    1. **Scan** every slope (:func:`scan_points`, every ``spec.scan`` m/s): the safety scan.
    2. **Bisect** every bracket (a stable scan point beside one that is not) down to the
       lattice. Slopes are searched in tiers (:data:`TIER_SPACING`): the first tier's brackets
       are bisected at once; a later tier's start when the tiers before it are done, and
       their first probe is a nearby slope's transition, the second
       :data:`GUIDE_STEP` lattice steps per slope of distance past it (plain bisection
       where no transition guides).
    3. **Propagate**: where a neighbouring slope has, inside a stretch that this slope saw as
       uniform, a transition (the side of it that differs from the stretch is evaluated here)
       or an island (a run of one outcome between two of the other, narrower than the scan:
       its middle is evaluated here), a transition found so is bisected in turn and spreads
       to the next slope. An island is missed only where no scan point and no neighbour's
       island or transition falls into it, at every slope it spans.

    ``guided=False`` bisects every bracket at its middle, every slope at once (the classic
    search of :func:`slope_search` run on every slope, with the island propagation).
    """
    n = len(slopes_deg)
    lo, hi = spec.indices()
    excluded = [spec.excluded_index(s) for s in slopes_deg]
    known: list[dict[int, str]] = []
    asks: dict[int, set[int]] = {}
    for i in range(n):
        todo, settled = scan_points(lo, hi, spec.scan_step, excluded[i])
        known.append(dict(settled))
        asks[i] = todo
    tiers = [_tier(i, n) for i in range(n)]
    results: dict[str, Result] = {}
    while asks:
        tasks = {
            (i, k): prototype.with_point(slopes_deg[i], lattice_speed(k, spec.resolution))
            for i, ks in asks.items()
            for k in sorted(ks)
        }
        got = yield list(tasks.values())
        for (i, k), task in tasks.items():
            results[task.key] = got[task.key]
            known[i][k] = got[task.key].outcome
        asks = _next_map_round(known, excluded, tiers, guided)
    boundaries = [
        _summarise(s, known[i], spec.resolution, spec.vy_range, spec.vz)
        for i, s in enumerate(slopes_deg)
    ]
    return boundaries, results


# --------------------------------------------------------------------------- the table
@dataclass(frozen=True, slots=True)
class BoundaryResult:
    """The boundary table: one :class:`SlopeBoundary` per slope, with how it was made.

    Attributes:
        boundaries: By increasing slope.
        settings: The search's inputs (vehicle, physics, gear, vz, lattice, ...).
        family: Family key of the tasks (to find the rows in a store).
        stats: What the sweep ran and reused.
    """

    boundaries: tuple[SlopeBoundary, ...]
    settings: dict[str, Any]
    family: str
    stats: RunStats = field(default_factory=RunStats)

    def at(self, slope_deg: float) -> SlopeBoundary:
        """The boundary at one of the searched slopes."""
        for b in self.boundaries:
            if math.isclose(b.slope_deg, slope_deg, abs_tol=1e-9):
                return b
        raise ParameterError(
            "slope_deg",
            f"{slope_deg!r} was not searched (slopes: {[b.slope_deg for b in self.boundaries]})",
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``boundaries``, ``settings``, ``family`` and ``run``."""
        return {
            "boundaries": [b.to_dict() for b in self.boundaries],
            "settings": self.settings,
            "family": self.family,
            "run": self.stats.to_dict(),
        }

    def to_json(self, path: str | Path | None = None) -> str:
        """The JSON text (written to ``path`` if given)."""
        text = json.dumps(self.to_dict(), indent=1)
        if path is not None:
            Path(path).write_text(text + "\n")
        return text

    def table_rows(self) -> list[dict[str, Any]]:
        """One flat row per slope (the CSV's)."""
        rows = []
        for b in self.boundaries:
            rows.append(
                {
                    "slope_deg": b.slope_deg,
                    "vy_min_mps": b.vy_min_mps,
                    "vy_max_mps": b.vy_max_mps,
                    "min_limited_by": b.min_limited_by,
                    "max_limited_by": b.max_limited_by,
                    "excluded_below_mps": b.excluded_below_mps,
                    "upslope_trend_mps": b.upslope_trend_mps,
                    "transitions": len(b.transitions),
                    "transition_speeds_mps": " ".join(
                        f"{t.vy_mps:.6g}:{t.below}>{t.above}" for t in b.transitions
                    ),
                    "evaluations": b.evaluations,
                }
            )
        return rows

    def to_csv(self, path: str | Path | None = None) -> str:
        """The table as CSV (written to ``path`` if given)."""
        rows = self.table_rows()
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else ["slope_deg"])
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if v is None else v for k, v in row.items()})
        text = buf.getvalue()
        if path is not None:
            Path(path).write_text(text)
        return text

    def format_table(self) -> str:
        """A plain-text table."""

        def num(v: float | None) -> str:
            return "-" if v is None else f"{v:+.3f}"

        lines = [
            f"{'slope':>6} {'vy_min':>9} {'by':>10} {'vy_max':>9} {'by':>10} "
            f"{'excl.edge':>9} {'trend':>7}  other transitions [m/s]"
        ]
        for b in self.boundaries:
            inner = {b.vy_min_mps, b.vy_max_mps}
            others = [
                f"{t.vy_mps:+.3f} ({t.below}>{t.above})"
                for t in b.transitions
                if t.vy_below_mps not in inner and t.vy_above_mps not in inner
            ]
            lines.append(
                f"{b.slope_deg:6.2f} {num(b.vy_min_mps):>9} {b.min_limited_by or '-':>10} "
                f"{num(b.vy_max_mps):>9} {b.max_limited_by or '-':>10} "
                f"{num(b.excluded_below_mps):>9} {b.upslope_trend_mps:7.3f}  "
                + (", ".join(others) or "-")
            )
        return "\n".join(lines)

    def to_dataframe(self, what: str = "slopes") -> Any:
        """The table as a :class:`pandas.DataFrame` (``pip install 'uavland[data]'``).

        Args:
            what: ``"slopes"``: one row per slope, the columns of :meth:`to_csv`
                (:meth:`table_rows`; a missing end is NaN); ``"points"``: one row per
                evaluated point (``slope_deg``, ``vy_mps``, ``outcome``); ``"transitions"``:
                one row per transition (``slope_deg``, ``vy_mps``, ``vy_below_mps``,
                ``vy_above_mps``, ``below``, ``above``). ``attrs["settings"]`` holds the
                search's inputs.

        Raises:
            ParameterError: Another ``what``, or pandas is not installed.
        """
        from uavland._optional import import_pandas

        pd = import_pandas("BoundaryResult.to_dataframe")
        if what == "slopes":
            columns = [
                "slope_deg",
                "vy_min_mps",
                "vy_max_mps",
                "min_limited_by",
                "max_limited_by",
                "excluded_below_mps",
                "upslope_trend_mps",
                "transitions",
                "transition_speeds_mps",
                "evaluations",
            ]
            rows: list[dict[str, Any]] = self.table_rows()
        elif what == "points":
            columns = ["slope_deg", "vy_mps", "outcome"]
            rows = [
                {"slope_deg": b.slope_deg, "vy_mps": v, "outcome": o}
                for b in self.boundaries
                for v, o in b.points
            ]
        elif what == "transitions":
            columns = ["slope_deg", "vy_mps", "vy_below_mps", "vy_above_mps", "below", "above"]
            rows = [
                {"slope_deg": b.slope_deg, **t.to_dict()}
                for b in self.boundaries
                for t in b.transitions
            ]
        else:
            raise ParameterError(
                "what", f"must be 'slopes', 'points' or 'transitions', got {what!r}"
            )
        frame = pd.DataFrame(rows) if rows else pd.DataFrame(columns=columns)
        for name in ("vy_min_mps", "vy_max_mps", "excluded_below_mps"):
            if name in frame:
                frame[name] = frame[name].astype(float)
        frame.attrs["settings"] = dict(self.settings)
        return frame

    def plot(self, path: str | Path | None = None, **kwargs: Any) -> Any:
        """The Figure 10 plot, a :class:`matplotlib.figure.Figure` (saved to ``path`` if given).

        The keywords are :func:`uavland.sweep.plot.plot_boundary`'s (``ax``, ``axes``,
        ``paper``, ``vy_lim``, ``dpi``, ...).
        """
        from uavland.sweep.plot import plot_boundary

        return plot_boundary(self, path, **kwargs)

    def envelope(self) -> Any:
        """The :class:`~uavland.sweep.envelope.LandingEnvelope` of this table."""
        from uavland.sweep.envelope import LandingEnvelope

        return LandingEnvelope.from_boundary(self)


# ---------------------------------------------------------------------------- the API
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


def prototype_task(
    *,
    vehicle: Vehicle | VehicleParams | Mapping[str, Any] | None = None,
    physics: Physics | Mapping[str, Any] | None = None,
    gear: str = "adaptive",
    vz: float = 1.5,
    dt: float = DEFAULT_DT,
    duration: float = DURATION_S,
    settle_speed: float = SETTLE_SPEED,
    settle_time: float = SETTLE_TIME_S,
    function: str | None = None,
    function_params: Mapping[str, Any] | None = None,
) -> LandingTask | FunctionTask:
    """The task of the point (0, 0) that every point of a sweep copies."""
    if function is not None:
        return FunctionTask.create(function, 0.0, 0.0, **dict(function_params or {}))
    if isinstance(vehicle, Vehicle) and vehicle.gear != gear and gear == "adaptive":
        raise ParameterError("gear", f"'adaptive' was asked for a {vehicle.gear} vehicle")
    return LandingTask.create(
        0.0,
        0.0,
        vehicle=vehicle,
        physics=physics,
        gear=gear,
        vz=vz,
        dt=dt,
        duration=duration,
        settle_speed=settle_speed,
        settle_time=settle_time,
    )


class _Session:
    """Executor, store and runner of one sweep, opened and closed together."""

    def __init__(
        self,
        executor: str | SweepExecutor,
        workers: int | None,
        scheduler: str | None,
        db: str | Path | ResultStore | None,
        timeout: float | None,
        retry_failed: bool,
        progress: bool | Progress | None,
    ) -> None:
        self.own_store = db is not None and not isinstance(db, ResultStore)
        self.store: ResultStore | None
        if isinstance(db, ResultStore) or db is None:
            self.store = db
        else:
            self.store = ResultStore(db)
        self.own_executor = not isinstance(executor, SweepExecutor)
        try:
            self.executor = (
                make_executor(str(executor), workers=workers, scheduler=scheduler)
                if self.own_executor
                else executor
            )
        except BaseException:
            if self.own_store and self.store is not None:
                self.store.close()
            raise
        bar = progress if isinstance(progress, Progress) else Progress(enabled=progress)
        self.runner = Runner(
            self.executor,  # type: ignore[arg-type]
            self.store,
            timeout=timeout,
            retry_failed=retry_failed,
            progress=bar,
        )

    def __enter__(self) -> _Session:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if self.own_executor:
            # Interrupted or failed: the tasks in flight are not waited for.
            self.executor.close(abandon=exc_type is not None)  # type: ignore[union-attr]
        if self.own_store and self.store is not None:
            self.store.close()


def stability_boundary(
    vehicle: Vehicle | VehicleParams | Mapping[str, Any] | None = None,
    slopes_deg: ArrayLike | None = None,
    *,
    vy_range: tuple[float, float] = VY_RANGE_MPS,
    resolution: float = RESOLUTION_MPS,
    scan: float | None = None,
    vz: float = 1.5,
    gear: str = "adaptive",
    physics: Physics | Mapping[str, Any] | None = None,
    dt: float = DEFAULT_DT,
    duration: float = DURATION_S,
    settle_speed: float = SETTLE_SPEED,
    settle_time: float = SETTLE_TIME_S,
    simulate_excluded: bool = False,
    executor: str | SweepExecutor = "processes",
    workers: int | None = None,
    scheduler: str | None = None,
    db: str | Path | ResultStore | None = None,
    retry_failed: bool = False,
    timeout: float | None = DEFAULT_TIMEOUT_S,
    progress: bool | Progress | None = None,
    function: str | None = None,
    function_params: Mapping[str, Any] | None = None,
) -> BoundaryResult:
    """Search the stability boundary at each slope (paper section 4.3).

    Args:
        vehicle: The vehicle (a paper-style Vehicle or its VehicleParams; default the
            paper's UAV).
        slopes_deg: Slopes [deg], each in [0, 90) (default the paper's, 0 to 20 by 0.5).
        vy_range: Range of horizontal speeds (lowest, highest) [m/s].
        resolution: Bisection resolution [m/s] (the lattice step).
        scan: Safety scan step [m/s] (None: :data:`MAP_SCAN_MPS` for three slopes or more,
            :data:`SCAN_MPS` for fewer): an island narrower than it that no scan point meets
            at any slope is missed.
        vz: Descent speed at touchdown [m/s], positive down.
        gear: ``"adaptive"`` or ``"conventional"``.
        physics: The physics (default :meth:`Physics.paper`).
        dt: Time step [s].
        duration: Longest simulated time of one landing [s].
        settle_speed: Early stop once every velocity stays below this [m/s or rad/s].
        settle_time: ... for this long [s].
        simulate_excluded: Simulate the points the paper excludes instead of leaving them out.
        executor: ``"processes"`` (default), ``"dask"``, ``"inline"`` or a SweepExecutor.
        workers: Worker count (default one per core).
        scheduler: Dask scheduler address (``executor="dask"``; None: a local cluster).
        db: Results store (a path or an open ResultStore); rerunning resumes from it.
        retry_failed: Run the store's failed results (error, timeout) once more.
        timeout: Wall-clock budget of one simulation [s].
        progress: Show a progress bar (None: on an interactive terminal outside CI).
        function: Instead of landings, evaluate ``function(slope_deg, vy, **function_params)``
            (an import path ``"module:name"``; see :class:`~uavland.sweep.tasks.FunctionTask`).
        function_params: Its keyword arguments.
    """
    slopes = slope_list(slopes_deg)
    if scan is None:
        scan = MAP_SCAN_MPS if len(slopes) >= MAP_MIN_SLOPES else SCAN_MPS
    spec = SearchSpec(
        vy_range=vy_range,
        resolution=resolution,
        scan=scan,
        vz=vz,
        simulate_excluded=simulate_excluded,
    )
    proto = prototype_task(
        vehicle=vehicle,
        physics=physics,
        gear=gear,
        vz=vz,
        dt=dt,
        duration=duration,
        settle_speed=settle_speed,
        settle_time=settle_time,
        function=function,
        function_params=function_params,
    )
    with _Session(executor, workers, scheduler, db, timeout, retry_failed, progress) as session:
        [(boundaries, _)] = session.runner.drive([map_search(slopes, proto, spec)])
        stats = session.runner.stats
        where = session.executor.describe()  # type: ignore[union-attr]
    settings = _settings(proto, spec, where)
    return BoundaryResult(
        boundaries=tuple(boundaries),
        settings=settings,
        family=proto.family,
        stats=stats,
    )


def _settings(proto: Task, spec: SearchSpec, executor: str) -> dict[str, Any]:
    inputs = proto.inputs()
    shared = {k: v for k, v in inputs.items() if k not in ("slope_deg", "vy_mps")}
    return {
        **shared,
        "vy_range_mps": list(spec.vy_range),
        "resolution_mps": spec.resolution,
        "scan_mps": spec.scan,
        "vz_mps": spec.vz,
        "simulate_excluded": spec.simulate_excluded,
        "excluded_rule": "vy < 0 and |vy| tan(alpha) > vz",
        "executor": executor,
        "uavland": __version__,
    }


__all__ = [
    "EXCLUDED",
    "PAPER_SLOPES_DEG",
    "RESOLUTION_MPS",
    "MAP_SCAN_MPS",
    "SCAN_MPS",
    "VY_RANGE_MPS",
    "BoundaryResult",
    "SearchSpec",
    "SlopeBoundary",
    "Transition",
    "check_slopes",
    "find_transitions",
    "lattice_speed",
    "range_from_spec",
    "search_indices",
    "slope_search",
    "slope_list",
    "slopes_from_spec",
    "stability_boundary",
    "stable_runs",
]
