"""The command line's contract: exit statuses, outputs checked first, limits, no tracebacks.

Exit statuses (uavland._status, docs/cli.rst): 0 success, 1 failed work, 2 bad input, 3 an
UNSAFE envelope verdict, 128 + signal when interrupted. Each case runs ``uavland.cli.main``
in this process; where the point is that no work starts, the work is replaced by a function
that fails the test if it is called.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from uavland import calibration, cli, scenarios
from uavland.calibration import CalibrationResult
from uavland.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, main
from uavland.physics import Physics
from uavland.sweep import boundary as boundary_mod
from uavland.sweep import landing as landing_mod

COMMAND = [sys.executable, "-m", "uavland"]


def _no_work(*args: Any, **kwargs: Any) -> Any:
    pytest.fail("the work started although its input was refused")


@pytest.fixture
def no_drop(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(scenarios, "drop_test", _no_work)


@pytest.fixture
def no_sweep(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(boundary_mod, "stability_boundary", _no_work)


def _status(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err, err
    return code, out, err


# ---------------------------------------------------------------- outputs checked first
@pytest.mark.parametrize(
    ("option", "name", "reason"),
    [
        ("--plot", "x.xyz", "must end in one of"),
        ("--save", "x.csv", "must end in one of .npz"),
        ("--html", "x.png", "must end in one of .html"),
        ("--save", "a_file/x.npz", "is a file"),
        ("--plot", "folder.png", "is a folder"),
    ],
)
def test_drop_refuses_an_unwritable_output_before_simulating(
    tmp_path: Path,
    no_drop: None,
    capsys: pytest.CaptureFixture[str],
    option: str,
    name: str,
    reason: str,
) -> None:
    (tmp_path / "a_file").write_text("")
    (tmp_path / "folder.png").mkdir()
    code, _, err = _status(["drop", option, str(tmp_path / name)], capsys)
    assert code == EXIT_BAD_INPUT
    assert option in err and reason in err, err


@pytest.mark.parametrize(
    ("option", "name", "reason"),
    [
        ("--plot", "b.xyz", "must end in one of"),
        ("--envelope", "e.txt", "must end in one of .json"),
        ("--csv", "a_file/b.csv", "is a file"),
    ],
)
def test_boundary_refuses_an_unwritable_output_before_sweeping(
    tmp_path: Path,
    no_sweep: None,
    capsys: pytest.CaptureFixture[str],
    option: str,
    name: str,
    reason: str,
) -> None:
    (tmp_path / "a_file").write_text("")
    code, _, err = _status(["boundary", "--slopes", "0", option, str(tmp_path / name)], capsys)
    assert code == EXIT_BAD_INPUT
    assert option in err and reason in err, err


def test_an_existing_output_file_is_checked_without_being_changed(tmp_path: Path) -> None:
    from uavland._outputs import check_output

    path = tmp_path / "kept.csv"
    path.write_text("data")
    before = path.stat().st_mtime_ns
    assert check_output(path, "--csv") == path
    assert path.read_text() == "data" and path.stat().st_mtime_ns == before
    # a new file in folders still to be made: the check creates nothing
    deep = tmp_path / "new" / "deeper" / "out.csv"
    check_output(deep, "--csv")
    assert not (tmp_path / "new").exists()


def test_a_sweep_prints_its_table_before_a_failing_optional_output(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # The plot fails after the sweep (a full disk, say): the table is already on stdout.
    from uavland.sweep.boundary import BoundaryResult

    def broken_plot(self: Any, path: Any, **kwargs: Any) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(BoundaryResult, "plot", broken_plot)
    argv = ["boundary", "--slopes", "0", "--vy-range", "0:0.5", "--resolution", "0.25"]
    argv += ["--scan", "0.25", "--executor", "inline", "--quiet"]
    with pytest.raises(OSError):
        main([*argv, "--plot", str(tmp_path / "b.png")])
    out, _ = capsys.readouterr()
    assert out.startswith(" slope") and "+0.500" in out, out


# ---------------------------------------------------------------- failed work is exit 1
def test_calibrate_json_exits_1_when_the_fit_does_not_converge(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def not_converged(**kwargs: Any) -> CalibrationResult:
        return CalibrationResult(
            physics=Physics.paper(), fitted={}, figures={}, residuals={}, converged=False
        )

    monkeypatch.setattr(calibration, "calibrate", not_converged)
    assert _status(["calibrate", "--json"], capsys)[0] == EXIT_FAILED
    assert _status(["calibrate"], capsys)[0] == EXIT_FAILED


def test_a_sweep_with_errored_tasks_exits_1_with_a_count(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def broken(*args: Any, **kwargs: Any) -> Any:
        raise RuntimeError("a fault of the landing code")

    monkeypatch.setattr(landing_mod, "simulate_landing", broken)
    monkeypatch.setattr("uavland.sweep.tasks.classify", broken)
    argv = ["boundary", "--slopes", "0", "--vy-range", "0:0.5", "--resolution", "0.25"]
    code, _, err = _status([*argv, "--scan", "0.25", "--executor", "inline", "--quiet"], capsys)
    assert code == EXIT_FAILED
    assert "uavland: failed: 3 error of 3 tasks" in err, err


# ---------------------------------------------------------------- limits before allocation
@pytest.mark.parametrize(
    ("argv", "figure"),
    [
        (["drop", "--duration", "1e9"], "1e+13 steps"),
        (["drop", "--duration", "1e5"], "GiB of memory"),
        (["boundary", "--slopes", "0", "--duration", "1e9"], "1e+13 steps"),
        (["boundary", "--slopes", "0:20:0.001", "--mode", "grid", "--vy-step", "0.001"], "6e+08"),
        (
            ["boundary", "--slopes", "0", "--mode", "monte-carlo", "--samples", "100000000"]
            + ["--uncertain", "friction.mu_s=uniform:0.7:0.9"],
            "3.1e+09 landings",
        ),
        (["boundary", "--slopes", "0:20:1e-7"], "200000001 slopes"),
    ],
    ids=["drop-steps", "drop-memory", "sweep-steps", "grid-size", "monte-carlo-size", "slopes"],
)
def test_an_absurd_run_is_refused_with_its_figure(
    argv: list[str], figure: str, capsys: pytest.CaptureFixture[str]
) -> None:
    start = time.perf_counter()
    code, _, err = _status(argv, capsys)
    assert code == EXIT_BAD_INPUT and figure in err, err
    # Refused before any allocation or simulation: at once. The bound is loose (a loaded
    # machine); the refused work would take days or terabytes.
    assert time.perf_counter() - start < 10.0


# ---------------------------------------------------------------- no tracebacks
def test_a_scheduler_address_without_a_port_is_bad_input(
    capsys: pytest.CaptureFixture[str],
) -> None:
    pytest.importorskip("dask.distributed")
    argv = ["boundary", "--slopes", "0", "--executor", "dask", "--scheduler", "garbage"]
    code, _, err = _status(argv, capsys)
    assert code == EXIT_BAD_INPUT and "--scheduler" in err and "garbage" in err


def test_a_slope_out_of_range_says_why(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _status(["boundary", "--slopes", "5,95"], capsys)
    assert code == EXIT_BAD_INPUT and "[0, 90)" in err and "95" in err, err


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (bytes(range(256)) * 8, "not text"),
        (b'{"a": 1}', "landing-envelope"),
        (b"[1, 2", "is not JSON"),
    ],
    ids=["binary", "foreign-json", "broken-json"],
)
def test_envelope_query_on_a_file_that_is_no_envelope(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: bytes, reason: str
) -> None:
    path = tmp_path / "e.json"
    path.write_bytes(content)
    code, _, err = _status(["envelope", "query", str(path), "--slope", "1", "--vy", "1"], capsys)
    assert code == EXIT_BAD_INPUT and reason in err, err


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    path = tmp_path_factory.mktemp("traj") / "t.npz"
    assert main(["drop", "--duration", "0.01", "--save", str(path), "--json"]) == EXIT_OK
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        ("no-rows", "holds no samples"),
        ("truncated-q", "q has 5 samples"),
        ("nan-q", "q is not finite at sample 3"),
    ],
)
def test_a_damaged_trajectory_is_refused_without_writing_a_page(
    tmp_path: Path,
    saved: dict[str, np.ndarray],
    capsys: pytest.CaptureFixture[str],
    damage: str,
    reason: str,
) -> None:
    pytest.importorskip("meshcat")
    arrays = dict(saved)
    n = len(arrays["time"])
    if damage == "no-rows":
        arrays = {k: (v[:0] if v.ndim and len(v) == n else v) for k, v in arrays.items()}
    elif damage == "truncated-q":
        arrays["q"] = arrays["q"][:5]
    else:
        arrays["q"] = arrays["q"].copy()
        arrays["q"][3, 2] = np.nan
    path = tmp_path / f"{damage}.npz"
    np.savez(path, **arrays)
    code, _, err = _status(["replay", str(path)], capsys)
    assert code == EXIT_BAD_INPUT and reason in err, err
    assert not path.with_suffix(".html").exists()


def test_ctrl_c_during_a_drop_is_exit_130_in_one_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def interrupted(*args: Any, **kwargs: Any) -> Any:
        raise KeyboardInterrupt

    monkeypatch.setattr(scenarios, "drop_test", interrupted)
    code, _, err = _status(["drop"], capsys)
    assert code == 130 and err == "uavland: interrupted\n"


def test_sigterm_during_a_drop_is_exit_143_in_one_line() -> None:
    proc = subprocess.Popen(
        [*COMMAND, "drop", "--duration", "300"],  # minutes of work: it is still running
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        time.sleep(3.0)  # past the imports, into the simulation
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 128 + signal.SIGTERM, err
        assert err.decode().strip().endswith("uavland: interrupted by SIGTERM"), err
    finally:
        proc.kill()


def test_a_closed_stdout_ends_without_a_traceback() -> None:
    # The reader of a pipeline went away before uavland wrote (``uavland info | true``).
    proc = subprocess.Popen(
        [*COMMAND, "info"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=None
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=60)
    assert proc.returncode == EXIT_FAILED and "Traceback" not in err, err
    assert "Exception ignored" not in err, err


def test_the_exit_statuses_are_one_source() -> None:
    from uavland import _status
    from uavland.cli import sweep as sweep_cli

    assert cli.EXIT_OK is _status.EXIT_OK and sweep_cli.EXIT_OK is _status.EXIT_OK
    assert len({_status.EXIT_OK, _status.EXIT_FAILED, _status.EXIT_BAD_INPUT}) == 3
    assert _status.EXIT_UNSAFE not in (0, 1, 2) and _status.EXIT_INTERRUPTED == 130
