"""Landing stability boundaries at scale: searches, maps, Monte Carlo, stores, envelopes.

The parts, from one point to the landing judgment:

* :mod:`~uavland.sweep.landing`: one landing from touchdown, stopped early, classified;
  the excluded region and the up-slope trend line;
* :mod:`~uavland.sweep.tasks`: a point as a pure, content-keyed task;
* :mod:`~uavland.sweep.executors`: local processes (default), a Dask cluster, inline;
* :mod:`~uavland.sweep.store`: the SQLite results store (resume, one row per simulation);
* :mod:`~uavland.sweep.runner`: the driver (reuse, failures, progress);
* :mod:`~uavland.sweep.lattice`: the slopes, the speed lattice and the search's spec;
* :mod:`~uavland.sweep.results`: what a search returns (one slope, the boundary table);
* :mod:`~uavland.sweep.boundary`: the boundary search (scan + bisection, every transition);
* :mod:`~uavland.sweep.grid`: full grids;
* :mod:`~uavland.sweep.parameters`: dotted parameter paths (``friction.mu_s``, ``vz``);
* :mod:`~uavland.sweep.montecarlo`: draws of uncertain parameters, probability maps;
* :mod:`~uavland.sweep.envelope`: the landing envelope (``is_safe``, ``margin``);
* :mod:`~uavland.sweep.plot`: Figure 10 (it takes results; they do not import it).
"""

from uavland.sweep.boundary import (
    BoundaryResult,
    SearchSpec,
    SlopeBoundary,
    Transition,
    find_transitions,
    stability_boundary,
)
from uavland.sweep.envelope import EnvelopeQuery, LandingEnvelope
from uavland.sweep.executors import (
    DaskExecutor,
    InlineExecutor,
    ProcessExecutor,
    SweepExecutor,
    make_executor,
)
from uavland.sweep.grid import GridResult, stability_grid
from uavland.sweep.landing import (
    OUTCOMES,
    exclusion_edge,
    is_excluded,
    simulate_landing,
    upslope_trend_vy,
)
from uavland.sweep.montecarlo import Normal, ProbabilityMap, Uniform, stability_probability
from uavland.sweep.options import SweepOptions
from uavland.sweep.runner import Runner, RunStats
from uavland.sweep.store import ResultStore
from uavland.sweep.tasks import FunctionTask, LandingTask, Result, content_key, execute

__all__ = [
    "OUTCOMES",
    "BoundaryResult",
    "DaskExecutor",
    "EnvelopeQuery",
    "FunctionTask",
    "GridResult",
    "InlineExecutor",
    "LandingEnvelope",
    "LandingTask",
    "Normal",
    "ProbabilityMap",
    "ProcessExecutor",
    "Result",
    "ResultStore",
    "RunStats",
    "Runner",
    "SearchSpec",
    "SlopeBoundary",
    "SweepExecutor",
    "SweepOptions",
    "Transition",
    "Uniform",
    "content_key",
    "exclusion_edge",
    "execute",
    "find_transitions",
    "is_excluded",
    "make_executor",
    "simulate_landing",
    "stability_boundary",
    "stability_grid",
    "stability_probability",
    "upslope_trend_vy",
]
