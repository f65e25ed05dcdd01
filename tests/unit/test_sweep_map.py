"""The map search (neighbouring slopes guide each other), the stable certificate, kept sims.

The map search is checked against the exhaustive search on maps whose transitions are known
(analytic outcome functions, no simulation); the certificate's tipping barrier against a
brute-force rotation of the centre of mass about each edge; the certificate's verdicts and the
kept simulations against real landings.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from uavland.sweep import landing as landing_mod
from uavland.sweep.boundary import (
    SearchSpec,
    map_search,
    slope_search,
)
from uavland.sweep.landing import _hull_order, simulate_landing, tipping_barrier
from uavland.sweep.tasks import FunctionTask, Result

#: Slopes of the synthetic maps [deg]: the paper's spacing.
SLOPES = [0.5 * i for i in range(21)]
#: The tipping barrier against a brute-force rotation: 1e-6 m. The brute force samples the
#: circle every 1e-4 rad near its top, where the height's error is r (1e-4)^2 / 2 < 1e-8 m.
BARRIER_TOL_M = 1e-6


def _drive(search, outcome: Callable[[float, float], bool]):  # noqa: ANN001, ANN202
    """Run a search generator with an analytic outcome; its answer and the evaluations."""
    evaluations = 0
    try:
        batch = next(search)
        while True:
            got = {}
            for task in batch:
                evaluations += 1
                ok = outcome(task.slope_deg, task.vy)
                got[task.key] = Result(key=task.key, outcome="stable" if ok else "overturned")
            batch = search.send(got)
    except StopIteration as stop:
        return stop.value, evaluations


def _proto() -> FunctionTask:
    return FunctionTask(function="uavland.sweep.synthetic:intervals", slope_deg=0.0, vy=0.0)


def _transitions(boundary) -> list[tuple[float, float]]:  # noqa: ANN001
    return [(t.vy_below_mps, t.vy_above_mps) for t in boundary.transitions]


def _exhaustive(outcome: Callable[[float, float], bool], spec: SearchSpec) -> list:
    return [_drive(slope_search(s, _proto(), spec), outcome)[0][0] for s in SLOPES]


def paper_like(slope: float, vy: float) -> bool:
    """Stable between a down-slope and an up-slope boundary that move with the slope."""
    upper = 9.85 if slope == 0.0 else 3.0 + 0.02 * abs(slope - 11.0) + 0.3 / (1.0 + slope)
    return -9.85 + 0.25 * slope < vy < upper


def island_half_width(slope: float) -> float:
    """Half the width of with_island's island [m/s]: 1.1 at 5 deg, 0.4 less a degree away."""
    return 1.1 - 0.4 * abs(slope - 5.0)


def with_island(slope: float, vy: float) -> bool:
    """paper_like, and an island of stability about 5 m/s: it holds a scan point (4 or 6 m/s
    of the 2 m/s scan) only at 5 deg, and is narrower than the scan everywhere else.
    """
    half = island_half_width(slope)
    return paper_like(slope, vy) or (half > 0.0 and abs(vy - 5.0) < half)


@pytest.mark.parametrize("guided", [True, False], ids=["guided", "plain"])
def test_the_map_search_finds_every_transition_of_the_exhaustive_search(guided: bool) -> None:
    exhaustive = _exhaustive(paper_like, SearchSpec(scan=0.25))
    (found, _), n_map = _drive(
        map_search(SLOPES, _proto(), SearchSpec(scan=2.0), guided=guided), paper_like
    )
    assert [_transitions(b) for b in found] == [_transitions(b) for b in exhaustive]
    n_exhaustive = sum(b.evaluations for b in exhaustive)
    # The point of it: far fewer landings (measured: about a third; the guided search fewer).
    assert n_map < 0.45 * n_exhaustive, (n_map, n_exhaustive)


def test_guidance_saves_landings() -> None:
    _, guided = _drive(map_search(SLOPES, _proto(), SearchSpec(scan=2.0)), paper_like)
    _, plain = _drive(map_search(SLOPES, _proto(), SearchSpec(scan=2.0), guided=False), paper_like)
    assert guided < plain


def test_an_island_narrower_than_the_scan_spreads_from_the_slope_that_sees_it() -> None:
    exhaustive = _exhaustive(with_island, SearchSpec(scan=0.25))
    (found, _), _ = _drive(map_search(SLOPES, _proto(), SearchSpec(scan=2.0)), with_island)
    assert [_transitions(b) for b in found] == [_transitions(b) for b in exhaustive]
    # the island's two transitions are found wherever it holds a lattice point (2.5 to
    # 7.5 deg), though the scan sees it only at 5 deg
    expected = [4 if island_half_width(s) > 1e-3 else 2 for s in SLOPES]
    assert [len(b.transitions) for b in found] == expected
    assert expected.count(4) == 11


def test_an_island_no_scan_point_and_no_neighbour_sees_is_missed_as_documented() -> None:
    # The limit: stable [5.2, 5.8] at every slope, between the scan points 4 and 6 m/s.
    def hidden(slope: float, vy: float) -> bool:
        return paper_like(slope, vy) or 5.2 < vy < 5.8

    (found, _), _ = _drive(map_search(SLOPES, _proto(), SearchSpec(scan=2.0)), hidden)
    assert all(
        len(b.transitions) == len(_exhaustive(paper_like, SearchSpec())[i].transitions)
        for i, b in enumerate(found)
    )


# ---------------------------------------------------------------- the certificate
def _brute_barrier(com: np.ndarray, feet: np.ndarray) -> float:
    """The rise of the centre of mass over each hull edge by rotating it about the edge."""
    hull = _hull_order(feet[:, :2])
    best = math.inf
    for a, b in zip(hull, hull[1:] + hull[:1], strict=True):
        p, e = feet[a], (feet[b] - feet[a]) / np.linalg.norm(feet[b] - feet[a])
        u = com - p
        th = np.linspace(-math.pi, math.pi, 62_833)  # 1e-4 rad apart
        # Rodrigues: the height of u rotated by th about e
        z = u[2] * np.cos(th) + np.cross(e, u)[2] * np.sin(th) + e[2] * (e @ u) * (1 - np.cos(th))
        best = min(best, float(z.max()) - u[2])
    return best


def test_the_tipping_barrier_of_a_square_footprint_is_the_rise_over_its_edge() -> None:
    a, h = 0.3, 0.5  # half-width of the footprint, height of the centre of mass [m]
    feet = np.array([[a, a, 0.0], [-a, a, 0.0], [-a, -a, 0.0], [a, -a, 0.0]])
    assert tipping_barrier(np.array([0.0, 0.0, h]), feet) == pytest.approx(
        math.hypot(a, h) - h, abs=1e-12
    )
    # off centre: the nearest edge decides
    assert tipping_barrier(np.array([0.1, 0.0, h]), feet) == pytest.approx(
        math.hypot(a - 0.1, h) - h, abs=1e-12
    )


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_tipping_barrier_on_a_slope_matches_a_brute_force_rotation(seed: int) -> None:
    rng = np.random.default_rng(seed)
    alpha = math.radians(rng.uniform(5.0, 25.0))  # a slope rising towards +y
    feet_plane = np.array([[0.4, 0.35], [-0.4, 0.35], [-0.4, -0.35], [0.4, -0.35]])
    feet_plane += rng.uniform(-0.05, 0.05, feet_plane.shape)
    feet = np.column_stack(
        [feet_plane[:, 0], feet_plane[:, 1] * math.cos(alpha), feet_plane[:, 1] * math.sin(alpha)]
    )
    com = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), 0.45])
    assert tipping_barrier(com, feet) == pytest.approx(_brute_barrier(com, feet), abs=BARRIER_TOL_M)


def test_the_hull_leaves_out_an_inner_footpad() -> None:
    feet = np.array([[1.0, 1.0], [-1.0, 1.0], [0.0, 0.0], [-1.0, -1.0], [1.0, -1.0]])
    assert sorted(_hull_order(feet)) == [0, 1, 3, 4]


@pytest.mark.parametrize(
    ("slope", "vy"),
    [(10.0, 1.0), (10.0, 3.0), (20.0, -1.0)],
    ids=["well-inside", "near-the-boundary", "down-slope"],
)
def test_a_certified_landing_is_stable_in_its_full_run(slope: float, vy: float) -> None:
    early, m = simulate_landing(slope, vy)
    assert early == "stable" and m["stop_reason"] == "certified"
    assert m["simulated_time_s"] < 1.5 and m["certificate_margin_j"] > 0.0
    full, m_full = simulate_landing(slope, vy, certify=False)
    assert full == "stable" and m_full["simulated_time_s"] == pytest.approx(2.2)


def test_a_kept_simulation_gives_the_bit_identical_landing() -> None:
    landing_mod._SIMULATIONS.clear()
    cold = simulate_landing(10.0, 3.05)
    simulate_landing(10.0, -2.0)  # the same slope's simulation, another run in between
    simulate_landing(5.0, 1.0)
    warm = simulate_landing(10.0, 3.05)
    assert warm == cold
    assert len(landing_mod._SIMULATIONS) == 2


def test_the_staggered_scan_shifts_every_other_slope_by_half_a_step() -> None:
    """The first round: slope 0 at multiples of the 3 m/s step, slope 1 half a step off."""
    spec = SearchSpec(scan=3.0)
    search = map_search([0.0, 0.5, 1.0], _proto(), spec)
    first = next(search)
    by_slope: dict[float, set[float]] = {}
    for task in first:
        by_slope.setdefault(task.slope_deg, set()).add(round(task.vy, 3))
    regular = {-15.0, -12.0, -9.0, -6.0, -3.0, 0.0, 3.0, 6.0, 9.0, 12.0, 15.0}
    assert by_slope[0.0] == regular == by_slope[1.0]
    assert by_slope[0.5] == {
        -15.0,
        -13.5,
        -10.5,
        -7.5,
        -4.5,
        -1.5,
        0.0,
        1.5,
        4.5,
        7.5,
        10.5,
        13.5,
        15.0,
    }
    unstaggered = next(map_search([0.0, 0.5, 1.0], _proto(), spec, stagger=False))
    assert {round(t.vy, 3) for t in unstaggered if t.slope_deg == 0.5} == regular


def test_a_staggered_scan_finds_an_island_between_the_unstaggered_points() -> None:
    """An island of overturns 2 m/s wide about -4.5 m/s on the slopes above 4 deg: no point of
    a plain 3 m/s scan (-6 and -3 m/s) falls into it; the shifted slopes' -4.5 m/s does, and
    the neighbours learn it."""

    def island(slope: float, vy: float) -> bool:
        return paper_like(slope, vy) and not (-5.5 < vy < -3.5 and slope > 4.0)

    (plain, _), _ = _drive(
        map_search(SLOPES, _proto(), SearchSpec(scan=3.0), stagger=False), island
    )
    (staggered, _), _ = _drive(map_search(SLOPES, _proto(), SearchSpec(scan=3.0)), island)
    exhaustive = _exhaustive(island, SearchSpec(scan=0.25))
    for b, e in zip(staggered, exhaustive, strict=True):
        assert _transitions(b) == _transitions(e), b.slope_deg
    assert any(_transitions(b) != _transitions(e) for b, e in zip(plain, exhaustive, strict=True))
