"""The boundary search on real landings: against a brute-force grid, against landing_case, and
bit-identical on every executor."""

from __future__ import annotations

import numpy as np
import pytest

from uavland.calibration import landing_is_stable
from uavland.physics import Physics
from uavland.sweep.boundary import stability_boundary
from uavland.sweep.envelope import LandingEnvelope
from uavland.sweep.executors import DaskExecutor, InlineExecutor, ProcessExecutor
from uavland.sweep.grid import stability_grid
from uavland.sweep.landing import simulate_landing
from uavland.sweep.options import SweepOptions
from uavland.sweep.progress import Progress
from uavland.sweep.runner import Runner
from uavland.sweep.tasks import LandingTask

# At 10 deg uavland's UAV overturns between 3.16 and 3.17 m/s up the slope (docs/boundary.rst).
SLOPE, LO, HI, RES = 10.0, 2.9, 3.4, 0.01


@pytest.fixture(scope="module")
def pool():
    with ProcessExecutor(2) as executor:
        yield executor


def test_search_agrees_with_a_brute_force_grid(pool) -> None:
    grid = stability_grid(
        slopes_deg=[SLOPE],
        vys_mps=np.arange(LO, HI + 1e-9, RES),
        options=SweepOptions(executor=pool, progress=False),
    )
    row = grid.outcomes[0]
    brute = [
        (grid.vys_mps[j], grid.vys_mps[j + 1])
        for j in range(len(row) - 1)
        if (row[j] == "stable") != (row[j + 1] == "stable")
    ]
    result = stability_boundary(
        slopes_deg=[SLOPE],
        vy_range=(LO, HI),
        resolution=RES,
        options=SweepOptions(executor=pool, progress=False),
    )
    b = result.boundaries[0]
    assert [(t.vy_below_mps, t.vy_above_mps) for t in b.transitions] == brute
    assert len(brute) == 1
    assert b.evaluations < len(row) / 4  # the search's point: far fewer landings
    # The early stops do not change the verdict: the bracket's ends with landing_case's own
    # full 2.2 s landing and its own criterion.
    t = b.transitions[0]
    physics = Physics.paper()
    assert landing_is_stable(None, SLOPE, t.vy_below_mps, physics)
    assert not landing_is_stable(None, SLOPE, t.vy_above_mps, physics)
    env = LandingEnvelope.from_boundary(result)
    assert env.is_safe(SLOPE, t.vy_below_mps) and not env.is_safe(SLOPE, t.vy_above_mps)


def _comparable(results: dict) -> dict:
    return {k: (r.outcome, r.message, r.metrics) for k, r in results.items()}


def test_same_inputs_give_bit_identical_outcomes_on_every_executor(pool) -> None:
    tasks = [
        LandingTask.create(s, v)
        for s, v in ((0.0, 0.0), (10.0, 3.01), (10.0, 3.05), (20.0, -1.0), (5.0, 4.0), (25.0, 0.0))
    ]
    reference = _comparable(Runner(InlineExecutor(), progress=Progress(False)).map(tasks))
    with ProcessExecutor(1) as one:
        assert _comparable(Runner(one, progress=Progress(False)).map(tasks)) == reference
    assert _comparable(Runner(pool, progress=Progress(False)).map(tasks)) == reference
    with DaskExecutor(workers=2, processes=True) as dask:
        assert dask.workers == 2
        assert _comparable(Runner(dask, progress=Progress(False)).map(tasks)) == reference
        # a failing task on a worker thread is recorded too, and the search goes on
        result = stability_boundary(
            slopes_deg=[0.0],
            vy_range=(-1.0, 1.0),
            function="uavland.sweep.synthetic:intervals",
            function_params={"raise_at": [0.5], "stable": [[-0.4, 0.7]]},
            options=SweepOptions(executor=dask, progress=False),
        )
        b = result.boundaries[0]
        assert dict(b.points)[0.5] == "error"
        # an error counts as not stable: the interval ends at the failed point's bracket
        assert (b.vy_min_mps, b.vy_max_mps) == (-0.4, 0.499)
        assert b.transitions[-1].above == "error"
        assert "dask" in result.settings["executor"]
    outcomes = [reference[t.key][0] for t in tasks]
    assert outcomes == [
        "stable",
        "stable",
        "overturned",
        "stable",
        "overturned",
        "beyond adaptation limit",
    ]


def test_an_excluded_point_simulated_shows_the_late_faster_touchdown() -> None:
    # 10 deg: the edge is -8.507 m/s; at -9.5 m/s the ground falls away at 1.675 m/s > 1.5
    outcome, m = simulate_landing(10.0, -9.5)
    assert m["excluded"] and m["lost_contact_at_start"]
    assert m["retouch_descent_speed_mps"] > 1.5
    _, inside = simulate_landing(10.0, -8.0, duration=0.2)
    assert not inside["excluded"] and not inside["lost_contact_at_start"]
