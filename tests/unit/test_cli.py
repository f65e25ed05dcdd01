"""Unit tests of uavland.cli: the info, urdf and adapt subcommands and their exit statuses."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from uavland import __version__
from uavland.cli import EXIT_BAD_INPUT, EXIT_OK, main
from uavland.vehicle.urdf import write_urdf

ROOT = Path(__file__).resolve().parents[2]
# Masses and positions printed with --json: the model's own floats (errors ~1e-14, see
# test_vehicle.py); 1e-9 as there.
JSON_TOL = 1e-9
# Depth changes of a 0.05 m step, printed by `adapt --json`: step / 2 from a few operations on
# heights of ~0.1 m, so a few ulp; 1e-12 m as in test_gear.py.
DEPTH_TOL = 1e-12
INFO_KEYS = {"total_mass_kg", "nq", "nv", "legs", "footpad_positions_body_m", "joint_names"}
TABLE_1_ROWS = [
    "Fuselage",
    "Hip arm",
    "Femur arm",
    "Tibia arm",
    "Metatarsus arm",
    "Shock absorber",
    "Footpad",
    "Motor",
]


def _last_json(text: str) -> dict:
    return json.loads(text.strip().splitlines()[-1])


def _one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {lines!r}"
    assert lines[0].startswith("uavland: ")
    return lines[0]


# ------------------------------------------------------------------------------------------
# info
# ------------------------------------------------------------------------------------------


def test_info_prints_the_mass_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info"]) == EXIT_OK
    out, err = capsys.readouterr()
    assert err == ""
    assert __version__ in out
    lines = out.splitlines()
    for component in TABLE_1_ROWS:
        assert any(line.startswith(component) for line in lines), component
    motor = next(line for line in lines if line.startswith("Motor"))
    assert motor.split()[1:] == ["12", "0.9", "10.8"]
    total = next(line for line in lines if line.startswith("Total"))
    assert total.split() == ["Total", "32.8"]
    assert "nq = 23, nv = 22" in out


def test_info_conventional(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info", "--gear", "conventional"]) == EXIT_OK
    out, _ = capsys.readouterr()
    assert "conventional gear" in out
    assert "nq = 7, nv = 6" in out


@pytest.mark.parametrize("gear", ["adaptive", "conventional"])
def test_info_json(capsys: pytest.CaptureFixture[str], gear: str) -> None:
    assert main(["info", "--gear", gear, "--json"]) == EXIT_OK
    out, err = capsys.readouterr()
    assert err == ""
    info = _last_json(out)
    assert INFO_KEYS <= set(info)
    assert info["total_mass_kg"] == pytest.approx(32.8, abs=JSON_TOL)
    assert info["legs"] == 4
    assert (info["nq"], info["nv"]) == ((23, 22) if gear == "adaptive" else (7, 6))
    assert len(info["joint_names"]) == (16 if gear == "adaptive" else 0)
    soles = info["footpad_positions_body_m"]
    assert len(soles) == 4 and all(len(s) == 3 for s in soles)
    # Paper axes: Z_b points down, so the soles are at +H.
    assert all(s[2] == pytest.approx(0.4, abs=JSON_TOL) for s in soles)


def test_info_of_a_urdf(capsys: pytest.CaptureFixture[str]) -> None:
    frames = ",".join(f"leg{leg}_footpad_contact" for leg in range(1, 5))
    argv = ["info", "--urdf", str(ROOT / "urdf/conventional.urdf"), "--contact-frames", frames]
    assert main([*argv, "--contact-radius", "0.03", "--json"]) == EXIT_OK
    info = _last_json(capsys.readouterr().out)
    assert info["total_mass_kg"] == pytest.approx(32.8, abs=JSON_TOL)
    assert info["footpad_radius_m"] == [0.03] * 4


def test_info_urdf_without_frames_is_bad_input(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info", "--urdf", str(ROOT / "urdf/uav.urdf")]) == EXIT_BAD_INPUT
    assert "--contact-frames" in _one_line_error(capsys.readouterr().err)


def test_info_of_a_missing_urdf_is_bad_input(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    argv = ["info", "--urdf", str(tmp_path / "none.urdf"), "--contact-frames", "a"]
    assert main(argv) == EXIT_BAD_INPUT
    assert "none.urdf" in _one_line_error(capsys.readouterr().err)


# ------------------------------------------------------------------------------------------
# urdf
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("gear", [None, "adaptive", "conventional"])
def test_urdf_writes_the_writers_output(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, gear: str | None
) -> None:
    out = tmp_path / "out" / "robot.urdf"
    argv = ["urdf", "--out", str(out)] + ([] if gear is None else ["--gear", gear])
    assert main(argv) == EXIT_OK
    assert out.read_text() == write_urdf(gear=gear or "adaptive")  # type: ignore[arg-type]
    assert str(out) in capsys.readouterr().out


def test_urdf_needs_out(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["urdf"])
    assert info.value.code == EXIT_BAD_INPUT
    assert "--out" in _one_line_error(capsys.readouterr().err)


# ------------------------------------------------------------------------------------------
# adapt
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("terrain", ["flat", "step:0.05", "slope:10", "compound:0.05:10"])
def test_adapt_prints_each_leg(capsys: pytest.CaptureFixture[str], terrain: str) -> None:
    assert main(["adapt", "--terrain", terrain]) == EXIT_OK
    out, err = capsys.readouterr()
    assert err == ""
    for leg in range(1, 5):
        assert f"leg {leg}: H" in out


def test_adapt_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["adapt", "--terrain", "step:0.05", "--at", "0.1,-0.05", "--json"]) == EXIT_OK
    result = _last_json(capsys.readouterr().out)
    assert result["touchdown_xy_m"] == [0.1, -0.05]
    assert result["depth_changes_m"] == pytest.approx([0.025, 0.025, -0.025, -0.025], abs=DEPTH_TOL)
    assert len(result["joint_targets_deg"]) == 4


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["adapt", "--terrain", "slope:21"], ["leg 1", "20 deg"]),
        (["adapt", "--terrain", "step:0.25"], ["leg", "0.1 m"]),
        (["adapt", "--terrain", "bogus"], ["terrain", "'bogus'"]),
        (["adapt", "--terrain", "slope:abc"], ["terrain", "'abc'"]),
        (["adapt", "--terrain", "slope:95"], ["terrain", "angle_deg"]),
        (["adapt", "--at", "nan,0"], ["--at", "'nan,0'"]),
        (["adapt", "--at", "1,2,3"], ["--at"]),
    ],
    ids=["slope-21", "step-0.25", "unknown-terrain", "bad-number", "bad-angle", "nan-at", "3-at"],
)
def test_bad_input_returns_2_with_one_line(
    capsys: pytest.CaptureFixture[str], argv: list[str], names: list[str]
) -> None:
    assert main(argv) == EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    line = _one_line_error(err)
    assert line.startswith("uavland: error: ")
    for name in names:
        assert name in line
    assert out == ""


# ------------------------------------------------------------------------------------------
# The parser
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "argv",
    [["frobnicate"], ["info", "--bogus"], ["urdf", "--out", "x", "--gear", "tripod"]],
    ids=["unknown-subcommand", "unknown-option", "bad-choice"],
)
def test_usage_errors_exit_2(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == EXIT_BAD_INPUT
    _one_line_error(capsys.readouterr().err)


def test_no_subcommand_prints_help_and_returns_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == EXIT_BAD_INPUT
    assert "info" in capsys.readouterr().out


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert __version__ in capsys.readouterr().out


# ------------------------------------------------------------------------------------------
# drop
DROP_KEYS = {
    "overturned",
    "overturn_time_s",
    "touchdown_time_s",
    "peak_normal_force_n",
    "peak_normal_force_time_s",
    "min_vertical_velocity_mps",
    "steady_roll_deg",
    "steady_stroke_m",
    "steady_total_normal_force_n",
    "min_stability_distance_m",
    "energy_balance_error_j",
    "steps",
    "wall_time_s",
}


def test_drop_json_holds_the_contract(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    plot = tmp_path / "fig7.png"
    save = tmp_path / "run.npz"
    argv = ["drop", "--terrain", "step:0.05", "--duration", "0.3", "--json"]
    assert main([*argv, "--plot", str(plot), "--save", str(save)]) == EXIT_OK
    payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert DROP_KEYS <= set(payload)
    assert len(payload["peak_normal_force_n"]) == 4
    assert payload["overturned"] is False and payload["overturn_time_s"] is None
    assert plot.stat().st_size > 10_000 and save.is_file()


@pytest.mark.parametrize(
    ("option", "value"), [("--vz", "-1"), ("--dt", "0"), ("--duration", "nan"), ("--terrain", "x")]
)
def test_drop_rejects_bad_input(
    capsys: pytest.CaptureFixture[str], option: str, value: str
) -> None:
    assert main(["drop", option, value]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and ("error" in err)


def test_warmup_loads_a_compiled_engine(capsys: pytest.CaptureFixture[str]) -> None:
    # the engine is compiled already in a test run (by `make install` or earlier tests)
    assert main(["warmup", "--json"]) == EXIT_OK
    payload = _last_json(capsys.readouterr().out)
    assert payload["cold"] is False
    assert payload["wall_time_s"] >= 0.0
