"""Figure 10 of the paper from a boundary table or a grid; a probability map (matplotlib).

Two panels, as the paper's: (a) vy >= 0 with the up-slope trend line vy = vz tan(alpha) (red
dashes), (b) vy <= 0 with the excluded region (red). Colours: stable white, overturned blue,
beyond the adaptation limit yellow, excluded red, diverged / error / timeout grey. matplotlib is
imported lazily (``pip install 'uavland[viz]'``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from uavland.errors import ParameterError
from uavland.sweep.boundary import EXCLUDED, BoundaryResult, SlopeBoundary

if TYPE_CHECKING:
    from uavland.sweep.grid import GridResult, ProbabilityMap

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


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ParameterError("--plot", "needs matplotlib: pip install 'uavland[viz]'") from exc
    return plt


def _band(slopes: Sequence[float], i: int) -> tuple[float, float]:
    """The slope band a row stands for: half-way to its neighbours [deg]."""
    if len(slopes) == 1:
        return slopes[0] - 0.25, slopes[0] + 0.25
    lo = (
        slopes[i] - 0.5 * (slopes[i] - slopes[i - 1])
        if i > 0
        else slopes[i] - 0.5 * (slopes[1] - slopes[0])
    )
    hi = (
        slopes[i] + 0.5 * (slopes[i + 1] - slopes[i])
        if i < len(slopes) - 1
        else slopes[i] + 0.5 * (slopes[i] - slopes[i - 1])
    )
    return max(lo, 0.0), hi


def _draw(
    boundaries: Sequence[SlopeBoundary],
    settings: dict[str, Any],
    path: str | Path,
    title: str,
    split: bool = True,
) -> Path:
    plt = _pyplot()
    from matplotlib.patches import Patch

    slopes = [b.slope_deg for b in boundaries]
    vz = float(settings.get("vz_mps", 1.5))
    limit = float((settings.get("vehicle") or {}).get("max_slope_deg", 20.0))
    adaptive = settings.get("gear", "adaptive") == "adaptive"
    lo_v = min(b.vy_range_mps[0] for b in boundaries)
    hi_v = max(b.vy_range_mps[1] for b in boundaries)
    panels = [(0.0, hi_v, "(a) vy >= 0"), (lo_v, 0.0, "(b) vy <= 0")] if split else []
    if not panels or lo_v >= 0.0 or hi_v <= 0.0:
        panels = [(lo_v, hi_v, "")]
    fig, axes = plt.subplots(1, len(panels), figsize=(6.0 * len(panels), 5.0), squeeze=False)
    top = max(slopes) + 1.0
    if adaptive:
        top = max(top, limit + 2.0)
    used: set[str] = set()
    for ax, (v0, v1, label) in zip(axes[0], panels, strict=True):
        ax.set_facecolor(COLOURS["stable"])
        for i, b in enumerate(boundaries):
            s0, s1 = _band(slopes, i)
            for a, c, outcome in b.segments():
                a, c = max(a, v0), min(c, v1)
                if c <= a:
                    continue
                colour = COLOURS.get(outcome, COLOURS["error"])
                ax.fill_between([a, c], s0, s1, color=colour, linewidth=0)
                used.add(outcome)
        if adaptive and top > limit:
            ax.fill_between(
                [v0, v1],
                max(limit, _band(slopes, len(slopes) - 1)[1]),
                top,
                color=COLOURS["beyond adaptation limit"],
                linewidth=0,
            )
            used.add("beyond adaptation limit")
        # the boundary of the stable interval containing vy = 0
        for attr in ("vy_max_mps", "vy_min_mps"):
            pts = [
                (getattr(b, attr), b.slope_deg) for b in boundaries if getattr(b, attr) is not None
            ]
            pts = [(v, s) for v, s in pts if v0 <= v <= v1]
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], "k-", lw=1.2)
        grid = np.linspace(0.0, max(limit, max(slopes)), 200)
        trend = vz * np.tan(np.radians(grid))
        if v1 > 0.0:
            ax.plot(trend, grid, "--", color="#d62728", lw=1.2, label="vy = vz tan(alpha)")
        edge = [(-vz / math.tan(math.radians(s)), s) for s in grid if s > 0.0]
        edge = [(v, s) for v, s in edge if v0 <= v <= v1]
        if edge:
            ax.plot([e[0] for e in edge], [e[1] for e in edge], ":", color="#7f0000", lw=0.8)
        ax.set_xlim(v0, v1)
        ax.set_ylim(0.0, top)
        ax.set_xlabel("horizontal speed vy [m/s]")
        ax.set_ylabel("slope angle alpha [deg]")
        if label:
            ax.set_title(label)
    handles = [Patch(facecolor=COLOURS[o], edgecolor="k", label=o) for o in COLOURS if o in used]
    handles.append(plt.Line2D([], [], ls="--", color="#d62728", label="up-slope trend"))
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 6), frameon=False)
    fig.suptitle(title)
    fig.tight_layout(rect=(0.0, 0.08, 1.0, 0.95))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def plot_boundary(result: BoundaryResult, path: str | Path, split: bool = True) -> Path:
    """Figure 10 from a boundary table.

    Args:
        result: The table.
        path: Output file (.png, .pdf, .svg).
        split: Two panels (vy >= 0, vy <= 0) as in the paper, or one.
    """
    s = result.settings
    title = (
        f"stability boundary, {s.get('gear', '')} gear, descent {s.get('vz_mps', 1.5):g} m/s "
        f"(resolution {s.get('resolution_mps', 0):g} m/s)"
    )
    return _draw(result.boundaries, s, path, title, split)


def plot_grid(grid: GridResult, path: str | Path, split: bool = True) -> Path:
    """The map of a grid, drawn as Figure 10."""
    s = grid.settings
    title = f"stability map, {s.get('gear', '')} gear, descent {s.get('vz_mps', 1.5):g} m/s"
    return _draw(grid.boundaries(), s, path, title, split)


def plot_probability(pmap: ProbabilityMap, path: str | Path) -> Path:
    """A heat map of the probability of a stable landing."""
    plt = _pyplot()
    p = pmap.probability
    fig, ax = plt.subplots(figsize=(9.0, 5.0))
    vys = np.asarray(pmap.vys_mps)
    slopes = np.asarray(pmap.slopes_deg)

    def edges(x: np.ndarray) -> np.ndarray:
        if x.size == 1:
            return np.array([x[0] - 0.5, x[0] + 0.5])
        mid = 0.5 * (x[1:] + x[:-1])
        return np.concatenate([[x[0] - (mid[0] - x[0])], mid, [x[-1] + (x[-1] - mid[-1])]])

    mesh = ax.pcolormesh(
        edges(vys),
        edges(slopes),
        np.ma.masked_invalid(p),
        cmap="viridis",
        vmin=0.0,
        vmax=1.0,
        shading="flat",
    )
    fig.colorbar(mesh, ax=ax, label="P(stable landing)")
    ax.set_xlabel("horizontal speed vy [m/s]")
    ax.set_ylabel("slope angle alpha [deg]")
    s = pmap.settings
    unc = ", ".join(f"{k} ~ {v}" for k, v in s.get("uncertain", {}).items())
    ax.set_title(f"{s.get('samples')} samples: {unc}", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


__all__ = ["COLOURS", "plot_boundary", "plot_grid", "plot_probability"]
