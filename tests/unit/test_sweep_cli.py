"""Unit tests of `uavland boundary` and `uavland envelope` (a few short real landings)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from uavland.cli import EXIT_BAD_INPUT, EXIT_OK, EXIT_UNSAFE, main

# At 10 deg the paper's UAV in uavland overturns between 3.0 and 3.3 m/s up the slope (see
# docs/boundary.rst); a 0.01 m/s search over that range is eight landings.
SMALL = ["--slopes", "10:10:1", "--vy-range", "3:3.3", "--resolution", "0.01", "--quiet"]


def _last_json(text: str) -> dict:
    return json.loads(text.strip().splitlines()[-1])


def _one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


def test_boundary_json_resume_and_outputs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = tmp_path / "results.sqlite"
    args = [*SMALL, "--executor", "inline", "--db", str(db)]
    extra = ["--csv", str(tmp_path / "b.csv"), "--envelope", str(tmp_path / "env.json")]
    assert main(["boundary", *args, *extra, "--json"]) == EXIT_OK
    out, err = capsys.readouterr()
    payload = _last_json(out)
    (b,) = payload["boundaries"]
    assert {"slope_deg", "vy_min_mps", "vy_max_mps", "transitions"} <= set(b)
    assert b["slope_deg"] == 10.0 and b["vy_min_mps"] is None  # vy = 0 is not in 3:3.3
    (t,) = b["transitions"]
    assert t["below"] == "stable" and t["above"] == "overturned"
    assert abs(t["vy_above_mps"] - t["vy_below_mps"] - 0.01) < 1e-9
    ran = payload["run"]["ran"]
    assert ran == b["evaluations"] and payload["run"]["reused"] == 0
    assert "ran" in err and "reused 0" in err
    assert (tmp_path / "b.csv").read_text().startswith("slope_deg,")
    # the rerun reuses everything and says so
    assert main(["boundary", *args]) == EXIT_OK
    out, _ = capsys.readouterr()
    assert f"reused {ran} stored results" in out and "ran 0 simulations" in out
    # envelope from the store, queried
    env = tmp_path / "built.json"
    assert main(["envelope", "build", "--db", str(db), "--out", str(env)]) == EXIT_OK
    capsys.readouterr()
    assert main(["envelope", "query", str(env), "--slope", "10", "--vy", "3.01", "--json"]) == 0
    q = _last_json(capsys.readouterr().out)
    assert q["safe"] is True and q["margin_mps"] > 0.0
    # UNSAFE is a verdict with its own exit status, for scripts to branch on
    assert (
        main(["envelope", "query", str(tmp_path / "env.json"), "--slope", "10", "--vy", "3.3"])
        == EXIT_UNSAFE
    )
    assert "UNSAFE" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "name"),
    [
        (["--slopes", "0:20:0"], "--slopes"),
        (["--slopes", "0:100:10"], "--slopes"),
        (["--slopes", "0", "--vy-range", "5:-5"], "--vy-range"),
        (["--slopes", "0", "--resolution", "-1"], "--resolution"),
        (["--slopes", "0", "--scan", "0.0001"], "--scan"),
        (["--slopes", "0", "--vz", "-1"], "--vz"),
        (["--slopes", "0", "--timeout", "0"], "--timeout"),
        (["--slopes", "0", "--workers", "0"], "--workers"),
        (["--slopes", "0", "--scheduler", "tcp://127.0.0.1:9"], "--scheduler"),
        (["--slopes", "0", "--samples", "3"], "--samples"),
        (["--slopes", "0", "--mode", "monte-carlo", "--uncertain", "mu_s=beta:1:2"], "--uncertain"),
        (
            ["--slopes", "0", "--mode", "monte-carlo", "--uncertain", "colour=uniform:0:1"],
            "--uncertain",
        ),
        (["--slopes", "0", "--mode", "monte-carlo"], "--uncertain"),
        (["--slopes", "0", "--db", "/nonexistent/dir/r.sqlite"], "--db"),
    ],
)
def test_boundary_bad_input_exits_2_with_one_line(
    extra: list[str], name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["boundary", "--executor", "inline", "--quiet", *extra]) == EXIT_BAD_INPUT
    line = _one_line_error(capsys.readouterr().err)
    assert line.startswith("uavland: error: ") and name in line


def test_a_negative_range_needs_no_equals_sign(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["--slopes", "10", "--vy-range", "-3.2:-3", "--resolution", "0.1", "--json"]
    assert main(["boundary", *args, "--executor", "inline", "--quiet"]) == EXIT_OK
    (b,) = _last_json(capsys.readouterr().out)["boundaries"]
    assert b["evaluations"] == 2 and b["outcomes"] == {"stable": 2}


def test_envelope_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert (
        main(["envelope", "query", str(tmp_path / "none.json"), "--slope", "1", "--vy", "0"]) == 2
    )
    assert "no such file" in _one_line_error(capsys.readouterr().err)
    assert main(["envelope", "build", "--db", str(tmp_path / "x.sqlite"), "--out", "e.json"]) == 2
    assert "--db" in _one_line_error(capsys.readouterr().err)
    assert main(["envelope"]) == 2


def test_grid_and_monte_carlo_modes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    common = ["--slopes", "10", "--vy-range", "3:3.5", "--executor", "inline", "--quiet"]
    assert main(["boundary", *common, "--mode", "grid", "--vy-step", "0.5", "--json"]) == 0
    grid = _last_json(capsys.readouterr().out)
    assert grid["outcomes"] == [["stable", "overturned"]]
    assert grid["boundaries"][0]["transitions"][0]["vy_below_mps"] == 3.0
    args = ["--mode", "monte-carlo", "--vy-step", "0.5", "--samples", "2", "--json"]
    unc = ["--uncertain", "mu_s=uniform:0.7:0.9", "--uncertain", "vz=normal:1.5:0.05:1.4:1.6"]
    assert main(["boundary", *common, *args, *unc, "--csv", str(tmp_path / "mc.csv")]) == 0
    mc = _last_json(capsys.readouterr().out)
    assert [c["n_valid"] for c in mc["cells"]] == [2, 2]
    assert 0.0 <= mc["cells"][0]["p_stable"] <= 1.0
    assert "boundaries" in mc and len(mc["samples"]) == 2
    assert (tmp_path / "mc.csv").read_text().startswith("slope_deg,vy_mps,p_stable")
