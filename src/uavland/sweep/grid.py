"""Full maps: every (slope, vy) cell of a grid.

:func:`stability_grid` simulates every cell (a map for a figure, at the grid's resolution; the
boundary search is the way to a boundary at 1 mm/s) and returns a :class:`GridResult`. The
grid's speeds (:func:`grid_speeds`), its cells and the limit on a map's size are shared with
the Monte Carlo maps of :mod:`uavland.sweep.montecarlo`.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavland.errors import ParameterError
from uavland.landing import LandingSpec
from uavland.sweep.boundary import _Session, _settings, prototype_task
from uavland.sweep.landing import STABLE
from uavland.sweep.landing import is_excluded as _is_excluded
from uavland.sweep.lattice import EXCLUDED, SearchSpec, slope_list
from uavland.sweep.options import SweepOptions, resolve
from uavland.sweep.results import SlopeBoundary, summarise
from uavland.sweep.runner import RunStats
from uavland.sweep.tasks import LandingTask, Task


def speeds_from(values: ArrayLike) -> list[float]:
    """Grid speeds [m/s], rounded to 1e-10 (so they hit the boundary search's lattice)."""
    out = [round(float(v), 10) + 0.0 for v in np.atleast_1d(np.asarray(values, dtype=float))]
    if not out or not all(math.isfinite(v) for v in out):
        raise ParameterError("vys_mps", f"must be finite speeds [m/s], got {out}")
    if len(set(out)) != len(out):
        raise ParameterError("vys_mps", "has repeated speeds")
    return sorted(out)


def grid_speeds(lo: float, hi: float, step: float) -> list[float]:
    """Speeds lo, lo + step, ... <= hi [m/s] (the ``--vy-step`` of a grid)."""
    if not (math.isfinite(step) and step > 0.0):
        raise ParameterError("--vy-step", f"must be > 0 [m/s], got {step!r}")
    n = math.floor((hi - lo) / step + 1e-9)
    if n > 1_000_000:
        raise ParameterError("--vy-step", f"gives {n + 1} speeds; allowed at most 1000001")
    return speeds_from([lo + i * step for i in range(n + 1)])


@dataclass(frozen=True, slots=True)
class GridResult:
    """Outcomes of every cell.

    Attributes:
        slopes_deg: Rows [deg].
        vys_mps: Columns [m/s].
        outcomes: Outcome per (slope, vy); ``excluded`` where the point was left out.
        settings: The inputs.
        family: Family key of the tasks.
        stats: What the sweep ran and reused.
    """

    slopes_deg: tuple[float, ...]
    vys_mps: tuple[float, ...]
    outcomes: tuple[tuple[str, ...], ...]
    settings: dict[str, Any]
    family: str
    stats: RunStats = field(default_factory=RunStats)

    def outcome_array(self) -> NDArray[np.object_]:
        """Outcomes as an array (slopes x speeds) of strings."""
        return np.array(self.outcomes, dtype=object)

    def stable_mask(self) -> NDArray[np.bool_]:
        """True where stable."""
        return self.outcome_array() == STABLE

    def boundaries(self) -> list[SlopeBoundary]:
        """The boundary at each slope as the grid resolves it (to its speed step)."""
        vz = float(self.settings.get("vz_mps", 1.5))
        out = []
        vys = self.vys_mps
        step = min(np.diff(vys)) if len(vys) > 1 else 1.0
        for s, row in zip(self.slopes_deg, self.outcomes, strict=True):
            # index the grid's speeds as lattice points of its own step
            known = {int(round(v / step)): o for v, o in zip(vys, row, strict=True)}
            out.append(summarise(s, known, step, (vys[0], vys[-1]), vz))
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "slopes_deg": list(self.slopes_deg),
            "vys_mps": list(self.vys_mps),
            "outcomes": [list(r) for r in self.outcomes],
            "boundaries": [b.to_dict() for b in self.boundaries()],
            "settings": self.settings,
            "family": self.family,
            "run": self.stats.to_dict(),
        }

    def to_csv(self, path: str | Path | None = None) -> str:
        """Long format: slope_deg, vy_mps, outcome."""
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(["slope_deg", "vy_mps", "outcome"])
        for s, row in zip(self.slopes_deg, self.outcomes, strict=True):
            for v, o in zip(self.vys_mps, row, strict=True):
                w.writerow([s, v, o])
        text = buf.getvalue()
        if path is not None:
            Path(path).write_text(text)
        return text

    def to_dataframe(self) -> Any:
        """The map as a :class:`pandas.DataFrame` in long format, as :meth:`to_csv`.

        One row per cell (``slope_deg``, ``vy_mps``, ``outcome``), by slope then speed;
        ``attrs["settings"]`` holds the inputs (``pip install 'uavland[data]'``).

        Raises:
            ParameterError: pandas is not installed.
        """
        from uavland._optional import import_pandas

        pd = import_pandas("GridResult.to_dataframe")
        frame = pd.DataFrame(
            [
                {"slope_deg": s, "vy_mps": v, "outcome": o}
                for s, row in zip(self.slopes_deg, self.outcomes, strict=True)
                for v, o in zip(self.vys_mps, row, strict=True)
            ],
            columns=["slope_deg", "vy_mps", "outcome"],
        )
        frame.attrs["settings"] = dict(self.settings)
        return frame

    def plot(self, path: str | Path | None = None, **kwargs: Any) -> Any:
        """The map as a Figure 10-style :class:`matplotlib.figure.Figure` (saved to ``path``).

        The keywords are :func:`uavland.sweep.plot.plot_grid`'s.
        """
        from uavland.sweep.plot import plot_grid

        return plot_grid(self, path, **kwargs)


def _cells(
    proto: LandingTask | Any,
    slopes: Sequence[float],
    vys: Sequence[float],
    vz: float,
    simulate_excluded: bool,
) -> dict[tuple[int, int], Task | None]:
    cells: dict[tuple[int, int], Task | None] = {}
    for i, s in enumerate(slopes):
        for j, v in enumerate(vys):
            skip = not simulate_excluded and _is_excluded(s, v, vz)
            cells[i, j] = None if skip else proto.with_point(s, v)
    return cells


#: A map of more landings than this is refused before any is run: about three days on two
#: cores at a landing's typical 50 ms (benchmarks/bench_boundary.py).
MAX_SIMULATIONS = 10_000_000


def check_simulation_count(n: int, option: str, what: str) -> None:
    """Refuse a map of more than :data:`MAX_SIMULATIONS` landings (``what``: how it is made)."""
    if n > MAX_SIMULATIONS:
        raise ParameterError(
            option,
            f"{what} is {n:.3g} landings, more than the {MAX_SIMULATIONS:.0e} allowed (about "
            "three days on two cores); use a coarser grid",
        )


def stability_grid(
    spec: LandingSpec | None = None,
    slopes_deg: ArrayLike | None = None,
    vys_mps: ArrayLike | None = None,
    *,
    options: SweepOptions | None = None,
    simulate_excluded: bool = False,
    function: str | None = None,
    function_params: Mapping[str, Any] | None = None,
    **deprecated: Any,
) -> GridResult:
    """Simulate every cell of a (slope, vy) grid.

    Arguments as :func:`~uavland.sweep.boundary.stability_boundary` (``spec`` the landing,
    ``options`` how the landings run, the old keywords deprecated); ``vys_mps`` are the grid's
    speeds [m/s] (default -15 to 15 by 0.25).
    """
    spec, options, _ = resolve("stability_grid", spec, options, deprecated)
    slopes = slope_list(slopes_deg)
    vys = speeds_from(grid_speeds(-15.0, 15.0, 0.25) if vys_mps is None else vys_mps)
    check_simulation_count(
        len(slopes) * len(vys), "--vy-step", f"{len(slopes)} slopes x {len(vys)} speeds"
    )
    proto = prototype_task(spec, function=function, function_params=function_params)
    vz = spec.vz
    cells = _cells(proto, slopes, vys, vz, simulate_excluded)
    with _Session(options) as session:
        results = session.runner.map([t for t in cells.values() if t is not None])
        stats = session.runner.stats
        where = session.executor.describe()  # type: ignore[union-attr]
    outcomes = tuple(
        tuple(
            EXCLUDED if cells[i, j] is None else results[cells[i, j].key].outcome  # type: ignore[union-attr]
            for j in range(len(vys))
        )
        for i in range(len(slopes))
    )
    settings = {
        **_settings_plain(proto, vz, simulate_excluded, where),
        "mode": "grid",
    }
    return GridResult(
        slopes_deg=tuple(slopes),
        vys_mps=tuple(vys),
        outcomes=outcomes,
        settings=settings,
        family=proto.family,
        stats=stats,
    )


def _settings_plain(proto: Task, vz: float, simulate_excluded: bool, where: str) -> dict[str, Any]:
    s = _settings(proto, SearchSpec(vz=vz, simulate_excluded=simulate_excluded), where)
    for k in ("vy_range_mps", "resolution_mps", "scan_mps", "scan_staggered"):
        s.pop(k, None)
    return s


__all__ = [
    "MAX_SIMULATIONS",
    "GridResult",
    "check_simulation_count",
    "grid_speeds",
    "speeds_from",
    "stability_grid",
]
