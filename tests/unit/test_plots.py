"""Unit tests of the plotting API (uavland.viz.plots, uavland.sweep.plot).

Every plot call returns its Figure, draws into the axes it is given, never changes
matplotlib's backend, labels its axes with units, writes vector graphics for .pdf/.svg, and
the boundary plot draws only at the slopes that were computed.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
from matplotlib.figure import Figure  # noqa: E402

import uavland as ul  # noqa: E402
from uavland.errors import ParameterError  # noqa: E402
from uavland.paper import target  # noqa: E402
from uavland.sweep import plot as sweep_plot  # noqa: E402
from uavland.sweep.boundary import BoundaryResult, stability_boundary  # noqa: E402
from uavland.sweep.grid import stability_grid  # noqa: E402
from uavland.sweep.montecarlo import ProbabilityMap  # noqa: E402
from uavland.sweep.options import SweepOptions  # noqa: E402
from uavland.viz import figure7, figure9, figure10, plot_drop, plot_landing  # noqa: E402
from uavland.viz.plots import GID_PAPER, GID_RESULT  # noqa: E402

SYNTHETIC = {
    "function": "uavland.sweep.synthetic:paper_like",
    "options": SweepOptions(executor="inline", progress=False),
}
#: The slopes of the issue's two-slope plot [deg]: nothing was computed between them.
TWO_SLOPES = (10.0, 20.0)
#: Published values are transcribed to 4 significant digits; the plots carry them as floats.
VALUE_TOL = 1e-12


@pytest.fixture(scope="module")
def drop() -> ul.LandingResult:
    return ul.drop_test(None, ul.Step(step_height=0.05), vz=1.5, duration=0.3)


@pytest.fixture(scope="module")
def slope_drop() -> ul.LandingResult:
    return ul.drop_test(None, ul.Slope(angle_deg=10.0), vz=1.5, duration=0.3)


@pytest.fixture(scope="module")
def table() -> BoundaryResult:
    return stability_boundary(slopes_deg=[0.0, 5.0, 12.0, 20.0], **SYNTHETIC)


@pytest.fixture(scope="module")
def two_slopes() -> BoundaryResult:
    return stability_boundary(slopes_deg=list(TWO_SLOPES), **SYNTHETIC)


@pytest.fixture(scope="module")
def pmap() -> ProbabilityMap:
    # a map built by hand: two slopes, three speeds, one cell with no sample that counts
    n_valid = np.array([[4, 4, 4], [4, 4, 0]])
    return ProbabilityMap(
        slopes_deg=(0.0, 10.0),
        vys_mps=(1.0, 2.0, 3.0),
        samples=({"mu_s": 0.8},) * 4,
        n_stable=np.array([[4, 3, 1], [4, 2, 0]]),
        n_valid=n_valid,
        n_excluded=np.zeros_like(n_valid),
        n_failed=4 - n_valid,
        settings={"samples": 4, "uncertain": {"mu_s": "uniform:0.7:0.9"}},
    )


def _every_plot(drop: Any, table: BoundaryResult, pmap: ProbabilityMap, tmp: Path) -> list[Any]:
    grid = stability_grid(slopes_deg=[0.0, 10.0], vys_mps=[-12.0, -1.0, 1.0, 2.0], **SYNTHETIC)
    return [
        plot_drop(drop, tmp / "drop.png"),
        plot_drop(drop, legs="all"),
        plot_landing(drop),
        sweep_plot.plot_boundary(table, tmp / "b.png"),
        sweep_plot.plot_grid(grid),
        sweep_plot.plot_probability(pmap, tmp / "p.png"),
        table.plot(),
        figure10(table),
    ]


def _inline_backend() -> str:
    pytest.importorskip("matplotlib_inline")
    return "module://matplotlib_inline.backend_inline"


@pytest.mark.parametrize("backend", ["svg", "inline"])
def test_plot_calls_never_change_the_backend(
    backend: str, drop: Any, table: BoundaryResult, pmap: ProbabilityMap, tmp_path: Path
) -> None:
    before = matplotlib.get_backend()
    chosen = _inline_backend() if backend == "inline" else backend
    try:
        matplotlib.use(chosen)
        selected = matplotlib.get_backend()
        figures = _every_plot(drop, table, pmap, tmp_path)
        assert matplotlib.get_backend() == selected
        assert matplotlib.rcParams["backend"] == selected
    finally:
        matplotlib.use(before)
    assert all(isinstance(f, Figure) for f in figures)


def test_a_plot_without_matplotlib_says_what_to_install(
    drop: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with pytest.raises(ParameterError, match=r"uavland\[viz\]"):
        plot_drop(drop)


def test_ax_draws_into_the_given_axes_and_returns_their_figure(
    drop: Any, table: BoundaryResult, pmap: ProbabilityMap
) -> None:
    fig = Figure()
    axes = fig.subplots(2, 2)
    assert plot_drop(drop, axes=axes) is fig
    assert all(len(ax.get_lines()) > 0 for ax in axes.ravel())
    # a second landing overlaid: its own colour, the next of the cycle
    plot_drop(drop, axes=axes, label="again")
    colours = [ln.get_color() for ln in axes[0, 0].get_lines() if ln.get_gid() == GID_RESULT]
    assert colours == ["C0", "C1"]
    assert not fig.get_suptitle()  # the caller's figure keeps its title
    fig2 = Figure()
    ax = fig2.subplots()
    assert sweep_plot.plot_boundary(table, ax=ax) is fig2
    assert [a for a in fig2.axes if a.get_lines()] == [ax]
    pair = Figure().subplots(1, 2)
    assert sweep_plot.plot_boundary(table, axes=pair) is pair[0].figure
    assert all(a.get_lines() for a in pair)
    fig3 = Figure()
    sub = fig3.subfigures(1, 2)[1]
    assert sweep_plot.plot_probability(pmap, ax=sub.subplots()) is fig3  # the top figure
    two = Figure().subplots(1, 2)
    assert plot_landing(drop, axes=two) is two[0].figure


def test_axes_of_the_wrong_number_are_refused(drop: Any, table: BoundaryResult) -> None:
    with pytest.raises(ParameterError) as info:
        plot_drop(drop, axes=Figure().subplots(1, 2))
    assert info.value.field == "axes"
    with pytest.raises(ParameterError):
        sweep_plot.plot_boundary(table, axes=Figure().subplots(1, 3))
    with pytest.raises(ParameterError):
        sweep_plot.plot_boundary(table, ax=Figure().subplots(), axes=Figure().subplots(1, 2))


def test_every_axis_is_labelled_with_its_unit(
    drop: Any, table: BoundaryResult, pmap: ProbabilityMap, tmp_path: Path
) -> None:
    for fig in _every_plot(drop, table, pmap, tmp_path):
        for ax in fig.axes:
            if ax.get_label() == "<colorbar>":
                assert "[" in ax.get_ylabel()
                continue
            if ax.get_ylabel():
                assert "[" in ax.get_ylabel() and "]" in ax.get_ylabel(), ax.get_ylabel()
            if ax.get_xlabel():
                assert "[" in ax.get_xlabel(), ax.get_xlabel()
            assert ax.get_ylabel(), ax.get_title()


@pytest.mark.parametrize(
    ("suffix", "header"), [(".pdf", b"%PDF-"), (".svg", b"<?xml"), (".png", b"\x89PNG")]
)
def test_the_suffix_gives_the_format_and_pdf_svg_are_vector(
    suffix: str, header: bytes, drop: Any, table: BoundaryResult, tmp_path: Path
) -> None:
    for name, draw in (("drop", lambda p: plot_drop(drop, p)), ("b", lambda p: table.plot(p))):
        path = tmp_path / f"{name}{suffix}"
        draw(path)
        data = path.read_bytes()
        assert data.startswith(header)
        if suffix == ".svg":
            assert b"<svg" in data[:2000] and b"<image" not in data  # no embedded raster
            draw(tmp_path / f"again{suffix}")  # no date in the file: the same bytes
            assert (tmp_path / f"again{suffix}").read_bytes() == data
        if suffix == ".pdf":
            assert b"/Subtype /Image" not in data


def test_dpi_sets_a_raster_files_resolution(drop: Any, tmp_path: Path) -> None:
    small = plot_drop(drop, tmp_path / "a.png", dpi=50)
    plot_drop(drop, tmp_path / "b.png", dpi=100)
    img = pytest.importorskip("matplotlib.image")
    a, b = img.imread(tmp_path / "a.png"), img.imread(tmp_path / "b.png")
    assert b.shape[0] == pytest.approx(2 * a.shape[0], abs=2)
    with pytest.raises(ParameterError):
        plot_drop(drop, tmp_path / "c.png", dpi=0)
    with pytest.raises(ParameterError):
        plot_drop(drop, tmp_path / "c.xyz")
    assert isinstance(small, Figure)


def test_the_old_call_forms_still_save(drop: Any, table: BoundaryResult, tmp_path: Path) -> None:
    plot_drop(drop, tmp_path / "fig7.png")
    plot_drop(drop, tmp_path / "leg2.png", 2)  # leg, positional
    table.plot(tmp_path / "fig10.png", split=False)
    for name in ("fig7.png", "leg2.png", "fig10.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"


def test_plot_drop_draws_the_legs_asked_for(drop: Any) -> None:
    def force_lines(fig: Figure) -> list[Any]:
        return [ln for ln in fig.axes[2].get_lines() if ln.get_gid() == GID_RESULT]

    fig = plot_drop(drop)
    (line,) = force_lines(fig)
    np.testing.assert_array_equal(line.get_ydata(), drop.trajectory.normal_force[:, 0])
    assert "leg 1" in fig.axes[2].get_title()
    fig = plot_drop(drop, legs="all")
    lines = force_lines(fig)
    assert len(lines) == 4
    for n, ln in enumerate(lines):
        np.testing.assert_array_equal(ln.get_ydata(), drop.trajectory.normal_force[:, n])
        assert ln.get_label() == f"leg {n + 1}"
    assert len({ln.get_linestyle() for ln in lines}) == 4
    strokes = [ln for ln in fig.axes[3].get_lines() if ln.get_gid() == GID_RESULT]
    np.testing.assert_allclose(strokes[2].get_ydata(), 1e3 * drop.trajectory.stroke[:, 2])
    assert len(force_lines(plot_drop(drop, legs=(1, 3)))) == 2
    for bad in (0, 5, (1, 1), "some", ()):
        with pytest.raises(ParameterError):
            plot_drop(drop, legs=bad)  # type: ignore[arg-type]
    with pytest.raises(ParameterError):
        plot_drop(drop, leg=2, legs=(1, 2))


def test_plot_drop_takes_a_trajectory(drop: Any) -> None:
    fig = plot_drop(drop.trajectory)
    assert "adaptive gear" in fig.get_suptitle()


# ------------------------------------------------------------------------------ Figure 10
def _lines(fig: Figure, gid: str) -> list[Any]:
    return [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_gid() == gid]


def _finite(values: Any) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    return a[np.isfinite(a)]


@pytest.mark.parametrize("slope_axis", ["y", "x"])
def test_the_boundary_plot_draws_only_at_the_computed_slopes(
    two_slopes: BoundaryResult, slope_axis: str
) -> None:
    fig = two_slopes.plot(paper=True, slope_axis=slope_axis)
    slope_data = (lambda ln: ln.get_ydata()) if slope_axis == "y" else (lambda ln: ln.get_xdata())
    drawn = _lines(fig, sweep_plot.GID_OUTCOME) + _lines(fig, sweep_plot.GID_BOUNDARY)
    assert drawn
    for line in drawn:
        assert set(_finite(slope_data(line))) <= set(TWO_SLOPES), line
    # the boundary line joins the two neighbouring computed slopes, nowhere else
    boundary = _lines(fig, sweep_plot.GID_BOUNDARY)
    assert any(set(_finite(slope_data(ln))) == set(TWO_SLOPES) for ln in boundary)
    # the exact formulas stay within the computed slopes' range
    for line in _lines(fig, sweep_plot.GID_ANALYTIC):
        s = _finite(slope_data(line))
        assert s.min() >= TWO_SLOPES[0] - 1e-12 and s.max() <= TWO_SLOPES[1] + 1e-12
    # no filled band but the gear's adaptation limit, above 20 deg
    for ax in fig.axes:
        for patch in ax.patches:
            box = patch.get_extents().transformed(ax.transData.inverted())
            low = box.y0 if slope_axis == "y" else box.x0
            assert low >= 20.0 - 1e-9
        assert not ax.collections


def test_a_grid_plot_draws_only_its_slopes() -> None:
    grid = stability_grid(slopes_deg=[0.0, 10.0], vys_mps=[-12.0, -1.0, 1.0, 2.0], **SYNTHETIC)
    fig = grid.plot()
    for line in _lines(fig, sweep_plot.GID_OUTCOME):
        assert set(_finite(line.get_ydata())) <= {0.0, 10.0}


def test_the_probability_map_marks_each_computed_cell(pmap: ProbabilityMap) -> None:
    fig = pmap.plot()
    ax = fig.axes[0]
    (marks,) = [c for c in ax.collections if c.get_gid() == sweep_plot.GID_OUTCOME]
    cells = {(float(v), float(s)) for v, s in marks.get_offsets()}
    assert cells == {(v, s) for s in (0.0, 10.0) for v in (1.0, 2.0, 3.0)} - {(3.0, 10.0)}
    np.testing.assert_allclose(sorted(marks.get_array()), sorted([1, 0.75, 0.25, 1, 0.5]))
    (empty,) = [ln for ln in ax.get_lines() if ln.get_gid() == sweep_plot.GID_OUTCOME]
    assert (empty.get_xdata()[0], empty.get_ydata()[0]) == (3.0, 10.0)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("nothing is drawn between cells" in t for t in texts)
    assert any("no sample counts" in t for t in texts)


def test_the_boundary_legend_explains_every_line(table: BoundaryResult) -> None:
    fig = table.plot(paper=True)
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    joined = "\n".join(texts)
    for phrase in (
        "not computed",
        "stable landing",
        "overturned",
        "excluded",
        "adaptation limit",
        "interpolated",
        "up-slope trend vy = vz tan(alpha)",
        "move up the slope",
        "edge of the excluded region",
        "paper",
    ):
        assert phrase in joined, phrase
    # one entry per kind of line drawn: the analytic lines and the boundary are all named
    styles = {(ln.get_linestyle(), ln.get_color()) for ln in _lines(fig, sweep_plot.GID_ANALYTIC)}
    handles = {
        (h.get_linestyle(), h.get_color())
        for h in fig.legends[0].legend_handles
        if hasattr(h, "get_color")  # lines, not the colour patches
    }
    assert styles <= handles
    # without the paper's values, no "paper" entry
    bare = [t.get_text() for t in table.plot().legends[0].get_texts()]
    assert not any(t.startswith("paper") for t in bare)


def test_figure10_overlays_the_papers_boundary_speeds(table: BoundaryResult) -> None:
    fig = figure10(table)
    assert fig.get_suptitle().startswith("Figure 10")
    assert [ax.get_title() for ax in fig.axes[:2]] == ["(a) $V_Y \\geq 0$", "(b) $V_Y \\leq 0$"]
    points = {
        (float(x), float(y))
        for ln in _lines(fig, sweep_plot.GID_PAPER)
        for x, y in zip(ln.get_xdata(), ln.get_ydata(), strict=True)
    }
    sb = target("stability_boundary")
    expected = {
        (sb["vy_boundary_at_0deg_mps"][1], 0.0),
        (sb["vy_boundary_at_0deg_mps"][0], 0.0),
        (sb["vy_boundary_at_20deg_mps"][1], 20.0),
        (sb["vy_boundary_at_20deg_mps"][0], 20.0),
        (sb["min_positive_boundary_mps"], sb["min_positive_boundary_slope_deg"]),
        (sb["min_negative_boundary_mps"], sb["min_negative_boundary_slope_deg"]),
    }
    assert points == expected
    grid = stability_grid(slopes_deg=[0.0, 10.0], vys_mps=[-1.0, 0.0, 1.0, 2.0], **SYNTHETIC)
    assert isinstance(figure10(grid, vy_lim=(-10.5, 2.0)), Figure)
    with pytest.raises(ParameterError):
        figure10("a table")  # type: ignore[arg-type]
    with pytest.raises(ParameterError):
        figure10(table, vy_lim=(2.0, -1.0))


# ------------------------------------------------------------------------ Figures 7 and 9
def _legend_texts(fig: Figure) -> list[str]:
    return [t.get_text() for leg in fig.legends for t in leg.get_texts()]


def test_figure7_has_the_papers_panels_and_values(
    drop: Any, slope_drop: Any, tmp_path: Path
) -> None:
    fig = figure7(drop, slope_drop, path=tmp_path / "fig7.pdf")
    assert (tmp_path / "fig7.pdf").read_bytes().startswith(b"%PDF-")
    titles = [ax.get_title() for ax in fig.axes[:4]]
    assert [t[:3] for t in titles] == ["(a)", "(b)", "(c)", "(d)"]
    assert "roll" in titles[0] and "vertical velocity" in titles[1]
    assert "normal force" in titles[2] and "leg 1" in titles[2] and "stroke" in titles[3]
    texts = _legend_texts(fig)
    d = target("drop_test")
    for value in (
        d["step_0_05m"]["leg1_peak_normal_force_simulink_n"],
        d["step_0_05m"]["leg1_peak_normal_force_simcenter_n"],
        d["slope_10deg"]["leg1_peak_normal_force_simulink_n"],
        d["slope_10deg"]["leg1_peak_normal_force_simcenter_n"],
    ):
        assert any(t.startswith("paper") and f"{value:g} N" in t for t in texts), value
    assert any(t.startswith("paper") and "2400-2600 N" in t for t in texts)
    assert any(t.startswith("paper") and "0.17 s" in t for t in texts)
    # the published peaks are drawn at their values, in the force panel
    peaks = sorted(
        float(y)
        for ln in fig.axes[2].get_lines()
        if ln.get_gid() == GID_PAPER and ln.get_marker() in ("o", "s")
        for y in ln.get_ydata()
    )
    assert peaks == pytest.approx([2399.0, 2427.0, 2471.0, 2644.0], abs=VALUE_TOL)
    # each terrain's curves are the landing's own
    roll = [ln for ln in fig.axes[0].get_lines() if ln.get_gid() == GID_RESULT]
    np.testing.assert_array_equal(roll[0].get_ydata(), drop.trajectory.roll_deg)
    np.testing.assert_array_equal(roll[1].get_ydata(), slope_drop.trajectory.roll_deg)
    bare = figure7(drop, slope_drop, paper=False, zoom=False)
    assert not any(t.startswith("paper") for t in _legend_texts(bare))


def test_figure9_has_the_papers_panels_and_values() -> None:
    fig = figure9(duration=0.4)
    a_roll, a_dist = fig.axes[:2]
    assert a_roll.get_title() == "(a) roll angle" and a_dist.get_title() == "(b) stability distance"
    assert len([ln for ln in a_roll.get_lines() if ln.get_gid() == GID_RESULT]) == 4
    cases = target("landing_cases")
    overturns = sorted(
        (float(x), float(y))
        for ln in a_dist.get_lines()
        if ln.get_gid() == GID_PAPER
        for x, y in zip(ln.get_xdata(), ln.get_ydata(), strict=True)
    )
    assert overturns == sorted((c["conventional_overturn_time_s"], 0.0) for c in cases.values())
    settles = sorted(
        float(ln.get_xdata()[0])
        for ln in a_roll.get_lines()
        if ln.get_gid() == GID_PAPER and ln.get_linestyle() == ":"
    )
    assert settles == sorted(c["adaptive_roll_settles_after_s"] for c in cases.values())
    v = target("vehicle")
    tip = math.degrees(math.atan(v["L_m"] / v["H_m"]))
    levels = sorted(
        float(ln.get_ydata()[0])
        for ln in a_roll.get_lines()
        if ln.get_gid() == GID_PAPER and ln.get_linestyle() == "-."
    )
    assert levels == pytest.approx([-tip, tip], abs=VALUE_TOL)
    texts = _legend_texts(fig)
    assert any(t.startswith("paper") and "overturns at 1.8 s" in t for t in texts)
    with pytest.raises(ParameterError):
        figure9({("flat", "adaptive"): None})  # type: ignore[dict-item]
