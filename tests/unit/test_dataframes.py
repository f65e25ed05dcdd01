"""Unit tests of the sweeps' and the sensitivity's DataFrames (cheap analytic maps)."""

from __future__ import annotations

import io
import math
import sys

import numpy as np
import pytest

from uavland.errors import ParameterError
from uavland.sensitivity import SensitivityRow, sensitivity_dataframe
from uavland.sweep.boundary import BoundaryResult, stability_boundary
from uavland.sweep.grid import stability_grid
from uavland.sweep.montecarlo import ProbabilityMap
from uavland.sweep.options import SweepOptions

pd = pytest.importorskip("pandas")

SYNTHETIC = {
    "function": "uavland.sweep.synthetic:paper_like",
    "options": SweepOptions(executor="inline", progress=False),
}


@pytest.fixture(scope="module")
def table() -> BoundaryResult:
    return stability_boundary(slopes_deg=[0.0, 10.0, 20.0], **SYNTHETIC)


def test_a_boundary_table_frame_is_its_csv(table: BoundaryResult) -> None:
    df = table.to_dataframe()
    rows = table.table_rows()
    assert len(df) == len(table.boundaries) == 3
    assert list(df.columns) == list(rows[0])
    for i, b in enumerate(table.boundaries):
        assert df["slope_deg"][i] == b.slope_deg
        assert df["vy_max_mps"][i] == b.vy_max_mps and df["vy_min_mps"][i] == b.vy_min_mps
        assert df["transitions"][i] == len(b.transitions)
    assert math.isnan(df["excluded_below_mps"][0])  # flat ground: no excluded region
    assert df.attrs["settings"] == table.settings
    # the numbers are the CSV's
    numbers = ["slope_deg", "vy_min_mps", "vy_max_mps", "excluded_below_mps", "evaluations"]
    from_csv = pd.read_csv(io.StringIO(table.to_csv()))
    pd.testing.assert_frame_equal(df[numbers], from_csv[numbers], check_dtype=False)


def test_a_boundary_tables_points_and_transitions(table: BoundaryResult) -> None:
    points = table.to_dataframe("points")
    assert len(points) == sum(b.evaluations for b in table.boundaries)
    assert list(points.columns) == ["slope_deg", "vy_mps", "outcome"]
    at10 = points[points["slope_deg"] == 10.0]
    assert list(zip(at10["vy_mps"], at10["outcome"], strict=True)) == list(table.at(10.0).points)
    transitions = table.to_dataframe("transitions")
    assert len(transitions) == sum(len(b.transitions) for b in table.boundaries)
    first = table.boundaries[0].transitions[0]
    assert transitions.iloc[0]["vy_below_mps"] == first.vy_below_mps
    assert transitions.iloc[0]["above"] == first.above
    with pytest.raises(ParameterError) as info:
        table.to_dataframe("cells")
    assert info.value.field == "what"


def test_a_grid_frame_has_a_row_per_cell() -> None:
    grid = stability_grid(slopes_deg=[0.0, 10.0], vys_mps=[-12.0, -1.0, 1.0, 2.0], **SYNTHETIC)
    df = grid.to_dataframe()
    assert len(df) == 8 and list(df.columns) == ["slope_deg", "vy_mps", "outcome"]
    np.testing.assert_array_equal(
        df["outcome"].to_numpy().reshape(2, 4), grid.outcome_array().astype(str)
    )
    assert df.attrs["settings"] == grid.settings


def test_a_probability_map_frame_has_a_row_per_cell() -> None:
    n_valid = np.array([[4, 0]])
    pmap = ProbabilityMap(
        slopes_deg=(5.0,),
        vys_mps=(1.0, 2.0),
        samples=({"mu_s": 0.8},) * 4,
        n_stable=np.array([[3, 0]]),
        n_valid=n_valid,
        n_excluded=np.array([[0, 4]]),
        n_failed=np.zeros_like(n_valid),
        settings={"samples": 4},
    )
    df = pmap.to_dataframe()
    assert len(df) == 2
    assert df["p_stable"][0] == 0.75 and math.isnan(df["p_stable"][1])
    assert df["p_stable"].dtype == float and df["ci95_low"].dtype == float
    assert df["n_excluded"].tolist() == [0, 4]
    assert df.attrs["samples"] == [{"mu_s": 0.8}] * 4


def test_sensitivity_rows_to_a_frame() -> None:
    rows = [
        SensitivityRow(None, None, 2.5, {}, 1.0),
        SensitivityRow("friction.mu_s", 2.0, None, {"friction.mu_m": 1.5}, 2.0),
        SensitivityRow("absorber.damping", 100.0, 3.25, {}, 3.0),
    ]
    df = sensitivity_dataframe(rows)
    assert list(df.columns) == [
        "parameter",
        "value",
        "boundary_mps",
        "wall_time_s",
        "adjusted_friction.mu_m",
    ]
    assert df["parameter"].tolist()[1:] == ["friction.mu_s", "absorber.damping"]
    assert df["parameter"].isna()[0]
    assert math.isnan(df["value"][0]) and math.isnan(df["boundary_mps"][1])
    assert df["boundary_mps"][2] == 3.25 and df["adjusted_friction.mu_m"][1] == 1.5
    assert math.isnan(df["adjusted_friction.mu_m"][0])
    assert len(sensitivity_dataframe([])) == 0


def test_without_pandas_every_frame_says_what_to_install(
    table: BoundaryResult, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)
    for make in (table.to_dataframe, lambda: sensitivity_dataframe([])):
        with pytest.raises(ParameterError, match=r"pip install 'uavland\[data\]'"):
            make()
