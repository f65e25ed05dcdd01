"""The first stable-to-overturned transition at one slope: the calibration's boundary search.

The calibration fits the paper's flat-ground boundary (+1.728 m/s) and the sensitivity study
ranks parameters by how they move it; both ask for the first transition from vy = 0 towards
one sign, for one landing spec or for many. :func:`first_transition_search` is that search
as a runner search (:data:`~uavland.sweep.runner.Search`), on the lattice of the map search
(``vy = k * resolution``, :func:`~uavland.sweep.boundary.lattice_speed`), so its landings have
the keys of the map's at the same resolution and share its results store:

1. **Scan** vy = scan, 2 scan, ... up to ``vy_max`` (vy = 0 counts as stable, unsimulated),
   ``batch`` points at a time, until a point is not stable.
2. **Bisect** between the last stable scan point and that one, until the two are neighbours
   on the lattice; the transition is their middle (within half a resolution of the truth).

Every landing is one :class:`~uavland.sweep.tasks.LandingTask`, classified by
:func:`uavland.landing.classify`; :func:`first_transitions` runs the searches of many specs
together on one executor (processes, Dask or inline), with the store (``db``), resume,
timeouts and a progress bar. An outcome other than ``stable`` counts as not stable; a search
that met a failed task (``error``, ``timeout``) reports it in ``failures``. Excluded points
(:func:`~uavland.landing.is_excluded`) are simulated like any other, as the calibration always
did.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from uavland.errors import ParameterError
from uavland.landing import FAILED, SCAN_MPS, STABLE, LandingSpec
from uavland.sweep.boundary import RESOLUTION_MPS, _Session, lattice_speed
from uavland.sweep.lattice import midpoint
from uavland.sweep.options import SweepOptions
from uavland.sweep.runner import RunStats, Search
from uavland.sweep.tasks import FunctionTask, LandingTask

#: Default highest speed searched, abs(vy) [m/s]: the paper's range.
VY_MAX_MPS = 15.0
#: Tolerance of the range's end on the lattice [-]: vy_max / resolution within this of a whole
#: number is that number (0.3 / 0.1 is 2.9999999999999996).
_LATTICE_EPS = 1e-9


@dataclass(frozen=True, slots=True)
class FirstTransition:
    """The first transition from vy = 0 towards ``sign`` at one slope.

    Attributes:
        slope_deg: Slope [deg].
        sign: +1 (towards positive vy) or -1.
        boundary_mps: The middle of the bracket [m/s] (signed), or None when every speed up
            to ``vy_max`` stayed up.
        vy_below_mps: The bracket's end nearer vy = 0, stable [m/s] (None without a bracket).
        vy_above_mps: Its far end, not stable [m/s].
        points: Every point landed, (vy [m/s], outcome), in the order asked.
        failures: The points whose task failed, (vy [m/s], outcome, message).
        wall_time_s: Wall time of the search [s] (overlapping the others' when run together).
    """

    slope_deg: float
    sign: int
    boundary_mps: float | None
    vy_below_mps: float | None
    vy_above_mps: float | None
    points: tuple[tuple[float, str], ...]
    failures: tuple[tuple[float, str, str | None], ...]
    wall_time_s: float


def check_search(sign: int, vy_max: float, resolution: float, scan: float) -> None:
    """Validate the settings of a first-transition search.

    Raises:
        ParameterError: ``sign`` not +-1; ``vy_max`` or ``resolution`` not > 0 [m/s];
            ``scan`` not in (resolution, vy_max] [m/s].
    """
    if isinstance(sign, bool) or sign not in (1, -1):
        raise ParameterError("sign", f"must be +1 or -1, got {sign!r}")
    for name, value in (("vy_max", vy_max), ("resolution", resolution)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
            raise ParameterError(name, f"must be > 0 [m/s], got {value!r}")
    if not (isinstance(scan, (int, float)) and math.isfinite(scan) and resolution < scan <= vy_max):
        raise ParameterError("scan", f"must be in (resolution, vy_max] [m/s], got {scan!r}")


def first_transition_search(
    slope_deg: float,
    prototype: LandingTask | FunctionTask,
    *,
    sign: int = 1,
    vy_max: float = VY_MAX_MPS,
    resolution: float = RESOLUTION_MPS,
    scan: float = SCAN_MPS,
    batch: int = 1,
) -> Search[FirstTransition]:
    """The search (see the module docstring) over tasks like ``prototype``.

    Args:
        slope_deg: Slope [deg].
        prototype: The task every point copies (:meth:`LandingTask.with_point`).
        sign: +1 for the transition at positive vy, -1 for the negative one.
        vy_max: Highest speed searched, abs(vy) [m/s].
        resolution: Lattice step [m/s].
        scan: Scan step [m/s] (rounded to whole lattice steps).
        batch: Scan points asked at once (more keep more workers busy; the points past the
            first unstable one are landed for nothing).
    """
    check_search(sign, vy_max, resolution, scan)
    start = time.perf_counter()
    step = max(1, round(scan / resolution))
    last = math.floor(vy_max / resolution + _LATTICE_EPS)
    points: list[tuple[float, str]] = []
    failures: list[tuple[float, str, str | None]] = []

    def speed(index: int) -> float:
        return sign * lattice_speed(index, resolution) + 0.0

    def land(indices: list[int]) -> Search[dict[int, bool]]:
        tasks = {i: prototype.with_point(slope_deg, speed(i)) for i in indices}
        got = yield list(tasks.values())
        stable = {}
        for i, task in tasks.items():
            result = got[task.key]
            points.append((speed(i), result.outcome))
            if result.outcome in FAILED:
                failures.append((speed(i), result.outcome, result.message))
            stable[i] = result.outcome == STABLE
        return stable

    lo, hi = 0, None
    index = step
    while hi is None and index <= last:
        chunk = [index + k * step for k in range(max(1, batch)) if index + k * step <= last]
        stable = yield from land(chunk)
        for i in chunk:
            if not stable[i]:
                hi = i
                break
            lo = i
        index = chunk[-1] + step
    if hi is not None:
        while hi - lo > 1:
            mid = (lo + hi) // 2
            stable = yield from land([mid])
            lo, hi = (mid, hi) if stable[mid] else (lo, mid)
    below = None if hi is None else speed(lo)
    above = None if hi is None else speed(hi)
    return FirstTransition(
        slope_deg=float(slope_deg),
        sign=sign,
        boundary_mps=(None if below is None or above is None else midpoint(below, above)),
        vy_below_mps=below,
        vy_above_mps=above,
        points=tuple(points),
        failures=tuple(failures),
        wall_time_s=time.perf_counter() - start,
    )


def first_transitions(
    specs: Sequence[LandingSpec],
    slope_deg: float,
    *,
    sign: int = 1,
    vy_max: float = VY_MAX_MPS,
    resolution: float = RESOLUTION_MPS,
    scan: float = SCAN_MPS,
    options: SweepOptions | None = None,
    on_result: Callable[[int, FirstTransition], None] | None = None,
) -> tuple[list[FirstTransition], RunStats]:
    """The first transition of each spec at one slope, searched together on one runner.

    Args:
        specs: The landings.
        slope_deg: Slope [deg].
        sign: +1 for the transition at positive vy, -1 for the negative one.
        vy_max: Highest speed searched, abs(vy) [m/s].
        resolution: Lattice step [m/s].
        scan: Scan step [m/s].
        options: How the landings run (:class:`~uavland.sweep.options.SweepOptions`; default
            its defaults: processes, one per core).
        on_result: Called with (index in ``specs``, its answer) as each search ends.

    Returns:
        The answers in the order of ``specs``, and what the runner did.
    """
    check_search(sign, vy_max, resolution, scan)
    protos = [LandingTask.from_spec(spec, float(slope_deg), 0.0) for spec in specs]
    with _Session(options if options is not None else SweepOptions()) as session:
        spare = max(1, session.executor.workers // max(1, len(protos)))  # type: ignore[union-attr]

        def search(i: int) -> Search[FirstTransition]:
            answer = yield from first_transition_search(
                slope_deg,
                protos[i],
                sign=sign,
                vy_max=vy_max,
                resolution=resolution,
                scan=scan,
                batch=spare,
            )
            if on_result is not None:
                on_result(i, answer)
            return answer

        answers = session.runner.drive([search(i) for i in range(len(protos))])
        return answers, session.runner.stats


__all__ = [
    "VY_MAX_MPS",
    "FirstTransition",
    "check_search",
    "first_transition_search",
    "first_transitions",
]
