"""Figures of recorded landings and the paper's Figures 7, 9 and 10 (matplotlib).

Every function returns the :class:`matplotlib.figure.Figure`. It draws into the axes it is
given (``axes=``: the panels, e.g. the array ``plt.subplots(2, 2)`` returns) or into a new
figure made with matplotlib's object-oriented API, and it saves the figure when given a path
(.png, .pdf, .svg, ...: the suffix gives the format; .pdf and .svg are vector graphics;
``dpi`` is the resolution of a raster file). No function selects or changes matplotlib's
backend, so a Jupyter notebook keeps its inline backend and, once that backend is on
(``%matplotlib inline``, or any pyplot import), shows a returned figure as the cell's value
(measured: without it the cell shows ``<Figure size ...>`` text). A figure made here is not
managed by pyplot: ``plt.show()`` does not show it; ``fig.savefig`` or the notebook does.
matplotlib is imported when first used (``pip install 'uavland[viz]'``).

The paper's figures, panel for panel (its published values, from :mod:`uavland.paper`, are
overlaid where it gives them, each with a legend entry starting "paper"):

* :func:`figure7`: the drop tests of section 3.2 on the 0.05 m step and the 10 deg slope,
  (a) roll angle, (b) vertical velocity, (c) the normal force on leg 1's footpad, (d) leg 1's
  cushion stroke (the panel order of the paper's caption; its text swaps (a) and (b)).
* :func:`figure9`: the landing cases of section 4.2, adaptive and conventional gear,
  (a) roll angle, (b) stability distance.
* :func:`figure10`: the stability boundary of section 4.3, (a) vy >= 0, (b) vy <= 0
  (:func:`uavland.sweep.plot.plot_boundary`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from uavland._figures import DPI, panels, save
from uavland.errors import ParameterError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from uavland.scenarios import LandingResult
    from uavland.stability import StabilityHistory
    from uavland.sweep.grid import GridResult
    from uavland.sweep.plot import SlopeAxis
    from uavland.sweep.results import BoundaryResult
    from uavland.trajectory import Trajectory

#: Legs to draw: a leg number (1 to 4 on the paper's vehicle), several, or ``"all"``.
Legs = int | Sequence[int] | Literal["all"]

#: Artist ids (``Artist.get_gid()``): a landing's own curves, the paper's published values.
GID_RESULT = "uavland-result"
GID_PAPER = "uavland-paper"
#: Line style of the n-th leg drawn (the colour tells the landing apart).
LEG_STYLES = ("-", "--", "-.", ":")
#: Colour of the paper's reference lines that belong to no landing.
PAPER_GREY = "#555555"

TIME_LABEL = "time [s]"
ROLL_LABEL = r"roll angle $\varphi$ [deg]"
VERTICAL_LABEL = "vertical velocity $V_Z$ [m/s] (positive down)"
FORCE_LABEL = "footpad normal force [N]"
STROKE_LABEL = "cushion stroke [mm]"
DISTANCE_LABEL = "stability distance $d_{min}$ [m]"


# ---------------------------------------------------------------------------------- helpers
def _unpack(
    result: LandingResult | Trajectory,
) -> tuple[Trajectory, StabilityHistory | None, dict[str, Any]]:
    """(trajectory, stability history or None, settings) of a landing or a trajectory."""
    from uavland.trajectory import Trajectory

    if isinstance(result, Trajectory):
        meta = result.meta
        return result, None, {"gear": meta.get("gear", ""), "terrain": meta.get("terrain", "")}
    if not hasattr(result, "trajectory"):
        raise ParameterError(
            "result", f"must be a LandingResult or a Trajectory, got {type(result).__name__}"
        )
    return result.trajectory, result.stability, dict(result.settings)


def _stability(tr: Trajectory, history: StabilityHistory | None) -> StabilityHistory:
    if history is not None:
        return history
    from uavland.stability import stability_history

    return stability_history(tr.time, tr.footpad_positions, tr.com)


def leg_numbers(legs: Legs, n_legs: int, name: str = "legs") -> list[int]:
    """Leg numbers (1-based) from a leg, a sequence of legs or ``"all"``.

    Raises:
        ParameterError: A leg outside 1 to ``n_legs``, a repeated leg, or none.
    """
    if isinstance(legs, str):
        if legs != "all":
            raise ParameterError(
                name, f"must be a leg number, a list of them or 'all', got {legs!r}"
            )
        return list(range(1, n_legs + 1))
    chosen = [legs] if isinstance(legs, (int, np.integer)) else list(legs)
    if not chosen or len(set(chosen)) != len(chosen):
        raise ParameterError(name, f"must name distinct legs, got {legs!r}")
    for leg in chosen:
        if (
            isinstance(leg, bool)
            or not isinstance(leg, (int, np.integer))
            or not 1 <= leg <= n_legs
        ):
            raise ParameterError(name, f"legs are numbered 1 to {n_legs}, got {leg!r}")
    return [int(leg) for leg in chosen]


def _next_colour(ax: Axes) -> str:
    """The colour of the next landing drawn into ``ax``: C0, C1, ... in drawing order."""
    drawn = sum(1 for line in ax.get_lines() if line.get_gid() == GID_RESULT)
    return f"C{drawn % 10}"


def _legend(axes: Sequence[Axes]) -> None:
    """A legend in every panel that has labelled artists."""
    for ax in axes:
        handles, labels = ax.get_legend_handles_labels()
        if labels:
            ax.legend(fontsize="x-small")


def _figure_legend(fig: Figure, axes: Sequence[Axes], ncol: int = 2) -> None:
    """One legend below the figure with every label of its panels, once each."""
    seen: dict[str, Any] = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(label, handle)
    if seen:
        fig.legend(
            list(seen.values()),
            list(seen),
            loc="outside lower center",
            ncol=ncol,
            fontsize="small",
            frameon=False,
        )


def _finish(
    fig: Figure,
    grid: Any,
    legend: bool,
    title: str | None,
    path: str | Path | None,
    dpi: float,
) -> Figure:
    """What every landing figure ends with: its legend, its title, its file."""
    if legend:
        _legend(grid.ravel())
    if title:
        fig.suptitle(title)
    if path is not None:
        save(fig, path, dpi)
    return fig


def _describe(settings: Mapping[str, Any]) -> str:
    return (
        f"{settings.get('gear', '')} gear on {settings.get('terrain', '')}: descent "
        f"{settings.get('vz_mps')} m/s, horizontal {settings.get('vy_mps')} m/s"
    )


# ---------------------------------------------------------------------------------- a drop
def plot_drop(
    result: LandingResult | Trajectory,
    path: str | Path | None = None,
    leg: int | None = None,
    *,
    legs: Legs = 1,
    axes: Any = None,
    label: str | None = None,
    color: str | None = None,
    peaks: bool = True,
    legend: bool = True,
    title: str | None = None,
    dpi: float = DPI,
) -> Figure:
    """Figure 7's four panels of one landing: roll, vertical velocity, normal force, stroke.

    (a) the paper's roll angle [deg]; (b) the paper's vertical velocity [m/s], positive down;
    (c) the normal force on the chosen legs' footpads [N], with each one's supremum over the
    run (an ``x``: the engine keeps it at every sub-step, and the logged samples can miss a
    touchdown jump shorter than their period); (d) the chosen legs' cushion strokes [mm] (the
    stability distance [m] on a vehicle without absorbers). Call it again with the same
    ``axes`` to overlay landings: the colour tells the landings apart, the line style the legs.

    Args:
        result: A landing (:func:`uavland.scenarios.drop_test`) or its trajectory.
        path: Save the figure there (.png, .pdf, .svg; the suffix gives the format).
        leg: One leg (kept for compatibility: ``plot_drop(result, path, 2)``); or use ``legs``.
        legs: The legs drawn in (c) and (d): a number, several, or ``"all"`` (default leg 1,
            the paper's).
        axes: Four axes to draw into, (a) to (d) (a 2 x 2 array or a list); default a new
            figure.
        label: The landing's name in the legends (default none).
        color: Its colour (default the next of C0, C1, ... in these axes).
        peaks: Mark each leg's supremum of the normal force in (c).
        legend: Draw a legend in the panels that have labelled lines.
        title: The figure's title (default, on a new figure only: gear, terrain, speeds;
            ``""`` for none).
        dpi: Resolution of a raster file [dots per inch].

    Returns:
        The figure (the axes' figure when axes are given).

    Raises:
        ParameterError: A leg that the vehicle does not have, ``leg`` and ``legs`` both
            given, or axes that are not four.
    """
    tr, history, settings = _unpack(result)
    n_legs = int(tr.normal_force.shape[1])
    if leg is not None:
        if legs != 1:
            raise ParameterError("leg", "give leg or legs, not both")
        chosen = leg_numbers(leg, n_legs, "leg")
    else:
        chosen = leg_numbers(legs, n_legs)
    fig, grid, created = panels(axes, (2, 2), (10.0, 7.5), sharex=True)
    a_roll, a_vz, a_force, a_stroke = grid.ravel()
    colour = color or _next_colour(a_roll)
    t = tr.time
    several = len(chosen) > 1

    def leg_label(n: int) -> str | None:
        if not several:
            return label
        return f"{label}, leg {n}" if label else f"leg {n}"

    a_roll.plot(t, tr.roll_deg, color=colour, label=label, gid=GID_RESULT)
    a_vz.plot(t, tr.vertical_velocity, color=colour, label=label, gid=GID_RESULT)
    has_peaks = "contact_peaks" in tr._a
    for k, n in enumerate(chosen):
        ls = LEG_STYLES[k % len(LEG_STYLES)]
        a_force.plot(
            t, tr.normal_force[:, n - 1], color=colour, ls=ls, label=leg_label(n), gid=GID_RESULT
        )
        if peaks and has_peaks:
            a_force.plot(
                [tr.peak_normal_force_time[n - 1]],
                [tr.peak_normal_force[n - 1]],
                ls="none",
                marker="x",
                color=colour,
                # one legend entry for the markers of every leg
                label="peak normal force (supremum over the run)" if k == 0 else None,
            )
    strokes = tr.stroke.shape[1] >= max(chosen)
    if strokes:
        for k, n in enumerate(chosen):
            ls = LEG_STYLES[k % len(LEG_STYLES)]
            a_stroke.plot(
                t,
                1e3 * tr.stroke[:, n - 1],
                color=colour,
                ls=ls,
                label=leg_label(n),
                gid=GID_RESULT,
            )
    else:
        a_stroke.plot(t, _stability(tr, history).d_min, color=colour, label=label, gid=GID_RESULT)
    if not several:
        which = f"leg {chosen[0]}"
    elif list(chosen) == list(range(1, tr.normal_force.shape[1] + 1)):
        which = "every leg"
    else:
        which = "legs " + ", ".join(map(str, chosen))
    a_roll.set_title("(a) roll angle")
    a_roll.set_ylabel(ROLL_LABEL)
    a_vz.set_title("(b) vertical velocity")
    a_vz.set_ylabel(VERTICAL_LABEL)
    a_force.set_title(f"(c) normal force on the footpad, {which}")
    a_force.set_ylabel(FORCE_LABEL)
    if strokes:
        a_stroke.set_title(f"(d) cushion stroke, {which}")
        a_stroke.set_ylabel(STROKE_LABEL)
    else:
        a_stroke.set_title("(d) stability distance (no shock absorbers)")
        a_stroke.set_ylabel(DISTANCE_LABEL)
    for ax in grid.ravel():
        # a panel above another that shares its time axis has no tick labels: no label either
        if any(ax is b for b in grid[1]) or len(ax.get_shared_x_axes().get_siblings(ax)) == 1:
            ax.set_xlabel(TIME_LABEL)
    for ax in grid.ravel():
        ax.grid(True, alpha=0.3)
    return _finish(
        fig,
        grid,
        legend,
        title if title is not None or not created else _describe(settings),
        path,
        dpi,
    )


def plot_landing(
    result: LandingResult | Trajectory,
    path: str | Path | None = None,
    *,
    axes: Any = None,
    label: str | None = None,
    color: str | None = None,
    linestyle: str = "-",
    legend: bool = True,
    title: str | None = None,
    dpi: float = DPI,
) -> Figure:
    """Figure 9's two panels of one landing: (a) roll angle, (b) stability distance.

    The stability distance is the paper's eq. 5 (:mod:`uavland.stability`); the vehicle has
    overturned once it is below zero (a dashed line at zero; an ``x`` where it first is).

    Args:
        result: A landing (:func:`uavland.scenarios.landing_case`) or its trajectory.
        path: Save the figure there (.png, .pdf, .svg).
        axes: Two axes to draw into; default a new figure.
        label: The landing's name in the legends.
        color: Its colour (default the next of C0, C1, ... in these axes).
        linestyle: Its line style.
        legend: Draw a legend in each panel.
        title: The figure's title (default, on a new figure only: gear, terrain, speeds).
        dpi: Resolution of a raster file [dots per inch].

    Returns:
        The figure.
    """
    tr, history, settings = _unpack(result)
    stab = _stability(tr, history)
    fig, grid, created = panels(axes, (1, 2), (11.0, 4.5), sharex=True)
    a_roll, a_dist = grid.ravel()
    colour = color or _next_colour(a_roll)
    a_roll.plot(tr.time, tr.roll_deg, color=colour, ls=linestyle, label=label, gid=GID_RESULT)
    a_dist.plot(stab.time, stab.d_min, color=colour, ls=linestyle, label=label, gid=GID_RESULT)
    if not any(line.get_gid() == "uavland-zero" for line in a_dist.get_lines()):
        a_dist.axhline(
            0.0,
            color="k",
            lw=0.8,
            ls="--",
            label="stability distance 0: overturn",
            gid="uavland-zero",
        )
    if stab.overturn_time is not None:
        a_dist.plot(
            [stab.overturn_time],
            [0.0],
            ls="none",
            marker="x",
            ms=8.0,
            color=colour,
            label="first time below 0 (overturned)",
        )
    a_roll.set_title("(a) roll angle")
    a_roll.set_ylabel(ROLL_LABEL)
    a_dist.set_title("(b) stability distance")
    a_dist.set_ylabel(DISTANCE_LABEL)
    for ax in grid.ravel():
        ax.set_xlabel(TIME_LABEL)
        ax.grid(True, alpha=0.3)
    return _finish(
        fig,
        grid,
        legend,
        title if title is not None or not created else _describe(settings),
        path,
        dpi,
    )


# ----------------------------------------------------------------------- the paper's figures
#: Figure 7's terrains: (name, label); the paper's drop tests of section 3.2.
FIGURE7_TERRAINS = (("step_0_05m", "0.05 m step"), ("slope_10deg", "10 deg slope"))


def figure7(
    step: LandingResult | None = None,
    slope: LandingResult | None = None,
    *,
    path: str | Path | None = None,
    legs: Legs = 1,
    duration: float = 1.0,
    paper: bool = True,
    zoom: bool = True,
    axes: Any = None,
    dpi: float = DPI,
) -> Figure:
    """The paper's Figure 7: the drop tests on the 0.05 m step and on the 10 deg slope.

    Panels as the paper's caption: (a) roll angle, (b) vertical velocity, (c) normal force on
    leg 1's footpad, (d) leg 1's cushion stroke; one colour per terrain (C0 the step, C1 the
    slope). Overlaid with ``paper=True`` (:mod:`uavland.paper`, section 3.2): the touchdown
    after about 0.15 s (a dotted line in every panel); in (b) the touchdown speed 1.5 m/s
    (a triangle) and the rebound's negative extreme at about 0.17 s (a dash-dot line); in (c)
    the leg-1 peak band of about 2400-2600 N at about 0.15 s (a grey bar) and the leg-1 peaks
    of both of the paper's tools on both terrains (circles: MATLAB/Simulink 2644 N and 2427 N;
    squares: Simcenter3D 2471 N and 2399 N). The paper gives no absolute roll or stroke (only
    the differences between its two tools), so (a) and (d) carry no published value.

    Args:
        step: The drop on the 0.05 m step (default: :func:`~uavland.scenarios.drop_test` of the
            paper's vehicle at 1.5 m/s, about a second to run).
        slope: The drop on the 10 deg slope (default: computed likewise).
        path: Save the figure there (.png, .pdf, .svg).
        legs: The legs drawn in (c) and (d) (default leg 1, the paper's; ``"all"``).
        duration: Simulated time of a drop that is computed here [s].
        paper: Overlay the paper's published values.
        zoom: Add an inset to (c) around the touchdown (0.145 to 0.175 s), where the peaks
            are: the force's touchdown jump lasts a fraction of a millisecond.
        axes: Four axes to draw into; default a new figure.
        dpi: Resolution of a raster file [dots per inch].

    Returns:
        The figure.
    """
    from uavland.paper import target
    from uavland.scenarios import drop_test
    from uavland.terrain import Slope, Step

    vz = float(target("drop_test.vertical_speed_mps"))
    if step is None:
        step = drop_test(None, Step(step_height=0.05), vz=vz, duration=duration)
    if slope is None:
        slope = drop_test(None, Slope(angle_deg=10.0), vz=vz, duration=duration)
    fig, grid, created = panels(axes, (2, 2), (11.0, 8.5), sharex=True)
    colours = {}
    for (name, text), result, colour in zip(
        FIGURE7_TERRAINS, (step, slope), ("C0", "C1"), strict=True
    ):
        plot_drop(
            result, legs=legs, axes=grid, label=f"uavland, {text}", color=colour, legend=False
        )
        colours[name] = colour
    if paper:
        _paper_figure7(grid, colours)
    if zoom:
        _zoom(grid[1, 0], ZOOM_S)
    if created:
        _figure_legend(fig, list(grid.ravel()), ncol=3)
        fig.suptitle(f"Figure 7: drop tests at {vz:g} m/s (the paper's vehicle, adaptive gear)")
    else:
        _legend(grid.ravel())
    if path is not None:
        save(fig, path, dpi)
    return fig


#: The time window of Figure 7's inset around the touchdown [s].
ZOOM_S = (0.145, 0.175)


def _zoom(ax: Axes, window: tuple[float, float]) -> Axes:
    """An inset of ``ax`` over a time window, with a copy of its data lines."""
    inset = ax.inset_axes((0.42, 0.38, 0.55, 0.58))
    top = 0.0
    for line in ax.get_lines():
        if line.get_transform() != ax.transData:  # axvline, axhline: redrawn below
            continue
        x = np.asarray(line.get_xdata(), dtype=float)
        y = np.asarray(line.get_ydata(), dtype=float)
        inside = (x >= window[0]) & (x <= window[1])
        if inside.any():
            top = max(top, float(np.nanmax(y[inside])))
        inset.plot(
            x,
            y,
            color=line.get_color(),
            ls=line.get_linestyle(),
            lw=line.get_linewidth(),
            marker=line.get_marker(),
            ms=line.get_markersize(),
            mfc=line.get_markerfacecolor(),
            mec=line.get_markeredgecolor(),
            alpha=line.get_alpha(),
            solid_capstyle=line.get_solid_capstyle(),
            gid=line.get_gid(),
        )
    for line in ax.get_lines():
        if line.get_transform() != ax.transData and line.get_gid() == GID_PAPER:
            inset.axvline(
                float(np.asarray(line.get_xdata())[0]), color=line.get_color(), ls=":", lw=1.0
            )
    inset.set_xlim(*window)
    inset.set_ylim(0.0, 1.08 * top if top > 0.0 else 1.0)
    inset.tick_params(labelsize="x-small")
    inset.grid(True, alpha=0.3)
    ax.indicate_inset_zoom(inset, edgecolor="0.4")
    return inset


def _paper_figure7(grid: Any, colours: Mapping[str, str]) -> None:
    from uavland.paper import target

    d = target("drop_test")
    t_td = float(d["touchdown_time_s"])
    a_roll, a_vz, a_force, _ = grid.ravel()
    for k, ax in enumerate(grid.ravel()):
        ax.axvline(
            t_td,
            color=PAPER_GREY,
            ls=":",
            lw=1.0,
            gid=GID_PAPER,
            label=f"paper: touchdown after about {t_td:g} s" if k == 0 else None,
        )
    a_vz.plot(
        [t_td],
        [float(d["vertical_speed_mps"])],
        ls="none",
        marker="v",
        ms=8.0,
        mfc="none",
        mec="k",
        gid=GID_PAPER,
        label=f"paper: touchdown speed {float(d['vertical_speed_mps']):g} m/s",
    )
    t_ext = float(d["vertical_velocity_extreme_time_s"])
    a_vz.axvline(
        t_ext,
        color=PAPER_GREY,
        ls="-.",
        lw=1.0,
        gid=GID_PAPER,
        label=f"paper: rebound's negative extreme at about {t_ext:g} s",
    )
    lo, hi = (float(x) for x in d["leg1_peak_force_band_n"])
    a_force.plot(
        [t_td, t_td],
        [lo, hi],
        color=PAPER_GREY,
        lw=7.0,
        alpha=0.35,
        solid_capstyle="butt",
        gid=GID_PAPER,
        label=f"paper: leg-1 peak of about {lo:g}-{hi:g} N at about {t_td:g} s",
    )
    for name, text in FIGURE7_TERRAINS:
        for tool, marker, shown in (
            ("simulink", "o", "MATLAB/Simulink"),
            ("simcenter", "s", "Simcenter3D"),
        ):
            value = float(d[name][f"leg1_peak_normal_force_{tool}_n"])
            a_force.plot(
                [t_td],
                [value],
                ls="none",
                marker=marker,
                ms=6.0,
                mfc=colours[name],
                mec="k",
                gid=GID_PAPER,
                label=f"paper, {text}: leg-1 peak {value:g} N ({shown})",
            )


def _case_label(slope_deg: float, vy: float) -> str:
    ground = "flat ground" if slope_deg == 0.0 else f"{slope_deg:g} deg slope"
    return f"{ground}, vy = {vy:+g} m/s"


#: Figure 9's gears and their line styles.
FIGURE9_GEARS = (("adaptive", "-"), ("conventional", "--"))


def figure9(
    results: Mapping[tuple[str, str], LandingResult] | None = None,
    *,
    path: str | Path | None = None,
    duration: float = 2.5,
    paper: bool = True,
    axes: Any = None,
    dpi: float = DPI,
) -> Figure:
    """The paper's Figure 9: its two landing cases with the adaptive and the conventional gear.

    Panels as the paper's: (a) roll angle, (b) stability distance, for the landing on flat
    ground at vy = 1.5 m/s and on the 10 deg slope at vy = -0.2 m/s, both at 1.5 m/s descent
    from touchdown (:data:`uavland.scenarios.PAPER_LANDING_CASES`); one colour per case (C0,
    C1), solid lines for the adaptive gear, dashed for the conventional one. Overlaid with
    ``paper=True`` (:mod:`uavland.paper`, section 4.2): in (a) when the paper's adaptive gear's
    roll settles (0.7 s and 0.2 s, dotted lines in the case's colour) and the roll
    ``|phi| = atan(L / H)`` beyond which the conventional gear's weight drives the overturn
    (grey dash-dot lines at +-36.9 deg, from the paper's L and H); in (b) when the paper's
    conventional gear overturns (stability distance 0 at 1.8 s and 0.4 s, triangles).

    Args:
        results: Landings by (case, gear), the cases named as in ``PAPER_LANDING_CASES``
            (``"flat_vy_1_5"``, ``"slope10_vy_minus_0_2"``), the gears ``"adaptive"`` and
            ``"conventional"``; those missing are computed
            (:func:`~uavland.scenarios.landing_case`, well under a second each).
        path: Save the figure there (.png, .pdf, .svg).
        duration: Simulated time of a landing that is computed here [s].
        paper: Overlay the paper's published values.
        axes: Two axes to draw into; default a new figure.
        dpi: Resolution of a raster file [dots per inch].

    Returns:
        The figure.

    Raises:
        ParameterError: A key of ``results`` that is not a (case, gear) of the figure.
    """
    from uavland.scenarios import PAPER_LANDING_CASES, landing_case

    given = dict(results or {})
    gears = [g for g, _ in FIGURE9_GEARS]
    for key in given:
        if not (
            isinstance(key, tuple)
            and len(key) == 2
            and key[0] in PAPER_LANDING_CASES
            and key[1] in gears
        ):
            raise ParameterError(
                "results",
                f"keys are (case, gear) with case in {sorted(PAPER_LANDING_CASES)} and gear in "
                f"{gears}, got {key!r}",
            )
    fig, grid, created = panels(axes, (1, 2), (12.0, 5.0), sharex=True)
    colours = {}
    for k, (case, (slope_deg, vy)) in enumerate(PAPER_LANDING_CASES.items()):
        colours[case] = f"C{k}"
        for gear, ls in FIGURE9_GEARS:
            result = given.get((case, gear))
            if result is None:
                result = landing_case(slope_deg, vy, gear, duration=duration)  # type: ignore[arg-type]
            plot_landing(
                result,
                axes=grid,
                label=f"uavland, {gear} gear, {_case_label(slope_deg, vy)}",
                color=colours[case],
                linestyle=ls,
                legend=False,
            )
    if paper:
        _paper_figure9(grid, colours)
    if created:
        _figure_legend(fig, list(grid.ravel()), ncol=2)
        fig.suptitle("Figure 9: landing cases at 1.5 m/s descent, adaptive and conventional gear")
    else:
        _legend(grid.ravel())
    if path is not None:
        save(fig, path, dpi)
    return fig


def _paper_figure9(grid: Any, colours: Mapping[str, str]) -> None:
    from uavland.paper import target

    a_roll, a_dist = grid.ravel()
    cases = target("landing_cases")
    vehicle = target("vehicle")
    tip_deg = math.degrees(math.atan(float(vehicle["L_m"]) / float(vehicle["H_m"])))
    for sign in (1.0, -1.0):
        a_roll.axhline(
            sign * tip_deg,
            color=PAPER_GREY,
            ls="-.",
            lw=1.0,
            gid=GID_PAPER,
            label=(
                f"paper: |roll| = atan(L / H) = {tip_deg:.1f} deg (the conventional gear's "
                "weight drives the overturn beyond it)"
            )
            if sign > 0
            else None,
        )
    for case, colour in colours.items():
        c = cases[case]
        text = _case_label(float(c["slope_deg"]), float(c["vy_mps"]))
        settle = float(c["adaptive_roll_settles_after_s"])
        a_roll.axvline(
            settle,
            color=colour,
            ls=":",
            lw=1.2,
            gid=GID_PAPER,
            label=f"paper, {text}: adaptive roll settles after {settle:g} s",
        )
        over = float(c["conventional_overturn_time_s"])
        a_dist.plot(
            [over],
            [0.0],
            ls="none",
            marker="v",
            ms=9.0,
            mfc=colour,
            mec="k",
            gid=GID_PAPER,
            label=f"paper, {text}: conventional gear overturns at {over:g} s",
        )


def figure10(
    result: BoundaryResult | GridResult,
    *,
    path: str | Path | None = None,
    paper: bool = True,
    vy_lim: tuple[float, float] | None = None,
    slope_axis: SlopeAxis = "y",
    axes: Any = None,
    dpi: float = DPI,
) -> Figure:
    """The paper's Figure 10: the stability boundary, (a) vy >= 0 and (b) vy <= 0.

    A boundary search takes minutes, so the result is required
    (:func:`~uavland.sweep.boundary.stability_boundary` over ``PAPER_SLOPES_DEG``, 0 to 20 deg
    by 0.5 deg, is the paper's; or a grid, :func:`~uavland.sweep.grid.stability_grid`). The
    panels are :func:`uavland.sweep.plot.plot_boundary`'s (white stable, blue overturned,
    yellow beyond the adaptation limit, red excluded, the up-slope trend's red dashes; the
    module docstring of :mod:`uavland.sweep.plot` says what each line is); ``paper=True``
    overlays the paper's published boundary speeds of section 4.3 (diamonds: +-1.728 m/s at
    0 deg, 1.694 and -4.121 m/s at 20 deg, 1.492 m/s at 10 deg, -10.037 m/s at 8.5 deg).

    Args:
        result: A boundary table or a grid.
        path: Save the figure there (.png, .pdf, .svg).
        paper: Overlay the paper's published boundary speeds.
        vy_lim: The speeds shown (low, high) [m/s] (default the searched range; the paper
            shows -10.5 to 2 m/s).
        slope_axis: The slope on the ``"y"`` axis (default) or on ``"x"``.
        axes: Two axes to draw into (one for a single panel); default a new figure.
        dpi: Resolution of a raster file [dots per inch].

    Returns:
        The figure.
    """
    from uavland.sweep.grid import GridResult
    from uavland.sweep.plot import plot_boundary, plot_grid
    from uavland.sweep.results import BoundaryResult

    kwargs: dict[str, Any] = {
        "path": path,
        "paper": paper,
        "vy_lim": vy_lim,
        "slope_axis": slope_axis,
        "axes": axes,
        "dpi": dpi,
    }
    s = getattr(result, "settings", {})
    gear = f", {s['gear']} gear" if s.get("gear") else ""
    title = (
        f"Figure 10: stability boundary{gear}, descent {s.get('vz_mps', 1.5):g} m/s"
        if axes is None
        else None
    )
    if isinstance(result, BoundaryResult):
        return plot_boundary(result, title=title, **kwargs)
    if isinstance(result, GridResult):
        return plot_grid(result, title=title, **kwargs)
    raise ParameterError(
        "result",
        f"must be a BoundaryResult or a GridResult (stability_boundary, stability_grid), got "
        f"{type(result).__name__}",
    )


__all__ = [
    "GID_PAPER",
    "GID_RESULT",
    "figure7",
    "figure9",
    "figure10",
    "leg_numbers",
    "plot_drop",
    "plot_landing",
]
