"""Calibration and validation plumbing: the searches on synthetic outcomes, the report rows."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import uavland.calibration as cal
from uavland.errors import UavlandError
from uavland.landing import OVERTURNED, STABLE, LandingSpec
from uavland.physics import Physics
from uavland.sweep.options import SweepOptions
from uavland.sweep.tasks import LandingTask
from uavland.validation import PAPER_FIGURES, Row, format_rst, format_table, report

# The step drop's leg-1 peak against D x 1.5 m/s: the Kelvin-Voigt jump at touchdown is the
# law's supremum; the touchdown speed differs from 1.5 m/s by the drop's discrete free fall
# and the other legs' pull (2543.3 N against 2542.5 at D = 1695, dt = 1e-4). 0.5 %.
PEAK_JUMP_REL_TOL = 5e-3
# Lattice speeds are k * resolution rounded to 1e-10 m/s: their middle can differ from the
# exact one by that much.
LATTICE_TOL = 1e-9


def _synthetic_classifier(
    monkeypatch: pytest.MonkeyPatch, stable: Any, calls: list[float] | None = None
) -> None:
    """Replace the one landing classifier (as the inline executor calls it) by a rule of vy."""

    def classify(spec: LandingSpec, slope: float, vy: float, **_: object) -> tuple[str, dict]:
        if calls is not None:
            calls.append(vy)
        return (STABLE if stable(spec, slope, vy) else OVERTURNED), {}

    monkeypatch.setattr("uavland.sweep.tasks.classify", classify)


@pytest.mark.parametrize(("threshold", "sign"), [(1.728, 1), (4.121, -1), (0.1, 1)])
def test_boundary_bisection_finds_a_known_threshold(
    monkeypatch: pytest.MonkeyPatch, threshold: float, sign: int
) -> None:
    calls: list[float] = []
    _synthetic_classifier(monkeypatch, lambda _s, _a, vy: abs(vy) < threshold, calls)
    found = cal.boundary_at_slope(None, 0.0, Physics(), sign=sign)
    assert found is not None
    # the bracket's ends are neighbours on the 1 mm/s lattice: the middle is within half a step
    assert abs(found - sign * threshold) <= 0.5 * cal.BOUNDARY_RESOLUTION_MPS + LATTICE_TOL
    assert all(v * sign > 0 for v in calls)
    # the scan stops at the first unstable point: no landing beyond it
    assert max(abs(v) for v in calls) < threshold + cal.BOUNDARY_SCAN_MPS


def test_boundary_search_reports_none_when_always_stable(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[float] = []
    _synthetic_classifier(monkeypatch, lambda *_: True, calls)
    assert cal.boundary_at_slope(None, 0.0, Physics(), vy_max=2.0) is None
    assert calls == [0.25 * k for k in range(1, 9)]  # the scan, to vy_max inclusive


def test_boundary_search_reuses_a_store(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    calls: list[float] = []
    _synthetic_classifier(monkeypatch, lambda _s, _a, vy: vy < 1.0, calls)
    db = tmp_path / "calibration.sqlite"
    options = SweepOptions(executor="inline", db=db, progress=False)
    first = cal.boundary_at_slope(None, 0.0, Physics.paper(), resolution=0.01, options=options)
    ran = len(calls)
    assert ran > 0 and first == pytest.approx(1.0, abs=0.005 + LATTICE_TOL)
    again = cal.boundary_at_slope(None, 0.0, Physics.paper(), resolution=0.01, options=options)
    assert again == first and len(calls) == ran  # every landing came from the store


def test_a_failed_landing_fails_the_search(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(*_: object, **__: object) -> tuple[str, dict]:
        raise RuntimeError("a fault of the landing code")

    monkeypatch.setattr("uavland.sweep.tasks.classify", broken)
    with pytest.raises(UavlandError, match="a fault of the landing code"):
        cal.boundary_at_slope(None, 0.0, Physics.paper())


def test_calibration_and_sweep_land_with_the_same_classifier() -> None:
    # one landing, one verdict: the calibration's is the sweep task's (stuck footpads tip the
    # UAV at 3 m/s on flat ground, and it stays up at 0.5 m/s)
    stuck = cal.with_friction(Physics.paper(), 5.0)
    for vy in (0.5, 3.0):
        outcome, _ = LandingTask.create(0.0, vy, physics=stuck).run()
        assert cal.landing_is_stable(None, 0.0, vy, stuck) == (outcome == STABLE)
    assert cal.landing_is_stable(None, 0.0, 0.5, stuck)
    assert not cal.landing_is_stable(None, 0.0, 3.0, stuck)


def test_root_or_keep_brackets_and_keeps_the_start() -> None:
    notes: list[str] = []
    found = cal._root_or_keep(lambda x: x - 2.0, (0.0, 5.0), 1e-9, "x", notes, 4.0)
    assert found == pytest.approx(2.0)
    assert notes == []
    # no root: the starting value stays, not the end nearer to the unreachable target
    assert cal._root_or_keep(lambda x: x + 1.0, (0.0, 5.0), 1e-9, "x", notes, 4.0) == 4.0
    assert "no root" in notes[0] and "kept the starting value, 4" in notes[0]


def test_peak_is_the_kelvin_voigt_jump_at_the_touchdown_speed() -> None:
    # The law's supremum is D times the touchdown speed (1.5 m/s): the fit of D is exact, and
    # the figure is the converged one (0.1 % between dt and dt / 2, python benchmarks/bench_dt.py).
    damping = Physics.paper().contact.damping
    peak = cal.leg1_step_peak(None, Physics.paper())
    assert peak == pytest.approx(damping * 1.5, rel=PEAK_JUMP_REL_TOL)


def test_peak_grows_with_the_contact_damping() -> None:
    # the step peak is the Kelvin-Voigt jump: it must grow with D (what the fit relies on)
    low = cal.leg1_step_peak(None, cal.with_damping(Physics(), 800.0))
    high = cal.leg1_step_peak(None, cal.with_damping(Physics(), 1600.0))
    assert high > low > 0.0


def test_with_friction_keeps_the_stribeck_drop() -> None:
    f = cal.with_friction(Physics(), 1.0).friction
    assert f.mu_s == 1.0 and f.mu_m == pytest.approx(1.0 - cal.FRICTION_DROP)


def test_report_rows() -> None:
    figs = {f.key: f for f in PAPER_FIGURES}
    rows = [
        Row(figs["step_leg1_peak"], 2644.0 * 1.05),
        Row(figs["slope_leg1_peak"], 2427.0 * 0.9),
        Row(figs["step_peak_larger"], True),
        Row(figs["case1_conv_overturn"], None, "did not overturn"),
    ]
    assert rows[0].within and rows[0].relative == pytest.approx(0.05)
    assert not rows[1].within and rows[1].difference == pytest.approx(-242.7)
    assert rows[2].within and rows[2].difference is None
    assert not rows[3].within
    text = format_table(rows)
    assert "held out" in text and "fitted" in text and "did not overturn" in text
    assert format_rst(rows).startswith(".. list-table::")
    summary = report(rows)
    assert summary["held_out"] == 3 and summary["held_out_within_7_percent"] == 1
