"""What a boundary search returns: transitions, one slope's boundary, the boundary table.

:class:`Transition` and :class:`SlopeBoundary` (one slope), :func:`summarise` (a slope's
evaluated lattice points as its :class:`SlopeBoundary`, used by the search, the grids and the
command line) and :class:`BoundaryResult` (the table, with its CSV, JSON, DataFrame, plot and
envelope). The plot and the envelope are built by :mod:`uavland.sweep.plot` and
:mod:`uavland.sweep.envelope`, which take a result and do not import this module at run time
(so that the convenience methods here make no import cycle).
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uavland.errors import ParameterError
from uavland.sweep.landing import STABLE, exclusion_edge, upslope_trend_vy
from uavland.sweep.lattice import EXCLUDED, lattice_speed, midpoint, segments, stable_runs
from uavland.sweep.runner import RunStats


def rows_to_csv(
    rows: Sequence[Mapping[str, Any]],
    path: str | Path | None = None,
    empty_header: Sequence[str] = (),
) -> str:
    """CSV text of dict rows (None as an empty cell), written to ``path`` if given.

    The header is the first row's keys (``empty_header`` when there is no row).
    """
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else list(empty_header))
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if v is None else v for k, v in row.items()})
    text = buf.getvalue()
    if path is not None:
        Path(path).write_text(text)
    return text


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


def summarise(
    slope_deg: float,
    known: Mapping[int, str],
    resolution: float,
    vy_range: tuple[float, float],
    vz: float,
) -> SlopeBoundary:
    """The boundary at one slope from its known lattice points (index -> outcome)."""
    order = sorted(known)
    speed = {i: lattice_speed(i, resolution) for i in order}
    transitions = []
    for a, b in zip(order, order[1:], strict=False):
        if (known[a] == STABLE) != (known[b] == STABLE):
            transitions.append(
                Transition(
                    vy_mps=midpoint(speed[a], speed[b]),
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
        return rows_to_csv(self.table_rows(), path, ["slope_deg"])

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


__all__ = ["BoundaryResult", "SlopeBoundary", "Transition", "summarise"]
