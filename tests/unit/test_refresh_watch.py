"""The run's compiled blocks that ask the effective-mass refreshes themselves (aba.advance_watched).

With sparse logging a block runs up to the next sample and stops at the first refresh that is
due; with logging at the refresh period the loop asks every refresh itself. Both must take the
same refreshes at the same steps, so the two runs' common samples are bit-identical.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import uavland as ul
from uavland.errors import StableStepWarning
from uavland.simulation import EFFECTIVE_MASS_REFRESH_S

DT = 1e-4
#: Logging at the refresh period: every block ends on a refresh boundary (the loop's path).
DENSE_HZ = 1.0 / EFFECTIVE_MASS_REFRESH_S
#: Logging every 0.1 s: 25 refresh boundaries inside each block (the compiled watch's path).
SPARSE_HZ = 10.0


@pytest.mark.parametrize(
    "terrain",
    [ul.Step(step_height=0.05), ul.Slope(angle_deg=10.0)],
    ids=["step", "slope"],
)
def test_sparse_logging_takes_the_same_refreshes_as_the_loop(terrain: ul.Terrain) -> None:
    runs = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StableStepWarning)
        for rate in (DENSE_HZ, SPARSE_HZ):
            runs[rate] = ul.drop_test(
                None, terrain, vz=1.5, vy=0.5, duration=0.8, dt=DT, log_rate=rate
            ).trajectory
    dense, sparse = runs[DENSE_HZ], runs[SPARSE_HZ]
    every = round(DENSE_HZ / SPARSE_HZ)
    assert len(sparse) > 5 and len(dense) == (len(sparse) - 1) * every + 1
    np.testing.assert_array_equal(sparse.time, dense.time[::every])
    # bit for bit: a refresh taken at another step would change the footpads' dynamics
    np.testing.assert_array_equal(sparse.q, dense.q[::every])
    np.testing.assert_array_equal(sparse.v, dense.v[::every])
    np.testing.assert_array_equal(sparse.peak_normal_force, dense.peak_normal_force)
