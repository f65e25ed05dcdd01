"""Unit tests of a trajectory's data out: its typed arrays, columns, DataFrame, Parquet, CSV."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np
import pytest

import uavland as ul
from uavland.errors import ParameterError
from uavland.trajectory import Trajectory

pd = pytest.importorskip("pandas")

#: The summary CSV of earlier versions (scripts read it): its header, for 4 legs.
SUMMARY_HEADER = (
    ["time_s", "x_m", "y_m", "z_m", "roll_paper_deg", "vertical_velocity_paper_mps"]
    + [f"normal_force_{i}_n" for i in range(1, 5)]
    + [f"stroke_{i}_m" for i in range(1, 5)]
    + ["kinetic_j", "potential_j", "dissipated_j", "energy_balance_error_j"]
)
#: The summary CSV keeps 9 significant digits.
SUMMARY_RTOL = 1e-8


@pytest.fixture(scope="module")
def drop() -> ul.LandingResult:
    return ul.drop_test(None, ul.Step(step_height=0.05), vz=1.5, duration=0.3)


@pytest.fixture(scope="module")
def traj(drop: ul.LandingResult) -> Trajectory:
    return drop.trajectory


@pytest.fixture(scope="module")
def frame(traj: Trajectory) -> object:
    return traj.to_dataframe()


def test_time_q_v_are_typed_documented_properties(traj: Trajectory) -> None:
    names = dir(traj)
    for name in ("time", "q", "v", "com", "kinetic_energy", "potential_energy"):
        assert name in names
        prop = Trajectory.__dict__[name]
        assert isinstance(prop, property)
        assert "[" in (prop.__doc__ or ""), f"{name}: no unit in its docstring"
        assert prop.fget is not None and "return" in prop.fget.__annotations__
    assert traj.q.shape == (len(traj), 23) and traj.v.shape == (len(traj), 22)
    assert traj.time.shape == (len(traj),)
    for array in (traj.time, traj.q, traj.v):
        assert not array.flags.writeable


def test_coordinates_are_named_by_joint_with_units(traj: Trajectory) -> None:
    q_names, v_names = traj.q_names, traj.v_names
    assert len(q_names) == traj.q.shape[1] and len(v_names) == traj.v.shape[1]
    assert q_names[:7] == (
        "base_x_world_m",
        "base_y_world_m",
        "base_z_world_m",
        "base_qx",
        "base_qy",
        "base_qz",
        "base_qw",
    )
    assert v_names[:6] == tuple(
        [f"base_v{a}_body_mps" for a in "xyz"] + [f"base_w{a}_body_radps" for a in "xyz"]
    )
    joints = traj.meta["joint_names"]
    assert q_names[7:] == tuple(f"q_{j}_rad" for j in joints)
    assert v_names[6:] == tuple(f"v_{j}_radps" for j in joints)
    assert "q_leg1_knee_rad" in q_names


def test_the_frame_holds_the_full_state(traj: Trajectory, frame: object) -> None:
    df = frame
    assert len(df) == len(traj)
    assert list(df.columns) == list(traj.columns())
    assert df.columns.is_unique
    np.testing.assert_array_equal(df["time_s"], traj.time)
    np.testing.assert_array_equal(df[list(traj.q_names)].to_numpy(), traj.q)
    np.testing.assert_array_equal(df[list(traj.v_names)].to_numpy(), traj.v)
    for leg in range(1, 5):
        i = leg - 1
        np.testing.assert_array_equal(df[f"normal_force_leg{leg}_n"], traj.normal_force[:, i])
        np.testing.assert_array_equal(
            df[f"applied_normal_force_leg{leg}_n"], traj.applied_normal_force[:, i]
        )
        np.testing.assert_array_equal(df[f"penetration_leg{leg}_m"], traj.penetration[:, i])
        np.testing.assert_array_equal(df[f"contact_active_leg{leg}"], traj.contact_active[:, i])
        assert df[f"contact_active_leg{leg}"].dtype == bool
        for a, axis in enumerate("xyz"):
            np.testing.assert_array_equal(
                df[f"friction_force_{axis}_world_leg{leg}_n"], traj.friction_force[:, i, a]
            )
            np.testing.assert_array_equal(
                df[f"footpad_{axis}_world_leg{leg}_m"], traj.footpad_positions[:, i, a]
            )
        np.testing.assert_array_equal(df[f"slip_speed_leg{leg}_mps"], traj.slip_speed[:, i])
        np.testing.assert_array_equal(df[f"stroke_leg{leg}_m"], traj.stroke[:, i])
        np.testing.assert_array_equal(df[f"stroke_rate_leg{leg}_mps"], traj.stroke_rate[:, i])
        np.testing.assert_array_equal(df[f"absorber_force_leg{leg}_n"], traj.absorber_force[:, i])
        assert set(df[f"friction_mode_leg{leg}"]) <= {-1, 0, 1}
    for name, values in (
        ("kinetic_energy_j", traj.kinetic_energy),
        ("potential_energy_j", traj.potential_energy),
        ("dissipated_energy_j", traj.dissipated_energy),
        ("total_energy_j", traj.total_energy),
        ("energy_balance_error_j", traj.energy_balance_error),
        ("roll_paper_deg", traj.roll_deg),
        ("vertical_velocity_paper_mps", traj.vertical_velocity),
    ):
        np.testing.assert_array_equal(df[name], values)
    servos = traj.meta["servo_joints"]
    assert len(servos) == 12
    for j, name in enumerate(servos):
        np.testing.assert_array_equal(df[f"servo_torque_{name}_nm"], traj.servo_torque[:, j])
    assert df.attrs["meta"]["gear"] == "adaptive"


def test_the_stability_distance_column_is_the_scenarios(
    drop: ul.LandingResult, frame: object
) -> None:
    np.testing.assert_array_equal(frame["stability_distance_m"], drop.stability.d_min)


def test_parquet_round_trip(traj: Trajectory, frame: object, tmp_path: Path) -> None:
    pytest.importorskip("pyarrow")
    path = traj.to_parquet(tmp_path / "sub" / "drop.parquet")
    back = pd.read_parquet(path)
    pd.testing.assert_frame_equal(back, frame)
    assert back.attrs["meta"] == frame.attrs["meta"]


def test_full_csv_is_the_frame_exactly(traj: Trajectory, frame: object, tmp_path: Path) -> None:
    path = traj.to_csv(tmp_path / "full.csv", full=True)
    pd.testing.assert_frame_equal(pd.read_csv(path), frame)


def test_the_default_csv_is_the_summary_it_always_was(traj: Trajectory, tmp_path: Path) -> None:
    path = traj.to_csv(tmp_path / "summary.csv")
    with path.open() as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == SUMMARY_HEADER
    assert len(rows) == len(traj) + 1
    values = np.array(rows[1:], dtype=float)
    np.testing.assert_allclose(values[:, 6], traj.normal_force[:, 0], rtol=SUMMARY_RTOL)


def test_a_file_of_an_earlier_version_gets_the_same_names(traj: Trajectory, tmp_path: Path) -> None:
    path = traj.save(tmp_path / "drop.npz")
    loaded = Trajectory.load(path)
    old_meta = {
        k: v for k, v in loaded.meta.items() if k not in ("joints", "footpad_legs", "absorber_legs")
    }
    old = Trajectory(dict(loaded._a), old_meta)
    assert old.q_names == traj.q_names and old.v_names == traj.v_names
    assert list(old.columns()) == list(traj.columns())
    # nothing to go by: numbered coordinates
    anonymous = Trajectory(dict(loaded._a), {})
    assert anonymous.q_names[:2] == ("q_0", "q_1") and len(anonymous.v_names) == 22


def test_a_rigid_gear_has_no_absorber_or_servo_columns() -> None:
    case = ul.landing_case(0.0, 0.5, "conventional", duration=0.2)
    df = case.trajectory.to_dataframe()
    assert case.trajectory.q_names == (
        "base_x_world_m",
        "base_y_world_m",
        "base_z_world_m",
        "base_qx",
        "base_qy",
        "base_qz",
        "base_qw",
    )
    per_leg = ("stroke_", "absorber_force_", "servo_torque_", "servo_target_")
    assert not any(c.startswith(per_leg) for c in df.columns)
    assert "normal_force_leg4_n" in df.columns


def test_without_pandas_the_message_says_what_to_install(
    traj: Trajectory, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ParameterError, match=r"uavland\[data\]") as info:
        traj.to_dataframe()
    assert info.value.field == "pandas"
    # the CSV needs no pandas
    assert traj.to_csv(tmp_path / "full.csv", full=True).stat().st_size > 0


def test_without_pyarrow_parquet_says_what_to_install(
    traj: Trajectory, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    with pytest.raises(ParameterError, match=r"uavland\[data\]"):
        traj.to_parquet(tmp_path / "x.parquet")
    assert not (tmp_path / "x.parquet").exists()
