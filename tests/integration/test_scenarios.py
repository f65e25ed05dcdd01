"""The paper's experiments as scenarios: qualitative results (the figures are in the report)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from uavland.physics import Physics
from uavland.scenarios import drop_test, landing_case, touchdown_state
from uavland.simulation import Simulation
from uavland.terrain import Flat, Slope, Step
from uavland.vehicle.model import Vehicle

G = 9.81  # [m/s^2]
#: A symmetric drop keeps the roll at round-off level [deg]: the four legs see the same forces
#: to ~1e-12 relative, so any roll is numerical noise far below a thousandth of a degree.
SYMMETRIC_ROLL_DEG = 1e-6
#: Equal peaks of a symmetric drop, relative (round-off of the kernel's sums).
EQUAL_PEAKS_REL = 1e-9
#: Settled normal forces sum to m g within 0.5 %: the residual bounce after 1.5 s is smaller.
WEIGHT_REL = 5e-3
#: A mirrored horizontal speed mirrors the roll to the integrator's round-off [deg].
MIRROR_DEG = 1e-8


@pytest.fixture(scope="module")
def flat_drop(paper_vehicle: Vehicle):  # type: ignore[no-untyped-def]
    return drop_test(paper_vehicle, Flat(), vz=1.5, vy=0.0, duration=1.5)


def test_flat_drop_keeps_the_roll_at_zero(flat_drop) -> None:  # type: ignore[no-untyped-def]
    assert np.max(np.abs(flat_drop.trajectory.roll_deg)) < SYMMETRIC_ROLL_DEG


def test_flat_drop_loads_the_four_legs_equally(flat_drop) -> None:  # type: ignore[no-untyped-def]
    peaks = np.array(flat_drop.metrics["peak_normal_force_n"])
    assert np.ptp(peaks) <= EQUAL_PEAKS_REL * peaks.max()


def test_flat_drop_settles_on_the_weight(flat_drop, paper_vehicle: Vehicle) -> None:  # type: ignore[no-untyped-def]
    weight = paper_vehicle.total_mass * G
    assert flat_drop.metrics["steady_total_normal_force_n"] == pytest.approx(weight, rel=WEIGHT_REL)


def test_flat_drop_touches_down_after_the_free_fall(flat_drop) -> None:  # type: ignore[no-untyped-def]
    # free fall for v / g = 0.153 s; the log is at 1 kHz
    assert flat_drop.metrics["touchdown_time_s"] == pytest.approx(1.5 / G, abs=1.5e-3)
    assert not flat_drop.metrics["overturned"]


def test_mirrored_horizontal_speed_mirrors_the_landing(paper_vehicle: Vehicle) -> None:
    plus = drop_test(paper_vehicle, Flat(), vy=0.6, duration=0.6)
    minus = drop_test(paper_vehicle, Flat(), vy=-0.6, duration=0.6)
    np.testing.assert_allclose(
        plus.trajectory.roll_deg, -minus.trajectory.roll_deg, atol=MIRROR_DEG
    )
    np.testing.assert_allclose(
        plus.trajectory.base_position[:, 1], -minus.trajectory.base_position[:, 1], atol=1e-9
    )
    # legs 1, 2 (the -y side) of one are legs 4, 3 (the +y side) of the other
    p, m = plus.metrics["peak_normal_force_n"], minus.metrics["peak_normal_force_n"]
    assert p[0] == pytest.approx(m[3], rel=1e-6) and p[1] == pytest.approx(m[2], rel=1e-6)


@pytest.fixture(scope="module")
def paper_drops(paper_vehicle: Vehicle):  # type: ignore[no-untyped-def]
    step = drop_test(paper_vehicle, Step(step_height=0.05), duration=1.0)
    slope = drop_test(paper_vehicle, Slope(angle_deg=10.0), duration=1.0)
    return step, slope


def test_step_and_slope_drops_are_stable(paper_drops) -> None:  # type: ignore[no-untyped-def]
    for result in paper_drops:
        assert not result.metrics["overturned"]
        assert result.metrics["min_stability_distance_m"] > 0.0


def test_peak_is_larger_on_the_step_than_on_the_slope(paper_drops) -> None:  # type: ignore[no-untyped-def]
    # the paper: the normal velocity on a 10 deg slope is smaller, so is the peak (2644 > 2427 N)
    step, slope = paper_drops
    assert step.metrics["peak_normal_force_n"][0] > slope.metrics["peak_normal_force_n"][0]


def test_drops_touch_down_then_rebound(paper_drops) -> None:  # type: ignore[no-untyped-def]
    for result in paper_drops:
        m = result.metrics
        assert m["touchdown_time_s"] == pytest.approx(1.5 / G, abs=1.5e-3)
        assert m["peak_normal_force_time_s"][0] >= m["touchdown_time_s"]
        assert m["min_vertical_velocity_mps"] < 0.0  # the rebound of Figure 7a


def test_touchdown_start_puts_the_footpads_on_the_surface(paper_vehicle: Vehicle) -> None:
    from uavland.gear import footpad_clearances

    terrain = Slope(angle_deg=10.0)
    state, targets = touchdown_state(paper_vehicle, terrain, vz=1.5, vy=-0.2, start="touchdown")
    assert targets is not None
    assert np.max(np.abs(footpad_clearances(paper_vehicle, terrain, state.q))) < 1e-9
    assert state.v[2] == -1.5 and state.v[1] == -0.2
    drop, _ = touchdown_state(paper_vehicle, terrain, vz=1.5, vy=-0.2, start="drop")
    assert drop.q[2] - state.q[2] == pytest.approx(1.5**2 / (2 * G), rel=1e-12)
    assert drop.q[1] - state.q[1] == pytest.approx(0.2 * 1.5 / G, rel=1e-12)


# A touchdown start's peak is the Kelvin-Voigt jump D v (v = 1.5 m/s exactly): the engine
# evaluates it at the crossing, with the effective masses in place, whether the footpads start
# on the surface or a micrometre above it (that used to read 514 N against 2542). 1e-3: the
# other legs' pull within the first sub-step (2644.5 N seen against D v = 2644.5).
JUMP_REL_TOL = 1e-3


@pytest.mark.parametrize("lift", [0.0, 1e-6])
def test_a_touchdown_start_peaks_at_the_jump(paper_vehicle: Vehicle, lift: float) -> None:
    state, targets = touchdown_state(paper_vehicle, Flat(), vz=1.5, start="touchdown")
    q = state.q.copy()  # a State's arrays are read-only
    q[2] += lift
    state = dataclasses.replace(state, q=q)
    physics = Physics.paper()
    sim = Simulation(paper_vehicle, Flat(), physics, targets=targets)
    traj = sim.run(state, 0.05)
    jump = physics.contact.damping * 1.5
    np.testing.assert_allclose(traj.peak_normal_force, jump, rtol=JUMP_REL_TOL)
    # the touchdown is the run's start (or the micrometre's fall later)
    np.testing.assert_allclose(traj.touchdown_times, lift / 1.5, atol=1e-9)


@pytest.mark.parametrize(("slope_deg", "vy"), [(0.0, 1.5), (10.0, -0.2)])
def test_adaptive_landing_cases_are_stable_and_settle(slope_deg: float, vy: float) -> None:
    result = landing_case(slope_deg, vy, "adaptive", duration=1.5)
    m = result.metrics
    assert not m["overturned"]
    assert m["roll_settle_time_s"] is not None and m["roll_settle_time_s"] < 1.5


@pytest.mark.parametrize(("slope_deg", "vy"), [(0.0, 1.5), (10.0, -0.2)])
def test_conventional_gear_is_less_stable_than_the_adaptive(slope_deg: float, vy: float) -> None:
    adaptive = landing_case(slope_deg, vy, "adaptive", duration=1.5)
    conventional = landing_case(slope_deg, vy, "conventional", duration=1.5)
    roll_a = np.max(np.abs(adaptive.trajectory.roll_deg))
    roll_c = np.max(np.abs(conventional.trajectory.roll_deg))
    # (d_min cannot tell them apart here: while the roll is small its minimum is the side at
    # x = +-W, 0.2 m, which a roll about x does not move)
    assert roll_c > roll_a


@pytest.mark.xfail(
    strict=True,
    reason="the paper's conventional gear overturns in both landing cases (at 1.8 s and "
    "0.4 s); uavland's rocks (up to 5.7 and 11.5 deg) but stays up with the calibrated "
    "physics. Its flat-ground boundary is 2.535 m/s at mu_s = 2 and 2.505 m/s with the "
    "fuselage's centre of mass 0.2 m higher (docs/validation.rst). This test flips to passing "
    "if a calibration reproduces the overturns.",
)
@pytest.mark.parametrize(("slope_deg", "vy"), [(0.0, 1.5), (10.0, -0.2)])
def test_conventional_gear_overturns_in_the_paper_cases(slope_deg: float, vy: float) -> None:
    result = landing_case(slope_deg, vy, "conventional", duration=2.5)
    assert result.metrics["overturned"]
    assert math.isfinite(result.metrics["overturn_time_s"])
