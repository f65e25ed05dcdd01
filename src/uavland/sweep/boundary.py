"""The stability boundary (paper section 4.3, Figure 10): every transition, at every slope.

For each slope the search works on the lattice of speeds ``vy = k * resolution`` (1 mm/s by
default) inside the requested range, and the slopes are searched together
(:func:`map_search`), each using what its neighbours found:

1. **Scan**: every ``scan``-th lattice point, the range's ends, vy = 0, and the first speed
   past the excluded region: the safety scan (by default 3 m/s on a map of three slopes or
   more, staggered: every other slope's points half a step off, so that two neighbouring
   slopes sample the range every 1.5 m/s together; 0.25 m/s on fewer slopes).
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

Reported per slope (:class:`~uavland.sweep.results.SlopeBoundary`): the stable interval that
contains vy = 0, ``[vy_min_mps, vy_max_mps]``, whose ends are the outermost speeds *simulated
stable* (so the true boundary lies within one resolution step outside them), what limits each
end (``transition``, ``excluded`` or ``range``), and every transition found.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator, Iterator, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uavland._version import __version__
from uavland.landing import LandingSpec
from uavland.sweep.executors import SweepExecutor, make_executor
from uavland.sweep.landing import OVERTURNED, STABLE
from uavland.sweep.lattice import (
    EXCLUDED,
    MAP_MIN_SLOPES,
    MAP_SCAN_MPS,
    PAPER_SLOPES_DEG,
    RESOLUTION_MPS,
    SCAN_MPS,
    VY_RANGE_MPS,
    SearchSpec,
    check_slopes,
    lattice_speed,
    range_from_spec,
    slope_list,
    slopes_from_spec,
    stable_runs,
)
from uavland.sweep.options import SweepOptions, resolve
from uavland.sweep.progress import Progress
from uavland.sweep.results import BoundaryResult, SlopeBoundary, Transition, summarise
from uavland.sweep.runner import Batch, Runner, Search
from uavland.sweep.store import ResultStore
from uavland.sweep.tasks import FunctionTask, LandingTask, Result, Task


# ------------------------------------------------------------------------------- search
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
        Every index it knows, with its outcome (:data:`~uavland.sweep.lattice.EXCLUDED` for
        excluded ones).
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
    return summarise(slope_deg, known, spec.resolution, spec.vy_range, spec.vz)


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
    return summarise(slope_deg, known, spec.resolution, spec.vy_range, spec.vz), results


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
    offset: int = 0,
) -> tuple[set[int], dict[int, str]]:
    """The scan of one slope: the indices to evaluate, and the excluded ones it settles.

    Every ``scan_step``-th index (those equal to ``offset`` modulo the step), the range's
    ends, vy = 0, and both sides of the excluded region's edge (so that a stable interval
    reaching it ends exactly there).
    """
    first = math.ceil((lo_index - offset) / scan_step) * scan_step + offset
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


def map_scans(
    slopes_deg: Sequence[float], spec: SearchSpec, stagger: bool | None = None
) -> list[tuple[set[int], dict[int, str]]]:
    """The safety scan of every slope of a map: :func:`scan_points` of each, in order.

    ``stagger`` (default: on for :data:`~uavland.sweep.lattice.MAP_MIN_SLOPES` slopes or
    more) shifts every other slope's scan by half a step.
    """
    if stagger is None:
        stagger = len(slopes_deg) >= MAP_MIN_SLOPES
    lo, hi = spec.indices()
    return [
        scan_points(
            lo,
            hi,
            spec.scan_step,
            spec.excluded_index(s),
            spec.scan_step // 2 if stagger and i % 2 else 0,
        )
        for i, s in enumerate(slopes_deg)
    ]


def default_scan(n_slopes: int) -> float:
    """The safety scan step [m/s] of a search over ``n_slopes`` slopes.

    The staggered :data:`~uavland.sweep.lattice.MAP_SCAN_MPS` for a map,
    :data:`~uavland.landing.SCAN_MPS` for fewer than
    :data:`~uavland.sweep.lattice.MAP_MIN_SLOPES` slopes.
    """
    return MAP_SCAN_MPS if n_slopes >= MAP_MIN_SLOPES else SCAN_MPS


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
    stagger: bool | None = None,
) -> Search[tuple[list[SlopeBoundary], dict[str, Result]]]:
    """The search over every slope at once, each slope using what its neighbours know.

    1. **Scan** every slope (:func:`scan_points`, every ``spec.scan`` m/s): the safety scan.
       ``stagger`` (default: on for :data:`~uavland.sweep.lattice.MAP_MIN_SLOPES` slopes or
       more) shifts every other slope's scan by half a step, so that two neighbouring slopes
       together sample the range every half step, and the propagation (3.) carries what one
       of them meets to the other.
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
    excluded = [spec.excluded_index(s) for s in slopes_deg]
    known: list[dict[int, str]] = []
    asks: dict[int, set[int]] = {}
    for i, (todo, settled) in enumerate(map_scans(slopes_deg, spec, stagger)):
        known.append(dict(settled))
        asks[i] = todo
    tiers = [_tier(i, n) for i in range(n)]
    results: dict[str, Result] = {}

    def task_at(i: int, k: int) -> LandingTask | FunctionTask:
        return prototype.with_point(slopes_deg[i], lattice_speed(k, spec.resolution))

    def likely_next(
        tasks: Mapping[tuple[int, int], LandingTask | FunctionTask],
    ) -> Callable[[Mapping[str, Result]], Iterator[LandingTask | FunctionTask]]:
        """The next round's likely tasks, given the results of this round so far."""

        def speculate(so_far: Mapping[str, Result]) -> Iterator[LandingTask | FunctionTask]:
            base = [dict(k) for k in known]
            pending = []
            for (i, k), task in tasks.items():
                got = so_far.get(task.key)
                if got is None:
                    pending.append((i, k))
                else:
                    base[i][k] = got.outcome
            # the round as if it ended now, then each pending point either way
            for point, outcome in [(None, STABLE)] + [
                (p, o) for p in pending for o in (STABLE, OVERTURNED)
            ]:
                guess = [dict(k) for k in base]
                if point is not None:
                    guess[point[0]][point[1]] = outcome
                for i, ks in sorted(_next_map_round(guess, excluded, tiers, guided).items()):
                    for k in sorted(ks):
                        if (i, k) not in tasks:
                            yield task_at(i, k)

        return speculate

    while asks:
        tasks = {(i, k): task_at(i, k) for i, ks in asks.items() for k in sorted(ks)}
        got = yield Batch(tasks.values(), likely_next(tasks))
        for (i, k), task in tasks.items():
            results[task.key] = got[task.key]
            known[i][k] = got[task.key].outcome
        asks = _next_map_round(known, excluded, tiers, guided)
    boundaries = [
        summarise(s, known[i], spec.resolution, spec.vy_range, spec.vz)
        for i, s in enumerate(slopes_deg)
    ]
    return boundaries, results


# ---------------------------------------------------------------------------- the API
def prototype_task(
    spec: LandingSpec | None = None,
    *,
    function: str | None = None,
    function_params: Mapping[str, Any] | None = None,
) -> LandingTask | FunctionTask:
    """The task of the point (0, 0) that every point of a sweep copies.

    Args:
        spec: The landing (None: :class:`~uavland.landing.LandingSpec`'s defaults).
        function: Instead of landings, an import path ``"module:name"`` of a function of
            ``(slope_deg, vy, **function_params)`` (:class:`~uavland.sweep.tasks.FunctionTask`).
        function_params: Its keyword arguments.
    """
    if function is not None:
        return FunctionTask.create(function, 0.0, 0.0, **dict(function_params or {}))
    return LandingTask.from_spec(spec if spec is not None else LandingSpec(), 0.0, 0.0)


class _Session:
    """Executor, store and runner of one sweep, opened and closed together."""

    def __init__(self, options: SweepOptions) -> None:
        executor, workers, scheduler = options.executor, options.workers, options.scheduler
        db, timeout, progress = options.db, options.timeout, options.progress
        retry_failed = options.retry_failed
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
            speculate=options.speculate,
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
    spec: LandingSpec | None = None,
    slopes_deg: ArrayLike | None = None,
    *,
    options: SweepOptions | None = None,
    vy_range: tuple[float, float] = VY_RANGE_MPS,
    resolution: float = RESOLUTION_MPS,
    scan: float | None = None,
    simulate_excluded: bool = False,
    function: str | None = None,
    function_params: Mapping[str, Any] | None = None,
    **deprecated: Any,
) -> BoundaryResult:
    """Search the stability boundary at each slope (paper section 4.3).

    Args:
        spec: The landing: vehicle, physics, gear, descent speed, step, duration and early
            stops (default :class:`~uavland.landing.LandingSpec`'s: the paper's UAV and
            physics, adaptive gear, 1.5 m/s). A vehicle here, and the keywords ``vehicle``,
            ``gear``, ``vz``, ``physics``, ``dt``, ``duration``, ``settle_speed``,
            ``settle_time``, are the deprecated form (:mod:`uavland.sweep.options`).
        slopes_deg: Slopes [deg], each in [0, 90) (default the paper's, 0 to 20 by 0.5).
        options: How the landings run: executor, workers, store, budget, progress
            (:class:`~uavland.sweep.options.SweepOptions`; its fields as keywords are the
            deprecated form).
        vy_range: Range of horizontal speeds (lowest, highest) [m/s].
        resolution: Bisection resolution [m/s] (the lattice step).
        scan: Safety scan step [m/s] (None: :data:`~uavland.sweep.lattice.MAP_SCAN_MPS` for
            three slopes or more, :data:`~uavland.sweep.lattice.SCAN_MPS` for fewer): an
            island narrower than it that no scan point meets at any slope is missed.
        simulate_excluded: Simulate the points the paper excludes instead of leaving them out.
        function: Instead of landings, evaluate ``function(slope_deg, vy, **function_params)``
            (an import path ``"module:name"``; see :class:`~uavland.sweep.tasks.FunctionTask`).
        function_params: Its keyword arguments.
        **deprecated: The old keywords (see ``spec`` and ``options``).
    """
    spec, options, _ = resolve("stability_boundary", spec, options, deprecated)
    slopes = slope_list(slopes_deg)
    if scan is None:
        scan = default_scan(len(slopes))
    search = SearchSpec(
        vy_range=vy_range,
        resolution=resolution,
        scan=scan,
        vz=spec.vz,
        simulate_excluded=simulate_excluded,
    )
    proto = prototype_task(spec, function=function, function_params=function_params)
    with _Session(options) as session:
        [(boundaries, _)] = session.runner.drive([map_search(slopes, proto, search)])
        stats = session.runner.stats
        where = session.executor.describe()  # type: ignore[union-attr]
    settings = _settings(proto, search, where, staggered=len(slopes) >= MAP_MIN_SLOPES)
    return BoundaryResult(
        boundaries=tuple(boundaries),
        settings=settings,
        family=proto.family,
        stats=stats,
    )


def _settings(
    proto: Task, spec: SearchSpec, executor: str, *, staggered: bool = False
) -> dict[str, Any]:
    inputs = proto.inputs()
    shared = {k: v for k, v in inputs.items() if k not in ("slope_deg", "vy_mps")}
    return {
        **shared,
        "vy_range_mps": list(spec.vy_range),
        "resolution_mps": spec.resolution,
        "scan_mps": spec.scan,
        "scan_staggered": staggered,
        "vz_mps": spec.vz,
        "simulate_excluded": spec.simulate_excluded,
        "excluded_rule": "vy < 0 and |vy| tan(alpha) > vz",
        "executor": executor,
        "uavland": __version__,
    }


__all__ = [
    "default_scan",
    "map_scans",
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
