"""Figure 10 of the paper from a boundary table or a grid; a probability map (matplotlib).

Two panels, as the paper's: (a) vy >= 0 with the up-slope trend line vy = vz tan(alpha) (red
dashes), (b) vy <= 0 with the excluded region (red). Colours: stable white, overturned blue,
beyond the adaptation limit yellow, excluded red, diverged / error / timeout grey; the
background (light grey) is what was not computed.

**Only what was computed is drawn.** Each computed slope is one horizontal bar cut into the
outcomes found along it (:meth:`~uavland.sweep.results.SlopeBoundary.segments`); nothing is
drawn at a slope that was not searched. The boundary of the stable interval containing
vy = 0 is a dot at each computed slope, joined by straight lines between neighbouring computed
slopes only (that line is an interpolation, and the legend says so). The two analytic lines,
the up-slope trend vy = vz tan(alpha) and the excluded region's edge vy = -vz / tan(alpha),
are exact formulas, drawn over the computed slopes' range only. The yellow region is the
gear's adaptation limit (no landing is simulated there). Every line and colour has its entry
in the legend. With ``paper=True`` the paper's published boundary speeds (section 4.3) are
overlaid as diamonds.

Every function returns the :class:`matplotlib.figure.Figure`, draws into the axes it is given
(``ax=``, or ``axes=`` for the two panels) or into a new figure, saves it when given a path
(.png, .pdf, .svg: the format is the suffix's, vector for .pdf and .svg) and never changes
matplotlib's backend. matplotlib is imported lazily (``pip install 'uavland[viz]'``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from uavland._figures import DPI, panels, root_figure, save
from uavland.errors import ParameterError
from uavland.sweep.lattice import EXCLUDED

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from uavland.sweep.grid import GridResult
    from uavland.sweep.montecarlo import ProbabilityMap
    from uavland.sweep.results import BoundaryResult, SlopeBoundary

#: Colour of each outcome.
COLOURS = {
    "stable": "#ffffff",
    "overturned": "#3b6fd4",
    "beyond adaptation limit": "#f2d024",
    EXCLUDED: "#d62728",
    "diverged": "#8c8c8c",
    "error": "#5a5a5a",
    "timeout": "#b0b0b0",
}
#: Background of the axes: what was not computed.
NOT_COMPUTED = "#e6e6e6"
#: Colour of the up-slope trend line (the paper's red dashes) and of the exclusion edge.
TREND_COLOUR = "#d62728"
EDGE_COLOUR = "#7f0000"
#: The paper's published boundary points: marker face colour.
PAPER_COLOUR = "#ff9f1c"

#: What each outcome means, for the legend.
OUTCOME_TEXT = {
    "stable": "stable landing (simulated)",
    "overturned": "overturned: stability distance < 0 (simulated)",
    EXCLUDED: "excluded: the ground falls away faster than vz (not simulated)",
    "diverged": "the simulation diverged",
    "error": "the simulation failed (error)",
    "timeout": "the simulation timed out",
}
#: Artist ids (``Artist.get_gid()``), so that a test or a caller can find each kind of line.
GID_OUTCOME = "uavland-outcome"
GID_BOUNDARY = "uavland-boundary"
GID_ANALYTIC = "uavland-analytic"
GID_PAPER = "uavland-paper"

SlopeAxis = Literal["x", "y"]

VY_LABEL = "horizontal speed $V_Y$ [m/s]"
SLOPE_LABEL = r"slope angle $\alpha$ [deg]"


def paper_boundary_points() -> list[tuple[float, float, str]]:
    """The paper's published boundary speeds: (vy [m/s], slope [deg], what), section 4.3."""
    from uavland.paper import target

    t = target("stability_boundary")
    lo0, hi0 = t["vy_boundary_at_0deg_mps"]
    lo20, hi20 = t["vy_boundary_at_20deg_mps"]
    return [
        (float(lo0), 0.0, "at 0 deg"),
        (float(hi0), 0.0, "at 0 deg"),
        (float(lo20), 20.0, "at 20 deg"),
        (float(hi20), 20.0, "at 20 deg"),
        (
            float(t["min_positive_boundary_mps"]),
            float(t["min_positive_boundary_slope_deg"]),
            "smallest positive",
        ),
        (
            float(t["min_negative_boundary_mps"]),
            float(t["min_negative_boundary_slope_deg"]),
            "most negative",
        ),
    ]


class _Orient:
    """Maps (vy, slope) to (x, y): the slope on the y axis (uavland's default) or on x."""

    def __init__(self, slope_axis: SlopeAxis) -> None:
        if slope_axis not in ("x", "y"):
            raise ParameterError("slope_axis", f"must be 'x' or 'y', got {slope_axis!r}")
        self.slope_on_y = slope_axis == "y"

    def xy(self, vy: Any, slope: Any) -> tuple[Any, Any]:
        return (vy, slope) if self.slope_on_y else (slope, vy)

    def limits(self, ax: Axes, vy: tuple[float, float], slope: tuple[float, float]) -> None:
        x, y = self.xy(vy, slope)
        ax.set_xlim(*x)
        ax.set_ylim(*y)
        xl, yl = self.xy(VY_LABEL, SLOPE_LABEL)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)

    def slope_span(self, ax: Axes, lo: float, hi: float, **kw: Any) -> Any:
        return ax.axhspan(lo, hi, **kw) if self.slope_on_y else ax.axvspan(lo, hi, **kw)

    def slope_extent_pts(self, ax: Axes) -> float:
        """The axes' length along the slope axis [points] (before the final layout)."""
        fig = root_figure(ax)
        box = ax.get_position()
        size = (
            box.height * fig.get_figheight() if self.slope_on_y else box.width * fig.get_figwidth()
        )
        return float(size * 72.0)


#: The thickest bar of a computed slope [points]: a few computed slopes stay thin lines,
#: not bands that look like the slopes around them were computed.
MAX_BAR_PTS = 7.0


#: The largest square of a probability map's cell [points].
MAX_CELL_PTS = 18.0


def _bar_width_pts(slopes: Sequence[float], span: float, extent_pts: float) -> float:
    """Line width of a slope's bar [points]: 85 % of the gap to its nearest neighbour."""
    if len(slopes) < 2 or span <= 0.0:
        return MAX_BAR_PTS
    gap = float(np.min(np.diff(np.sort(slopes))))
    return float(np.clip(0.85 * gap / span * extent_pts, 1.0, MAX_BAR_PTS))


def _draw(
    boundaries: Sequence[SlopeBoundary],
    settings: Mapping[str, Any],
    *,
    path: str | Path | None,
    title: str,
    split: bool,
    ax: Axes | None,
    axes: Any,
    paper: bool,
    vy_lim: tuple[float, float] | None,
    slope_axis: SlopeAxis,
    legend: bool,
    dpi: float,
) -> Figure:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    orient = _Orient(slope_axis)
    if not boundaries:
        raise ParameterError("result", "holds no slope: nothing to draw")
    bs = sorted(boundaries, key=lambda b: b.slope_deg)
    slopes = [b.slope_deg for b in bs]
    vz = float(settings.get("vz_mps", 1.5))
    limit = float((settings.get("vehicle") or {}).get("max_slope_deg", 20.0))
    adaptive = settings.get("gear", "adaptive") == "adaptive"
    if vy_lim is not None:
        lo_v, hi_v = (float(v) for v in vy_lim)
        if not (math.isfinite(lo_v) and math.isfinite(hi_v) and lo_v < hi_v):
            raise ParameterError(
                "vy_lim", f"must be (low, high) with low < high [m/s], got {vy_lim!r}"
            )
    else:
        lo_v = min(b.vy_range_mps[0] for b in bs)
        hi_v = max(b.vy_range_mps[1] for b in bs)
    if ax is not None and axes is not None:
        raise ParameterError("ax", "give ax (one panel) or axes (the two panels), not both")
    given = ax if ax is not None else axes
    if given is not None:
        n_given = 1 if hasattr(given, "plot") else int(np.size(np.asarray(given, dtype=object)))
        split = n_given == 2
    spec = [(0.0, hi_v, "(a) $V_Y \\geq 0$"), (lo_v, 0.0, "(b) $V_Y \\leq 0$")] if split else []
    if not spec or lo_v >= 0.0 or hi_v <= 0.0:
        if given is not None and split:
            raise ParameterError(
                "axes", f"two panels need a speed range across 0, got [{lo_v:g}, {hi_v:g}] m/s"
            )
        spec = [(lo_v, hi_v, "")]
    fig, grid, created = panels(
        given, (1, len(spec)), (6.0 * len(spec), 5.2), name="ax" if ax is not None else "axes"
    )
    s_lo, s_hi = min(slopes), max(slopes)
    pad = max(0.5, 0.04 * (s_hi - s_lo))
    bottom, top = s_lo - pad, s_hi + pad
    used: set[str] = set()
    ends: set[str] = set()
    drew_trend = drew_edge = drew_paper = drew_limit = drew_boundary = False
    for axis, (v0, v1, label) in zip(grid[0], spec, strict=True):
        axis.set_facecolor(NOT_COMPUTED)
        # a margin beyond the speeds shown (not at vy = 0, where the panels meet): a marker at
        # the range's end stays whole, and the grey margin says nothing was computed there
        margin = 0.02 * (v1 - v0)
        meet = len(spec) == 2
        shown = (
            v0 if meet and v0 == 0.0 else v0 - margin,
            v1 if meet and v1 == 0.0 else v1 + margin,
        )
        orient.limits(axis, shown, (bottom, top))
        width = _bar_width_pts(slopes, top - bottom, orient.slope_extent_pts(axis))
        # every computed slope: a bar cut into the outcomes found along it
        for b in bs:
            for a, c, outcome in b.segments():
                a, c = max(a, v0), min(c, v1)
                if c <= a:
                    continue
                axis.plot(
                    *orient.xy([a, c], [b.slope_deg, b.slope_deg]),
                    color=COLOURS.get(outcome, COLOURS["error"]),
                    lw=width,
                    solid_capstyle="butt",
                    gid=GID_OUTCOME,
                )
                used.add(outcome)
        if adaptive and top > limit:
            orient.slope_span(
                axis, limit, top, color=COLOURS["beyond adaptation limit"], lw=0, zorder=0.5
            )
            drew_limit = True
        # the stable interval containing vy = 0: dots at the computed slopes, straight lines
        # between neighbouring computed slopes (a break where an end is missing, off-panel, or
        # only the searched range's end: no boundary was found there to join)
        for attr, why in (("vy_max_mps", "max_limited_by"), ("vy_min_mps", "min_limited_by")):
            vys: list[float] = []
            for b in bs:
                v = getattr(b, attr)
                vys.append(v if v is not None and v0 <= v <= v1 else math.nan)
            if all(math.isnan(v) for v in vys):
                continue
            joined = [
                math.nan if getattr(b, why) == "range" else v for v, b in zip(vys, bs, strict=True)
            ]
            if sum(not math.isnan(v) for v in joined) > 1:
                axis.plot(*orient.xy(joined, slopes), "k-", lw=1.2, gid=GID_BOUNDARY)
            drew_boundary = True
            for kind, style in (
                ("transition", {"marker": "o", "mfc": "k"}),
                (EXCLUDED, {"marker": "s", "mfc": "none"}),
                ("range", {"marker": ">" if attr == "vy_max_mps" else "<", "mfc": "none"}),
            ):
                pts = [
                    (v, b.slope_deg)
                    for v, b in zip(vys, bs, strict=True)
                    if not math.isnan(v) and getattr(b, why) == kind
                ]
                if pts:
                    axis.plot(
                        *orient.xy([p[0] for p in pts], [p[1] for p in pts]),
                        ls="none",
                        color="k",
                        ms=4.0,
                        gid=GID_BOUNDARY,
                        **style,
                    )
                    ends.add(kind)
        # exact formulas, over the computed slopes' range only
        dense = np.linspace(s_lo, s_hi, 200) if s_hi > s_lo else np.array([s_lo])
        if v1 > 0.0:
            trend = vz * np.tan(np.radians(dense))
            axis.plot(*orient.xy(trend, dense), "--", color=TREND_COLOUR, lw=1.2, gid=GID_ANALYTIC)
            drew_trend = True
        if v0 < 0.0:
            tilted = dense[dense > 0.0]
            edge = -vz / np.tan(np.radians(tilted))
            keep = edge >= v0
            if keep.any():
                axis.plot(
                    *orient.xy(edge[keep], tilted[keep]),
                    ":",
                    color=EDGE_COLOUR,
                    lw=1.0,
                    gid=GID_ANALYTIC,
                )
                drew_edge = True
        if paper:
            pts = [(v, s) for v, s, _ in paper_boundary_points() if v0 <= v <= v1]
            if pts:
                axis.plot(
                    *orient.xy([p[0] for p in pts], [p[1] for p in pts]),
                    ls="none",
                    marker="D",
                    ms=6.0,
                    mfc=PAPER_COLOUR,
                    mec="k",
                    gid=GID_PAPER,
                    zorder=5,
                )
                drew_paper = True
        if label:
            axis.set_title(label)
    handles: list[Any] = [
        Patch(facecolor=NOT_COMPUTED, edgecolor="k", lw=0.5, label="not computed (no slope there)"),
        Line2D(
            [],
            [],
            color="#9a9a9a",
            lw=5.0,
            solid_capstyle="butt",
            label="a bar per computed slope, its outcomes along vy (a change is drawn half-way "
            "between neighbouring simulated speeds)",
        ),
    ]
    handles += [
        Patch(facecolor=COLOURS.get(o, COLOURS["error"]), edgecolor="k", lw=0.5, label=text)
        for o, text in OUTCOME_TEXT.items()
        if o in used
    ]
    handles += [
        Patch(facecolor=COLOURS["error"], edgecolor="k", lw=0.5, label=f"outcome {o!r}")
        for o in sorted(used - set(OUTCOME_TEXT))
    ]
    if drew_limit:
        handles.append(
            Patch(
                facecolor=COLOURS["beyond adaptation limit"],
                edgecolor="k",
                lw=0.5,
                label=f"beyond the gear's adaptation limit, alpha > {limit:g} deg (not simulated)",
            )
        )
    if drew_boundary:
        handles.append(
            Line2D(
                [],
                [],
                color="k",
                marker="o",
                ms=4.0,
                label="ends of the stable interval containing vy = 0: dots at the computed "
                "slopes, straight lines between neighbouring computed slopes (interpolated)",
            )
        )
    if EXCLUDED in ends:
        handles.append(
            Line2D(
                [],
                [],
                color="k",
                marker="s",
                mfc="none",
                ls="none",
                label="... ended by the excluded region",
            )
        )
    if "range" in ends:
        handles.append(
            Line2D(
                [],
                [],
                color="k",
                marker=">",
                mfc="none",
                ls="none",
                label="... ended by the searched range (no transition within it)",
            )
        )
    if drew_trend:
        handles.append(
            Line2D(
                [],
                [],
                ls="--",
                color=TREND_COLOUR,
                label="up-slope trend vy = vz tan(alpha) (the paper's red dashes): at touchdown "
                "the footpads move up the slope for vy above it, down it below",
            )
        )
    if drew_edge:
        handles.append(
            Line2D(
                [],
                [],
                ls=":",
                color=EDGE_COLOUR,
                label="edge of the excluded region, vy = -vz / tan(alpha)",
            )
        )
    if drew_paper:
        handles.append(
            Line2D(
                [],
                [],
                ls="none",
                marker="D",
                mfc=PAPER_COLOUR,
                mec="k",
                label="paper: published boundary speeds (section 4.3)",
            )
        )
    if legend:
        if created:
            fig.legend(
                handles=handles, loc="outside lower center", ncol=1, fontsize="small", frameon=False
            )
        else:
            grid[0, -1].legend(handles=handles, fontsize="x-small", loc="best")
    if title:
        fig.suptitle(title)
    if path is not None:
        save(fig, path, dpi)
    return fig


def plot_boundary(
    result: BoundaryResult,
    path: str | Path | None = None,
    split: bool = True,
    *,
    ax: Axes | None = None,
    axes: Any = None,
    paper: bool = False,
    vy_lim: tuple[float, float] | None = None,
    slope_axis: SlopeAxis = "y",
    legend: bool = True,
    title: str | None = None,
    dpi: float = DPI,
) -> Figure:
    """Figure 10 from a boundary table (see the module docstring for what each line is).

    Args:
        result: The table (:func:`~uavland.sweep.boundary.stability_boundary`).
        path: Save the figure there (.png, .pdf, .svg; the suffix gives the format).
        split: Two panels (vy >= 0, vy <= 0) as in the paper, or one; ``ax``/``axes``
            decide it when given.
        ax: Draw one panel into these axes.
        axes: Draw the two panels into these two axes (or one panel into one).
        paper: Overlay the paper's published boundary speeds (section 4.3).
        vy_lim: The speeds shown, (low, high) [m/s] (default the searched range; the paper
            shows -10.5 to 2 m/s).
        slope_axis: The slope on the ``"y"`` axis (default) or on ``"x"``.
        legend: Draw the legend (below a new figure, inside the last panel of given axes).
        title: The figure's title (default: gear, descent speed, resolution; set on a new
            figure only, unless given; ``""`` for none).
        dpi: Resolution of a raster file [dots per inch].

    Returns:
        The figure (the axes' figure when axes are given).
    """
    s = result.settings
    auto = (
        f"stability boundary{_gear(s)}, descent {s.get('vz_mps', 1.5):g} m/s "
        f"(resolution {s.get('resolution_mps', 0):g} m/s)"
    )
    return _draw(
        result.boundaries,
        s,
        path=path,
        title=_title(title, auto, ax, axes),
        split=split,
        ax=ax,
        axes=axes,
        paper=paper,
        vy_lim=vy_lim,
        slope_axis=slope_axis,
        legend=legend,
        dpi=dpi,
    )


def _gear(settings: Mapping[str, Any]) -> str:
    """``", adaptive gear"`` (nothing for a map without a gear: an analytic one)."""
    gear = settings.get("gear")
    return f", {gear} gear" if gear else ""


def _title(title: str | None, auto: str, ax: Any, axes: Any) -> str:
    """The given title, or the automatic one on a new figure (none on the caller's axes)."""
    if title is not None:
        return title
    return auto if ax is None and axes is None else ""


def plot_grid(
    grid: GridResult,
    path: str | Path | None = None,
    split: bool = True,
    *,
    ax: Axes | None = None,
    axes: Any = None,
    paper: bool = False,
    vy_lim: tuple[float, float] | None = None,
    slope_axis: SlopeAxis = "y",
    legend: bool = True,
    title: str | None = None,
    dpi: float = DPI,
) -> Figure:
    """The map of a grid, drawn as Figure 10: each computed slope's cells, nothing between.

    Same arguments as :func:`plot_boundary`; each bar is cut half-way between neighbouring
    cells of different outcomes (:meth:`~uavland.sweep.results.SlopeBoundary.segments`).
    """
    s = grid.settings
    auto = f"stability map{_gear(s)}, descent {s.get('vz_mps', 1.5):g} m/s"
    return _draw(
        grid.boundaries(),
        s,
        path=path,
        title=_title(title, auto, ax, axes),
        split=split,
        ax=ax,
        axes=axes,
        paper=paper,
        vy_lim=vy_lim,
        slope_axis=slope_axis,
        legend=legend,
        dpi=dpi,
    )


def plot_probability(
    pmap: ProbabilityMap,
    path: str | Path | None = None,
    *,
    ax: Axes | None = None,
    title: str | None = None,
    dpi: float = DPI,
) -> Figure:
    """The probability of a stable landing at each computed cell (a square per cell).

    Each (slope, vy) cell of the map is one square marker coloured by P(stable); nothing is
    drawn or interpolated between cells. A cross marks a cell where no sample counts (all
    excluded at their own vz, or failed).

    Args:
        pmap: The map (:func:`~uavland.sweep.montecarlo.stability_probability`).
        path: Save the figure there (.png, .pdf, .svg).
        ax: Draw into these axes (the colour bar is added beside them).
        title: The title (default: the samples and the distributions).
        dpi: Resolution of a raster file [dots per inch].

    Returns:
        The figure.
    """
    from matplotlib.lines import Line2D

    fig, grid, created = panels(ax, (1, 1), (9.0, 5.0), name="ax")
    axis = grid[0, 0]
    axis.set_facecolor(NOT_COMPUTED)
    p = np.asarray(pmap.probability, dtype=float)
    vys = np.asarray(pmap.vys_mps, dtype=float)
    slopes = np.asarray(pmap.slopes_deg, dtype=float)
    dv = float(np.min(np.diff(vys))) if vys.size > 1 else 1.0
    ds = float(np.min(np.diff(slopes))) if slopes.size > 1 else 1.0
    axis.set_xlim(vys[0] - 0.5 * dv, vys[-1] + 0.5 * dv)
    axis.set_ylim(slopes[0] - 0.5 * ds, slopes[-1] + 0.5 * ds)
    box = axis.get_position()
    width_pts = box.width * fig.get_figwidth() * 72.0
    height_pts = box.height * fig.get_figheight() * 72.0
    cell_pts = min(
        dv / (vys[-1] - vys[0] + dv) * width_pts, ds / (slopes[-1] - slopes[0] + ds) * height_pts
    )
    # a square well inside its cell, so that it reads as one point, not as the cell's area
    size = min(0.6 * cell_pts, MAX_CELL_PTS) ** 2
    vv, ss = np.meshgrid(vys, slopes)
    known = np.isfinite(p)
    marks = axis.scatter(
        vv[known],
        ss[known],
        c=p[known],
        s=size,
        marker="s",
        cmap="viridis",
        vmin=0.0,
        vmax=1.0,
        linewidths=0,
        gid=GID_OUTCOME,
    )
    fig.colorbar(marks, ax=axis, label="P(stable landing) [-]")
    handles: list[Any] = [
        Line2D(
            [],
            [],
            ls="none",
            marker="s",
            color="#3b528b",
            label="one computed cell (slope, vy): nothing is drawn between cells",
        )
    ]
    if (~known).any():
        axis.plot(vv[~known], ss[~known], "x", color="#5a5a5a", gid=GID_OUTCOME)
        handles.append(
            Line2D(
                [],
                [],
                ls="none",
                marker="x",
                color="#5a5a5a",
                label="no sample counts (all excluded or failed)",
            )
        )
    axis.legend(handles=handles, fontsize="x-small", loc="upper right")
    axis.set_xlabel(VY_LABEL)
    axis.set_ylabel(SLOPE_LABEL)
    s = pmap.settings
    if title is None and created:
        unc = ", ".join(f"{k} ~ {v}" for k, v in s.get("uncertain", {}).items())
        title = f"{s.get('samples')} samples: {unc}"
    if title:
        axis.set_title(title, fontsize=9)
    if path is not None:
        save(fig, path, dpi)
    return fig


__all__ = [
    "COLOURS",
    "GID_ANALYTIC",
    "GID_BOUNDARY",
    "GID_OUTCOME",
    "GID_PAPER",
    "NOT_COMPUTED",
    "paper_boundary_points",
    "plot_boundary",
    "plot_grid",
    "plot_probability",
]
