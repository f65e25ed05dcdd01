"""Unit tests of the boundary search (uavland.sweep.boundary) on cheap analytic outcomes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavland.errors import ParameterError
from uavland.sweep.boundary import (
    EXCLUDED,
    SearchSpec,
    find_transitions,
    lattice_speed,
    range_from_spec,
    search_indices,
    slopes_from_spec,
    stability_boundary,
    stable_runs,
)
from uavland.sweep.landing import exclusion_edge, is_excluded, upslope_trend_vy
from uavland.sweep.lattice import segments
from uavland.sweep.options import SweepOptions

RES = 1e-3  # the default resolution [m/s]
# A found transition lies between two lattice points one resolution step apart; lattice
# speeds are rounded to 1e-10 m/s, so the bracket holds the true boundary to that.
LATTICE_TOL = 1e-9


def _bracket_holds(t, true_vy: float) -> bool:
    return (
        t.vy_below_mps - LATTICE_TOL <= true_vy <= t.vy_above_mps + LATTICE_TOL
        and abs(t.vy_above_mps - t.vy_below_mps - RES) < LATTICE_TOL
    )


@pytest.mark.parametrize("seed", range(6))
def test_finds_a_known_monotone_boundary_to_the_resolution(seed: int) -> None:
    rng = np.random.default_rng(seed)
    lo, hi = float(rng.uniform(-14.0, -0.1)), float(rng.uniform(0.1, 14.0))
    b = find_transitions(lambda vy: lo <= vy <= hi, spec=SearchSpec())
    assert len(b.transitions) == 2
    assert _bracket_holds(b.transitions[0], lo) and _bracket_holds(b.transitions[1], hi)
    # The interval's ends are the outermost speeds simulated stable: within one step inside.
    assert b.vy_min_mps == lattice_speed(math.ceil(lo / RES - 1e-9), RES)
    assert b.vy_max_mps == lattice_speed(math.floor(hi / RES + 1e-9), RES)
    assert 0.0 <= b.vy_min_mps - lo < RES and 0.0 <= hi - b.vy_max_mps < RES
    assert b.min_limited_by == b.max_limited_by == "transition"
    assert all(t.below != t.above for t in b.transitions)


def test_non_monotone_outcome_with_an_island_finds_every_transition() -> None:
    # stable [-2.5, 1.7283], then an unstable gap, then a stable island [3.1, 3.4005]
    stable = [(-2.5, 1.7283), (3.1, 3.4005)]

    def f(vy: float) -> bool:
        return any(a <= vy <= b for a, b in stable)

    b = find_transitions(f)
    assert [t.below for t in b.transitions] == ["overturned", "stable", "overturned", "stable"]
    for t, true_vy in zip(b.transitions, [-2.5, 1.7283, 3.1, 3.4005], strict=True):
        assert _bracket_holds(t, true_vy)
    assert (b.vy_min_mps, b.vy_max_mps) == (-2.5, 1.728)
    assert b.stable_intervals() == [(-2.5, 1.728), (3.1, 3.4)]


def test_an_unstable_island_inside_the_stable_interval_cuts_it() -> None:
    def f(vy: float) -> bool:
        return -3.0 <= vy <= 3.0 and not (1.0 <= vy <= 1.3)

    b = find_transitions(f)
    assert len(b.transitions) == 4
    assert (b.vy_min_mps, b.vy_max_mps) == (-3.0, 0.999)
    assert (b.transitions[1].vy_below_mps, b.transitions[1].vy_above_mps) == (0.999, 1.0)


def test_island_narrower_than_the_scan_step_needs_a_finer_scan() -> None:
    def f(vy: float) -> bool:
        return -3.0 <= vy <= 3.0 and not (1.01 <= vy <= 1.1)

    coarse = find_transitions(f, spec=SearchSpec(scan=0.25))
    fine = find_transitions(f, spec=SearchSpec(scan=0.05))
    assert len(coarse.transitions) == 2
    assert len(fine.transitions) == 4


def test_excluded_region_ends_the_interval_at_its_exact_edge() -> None:
    slope = 8.5
    b = find_transitions(lambda vy: vy <= 2.0, slope_deg=slope, spec=SearchSpec(vz=1.5))
    edge = exclusion_edge(slope, 1.5)
    # the paper's most negative boundary value, -10.037 m/s at 8.5 deg
    assert edge == pytest.approx(-10.037, abs=1e-3)
    assert b.excluded_below_mps == edge
    assert b.min_limited_by == EXCLUDED
    assert edge <= b.vy_min_mps < edge + RES
    first = b.transitions[0]
    assert first.below == EXCLUDED and first.above == "stable"
    # excluded points are never evaluated
    assert all(not is_excluded(slope, v, 1.5) for v, _ in b.points)
    assert b.segments()[0] == (-15.0, edge, EXCLUDED)


def test_simulate_excluded_evaluates_them() -> None:
    calls: list[float] = []

    def f(vy: float) -> bool:
        calls.append(vy)
        return vy <= 2.0

    b = find_transitions(f, slope_deg=20.0, spec=SearchSpec(simulate_excluded=True))
    assert min(calls) == -15.0
    assert b.min_limited_by == "range"
    assert b.excluded_below_mps == pytest.approx(-1.5 / math.tan(math.radians(20.0)))


def test_unstable_at_zero_and_range_ends() -> None:
    b = find_transitions(lambda vy: vy >= 1.0, spec=SearchSpec(vy_range=(-2.0, 5.0)))
    assert b.vy_min_mps is None and b.vy_max_mps is None
    assert len(b.transitions) == 1 and b.transitions[0].vy_above_mps == 1.0
    everything = find_transitions(lambda vy: True, spec=SearchSpec(vy_range=(-2.0, 5.0)))
    assert (everything.vy_min_mps, everything.vy_max_mps) == (-2.0, 5.0)
    assert everything.min_limited_by == everything.max_limited_by == "range"


def test_outcome_kinds_are_reported_at_the_bracket_ends() -> None:
    def f(vy: float) -> str:
        if vy > 2.0:
            return "diverged"
        return "stable" if vy > -1.0 else "beyond adaptation limit"

    b = find_transitions(f)
    assert [(t.below, t.above) for t in b.transitions] == [
        ("beyond adaptation limit", "stable"),
        ("stable", "diverged"),
    ]


def test_search_cost_is_scan_plus_bisection() -> None:
    b = find_transitions(lambda vy: -2.5 <= vy <= 1.7283)
    scan = 121  # -15 to 15 by 0.25
    bisection = 2 * math.ceil(math.log2(250))  # two brackets of 250 lattice steps
    assert b.evaluations <= scan + bisection


def test_search_indices_protocol_and_all_brackets_in_one_round() -> None:
    gen = search_indices(-10, 10, 5, lambda i: i < -8)
    ask = next(gen)
    assert -10 not in ask and -8 in ask and 0 in ask  # the first non-excluded point
    outcomes = {i: ("stable" if -8 <= i <= 3 else "overturned") for i in range(-10, 11)}
    rounds = 0
    try:
        while True:
            rounds += 1
            ask = gen.send({i: outcomes[i] for i in ask})
    except StopIteration as stop:
        known = stop.value
    assert rounds <= 4
    assert known[3] == "stable" and known[4] == "overturned" and known[-9] == EXCLUDED


def test_stable_runs_and_segments() -> None:
    pts = [(-1.0, "overturned"), (0.0, "stable"), (0.5, "stable"), (1.0, "overturned")]
    assert stable_runs(pts) == [(0.0, 0.5)]
    assert segments(pts, (-2.0, 2.0), None) == [
        (-2.0, -0.5, "overturned"),
        (-0.5, 0.75, "stable"),
        (0.75, 2.0, "overturned"),
    ]


def test_paper_lines() -> None:
    assert upslope_trend_vy(10.0, 1.5) == pytest.approx(1.5 * math.tan(math.radians(10.0)))
    assert exclusion_edge(0.0, 1.5) is None
    assert exclusion_edge(20.0, 1.5) == pytest.approx(-4.121, abs=1e-3)  # the paper's -4.121
    assert is_excluded(20.0, -4.2, 1.5) and not is_excluded(20.0, -4.1, 1.5)
    assert not is_excluded(20.0, 4.2, 1.5) and not is_excluded(0.0, -15.0, 1.5)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("0:20:0.5", [0.5 * i for i in range(41)]),
        ("0:1", [0.0, 1.0]),
        ("10", [10.0]),
        ("5,0", [0.0, 5.0]),
    ],
)
def test_slopes_from_spec(text: str, expected: list[float]) -> None:
    assert slopes_from_spec(text) == expected


@pytest.mark.parametrize("text", ["x", "0:20:0", "5:0:1", "0:95:5", "-5:5:1", "1,1", "1:2:3:4"])
def test_bad_slopes_name_the_parameter(text: str) -> None:
    with pytest.raises(ParameterError) as err:
        slopes_from_spec(text)
    assert err.value.field == "--slopes"
    assert text.split(":")[0] in str(err.value) or "slope" in str(err.value)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"vy_range": (1.0, -1.0)}, "--vy-range"),
        ({"resolution": 0.0}, "--resolution"),
        ({"resolution": 1e-9}, "--resolution"),
        ({"scan": 1e-4}, "--scan"),
        ({"vz": -1.0}, "--vz"),
    ],
)
def test_bad_search_spec(kwargs: dict, field: str) -> None:
    with pytest.raises(ParameterError) as err:
        SearchSpec(**kwargs)
    assert err.value.field == field


def test_a_scan_wider_than_the_range_scans_its_ends() -> None:
    spec = SearchSpec(vy_range=(3.0, 3.2), resolution=0.01)
    assert spec.scan == pytest.approx(0.2)
    b = find_transitions(lambda vy: vy < 3.13, spec=spec)
    assert (b.transitions[0].vy_below_mps, b.transitions[0].vy_above_mps) == (3.12, 3.13)


def test_range_from_spec() -> None:
    assert range_from_spec("-15:15") == (-15.0, 15.0)
    with pytest.raises(ParameterError, match="--vy-range"):
        range_from_spec("15")


def test_stability_boundary_with_an_analytic_map_inline() -> None:
    # The island at 13 deg (0.8 to 1.1 m/s) is narrower than the map's default 3 m/s scan and
    # on one slope only: a scan of 0.25 m/s (the single-slope default) meets it.
    result = stability_boundary(
        slopes_deg=[0.0, 10.0, 13.0],
        function="uavland.sweep.synthetic:paper_like",
        scan=0.25,
        options=SweepOptions(executor="inline", progress=False),
    )
    b10 = result.at(10.0)
    assert b10.vy_max_mps == pytest.approx(1.492, abs=RES)  # the paper's minimum at 10 deg
    assert b10.min_limited_by == EXCLUDED
    b13 = result.at(13.0)
    assert len(b13.transitions) == 4  # the island 0.8 to 1.1 m/s
    assert result.stats.n_ran == sum(b.evaluations for b in result.boundaries)
    payload = result.to_dict()
    assert {"slope_deg", "vy_min_mps", "vy_max_mps", "transitions"} <= set(payload["boundaries"][0])
    csv_text = result.to_csv()
    assert csv_text.splitlines()[0].startswith("slope_deg,vy_min_mps,vy_max_mps")
    assert len(csv_text.splitlines()) == 4
    with pytest.raises(ParameterError):
        result.at(5.0)
