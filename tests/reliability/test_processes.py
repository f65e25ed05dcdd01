"""Worker processes end with their driver, however the driver ends.

Each test starts a real ``uavland`` command with two worker processes in a session of its own
(so that every process it creates shares one process group, found by that group's id),
ends the driver by PID the way a user or a batch system would, and requires that no process
of the group is left :data:`GONE_WITHIN_S` later and that the driver's stdout pipe is closed
(a ``uavland ... | cat`` pipeline ends). A ``finally`` kills whatever is left.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

#: The guarantee: no uavland process is left this long after its driver is gone [s]. The
#: workers watch their driver through a pidfd and end at once; the forkserver and the
#: resource tracker end when the workers' pipes close.
GONE_WITHIN_S = 5.0
#: Time allowed for the driver to start its workers (imports, forkserver, warm-up) [s],
#: generous for a loaded 2-core machine.
START_WITHIN_S = 90.0
#: Processes of a running process-pool command: driver, resource tracker, forkserver, and
#: the two workers.
POOL_PROCESSES = 5

COMMAND = [sys.executable, "-m", "uavland"]
BOUNDARY = ["boundary", "--slopes", "0:10:5", "--resolution", "0.1", "--workers", "2"]
SENSITIVITY = ["sensitivity", "--vary", "friction.mu_s=0.7,0.8,0.9", "--workers", "2"]


def _group(pgid: int) -> list[int]:
    """Live (not zombie) processes of a process group."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        # Fields after the command (which may hold spaces) in parentheses: state, ppid, pgrp.
        state, _ppid, group = stat.rsplit(")", 1)[1].split()[:3]
        if int(group) == pgid and state != "Z":
            pids.append(int(entry.name))
    return pids


def _start(args: list[str], cwd: Path, processes: int = POOL_PROCESSES) -> subprocess.Popen[bytes]:
    proc = subprocess.Popen(
        COMMAND + args,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    deadline = time.monotonic() + START_WITHIN_S
    while len(_group(proc.pid)) < processes:
        if proc.poll() is not None or time.monotonic() > deadline:
            _, err = proc.communicate(timeout=10)
            pytest.fail(f"the workers did not start: {err.decode()[-2000:]}")
        time.sleep(0.2)
    return proc


def _ended(proc: subprocess.Popen[bytes]) -> tuple[int, str, float]:
    """Wait for the pipes to close and the group to empty; exit status, stderr, seconds."""
    start = time.monotonic()
    _out, err = proc.communicate(timeout=GONE_WITHIN_S)  # EOF: no process holds the pipes
    while _group(proc.pid):
        assert time.monotonic() - start < GONE_WITHIN_S, f"left behind: {_group(proc.pid)}"
        time.sleep(0.1)
    return proc.returncode, err.decode(), time.monotonic() - start


@pytest.mark.parametrize(
    ("sig", "status", "message"),
    [
        (signal.SIGTERM, 128 + signal.SIGTERM, "interrupted by SIGTERM"),
        (signal.SIGHUP, 128 + signal.SIGHUP, "interrupted by SIGHUP"),
        (signal.SIGINT, 130, "interrupted"),
        (signal.SIGKILL, -signal.SIGKILL, None),
    ],
    ids=["SIGTERM", "SIGHUP", "SIGINT", "SIGKILL"],
)
def test_boundary_workers_end_with_their_driver(
    tmp_path: Path, sig: signal.Signals, status: int, message: str | None
) -> None:
    proc = _start([*BOUNDARY, "--db", "s.sqlite"], tmp_path)
    try:
        os.kill(proc.pid, sig)
        code, err, _ = _ended(proc)
        assert code == status, err
        if message is not None:
            # Handled like Ctrl-C: one line, the store named for the resume, no traceback.
            assert message in err and "rerun the same command to resume" in err, err
            assert "Traceback" not in err, err
    finally:
        _kill_group(proc.pid)


def test_sensitivity_workers_end_with_their_driver(tmp_path: Path) -> None:
    proc = _start(SENSITIVITY, tmp_path)
    try:
        os.kill(proc.pid, signal.SIGKILL)
        code, _err, _ = _ended(proc)
        assert code == -signal.SIGKILL
    finally:
        _kill_group(proc.pid)


def test_sensitivity_sigterm_is_an_interruption(tmp_path: Path) -> None:
    proc = _start(SENSITIVITY, tmp_path)
    try:
        os.kill(proc.pid, signal.SIGTERM)
        code, err, _ = _ended(proc)
        assert code == 128 + signal.SIGTERM, err
        assert "interrupted by SIGTERM" in err and "Traceback" not in err, err
    finally:
        _kill_group(proc.pid)


def test_dask_local_cluster_workers_end_with_their_driver(tmp_path: Path) -> None:
    pytest.importorskip("dask.distributed")
    # driver, resource tracker and the two worker processes of the LocalCluster
    proc = _start([*BOUNDARY, "--executor", "dask"], tmp_path, processes=4)
    try:
        os.kill(proc.pid, signal.SIGKILL)
        code, _err, _ = _ended(proc)
        assert code == -signal.SIGKILL
    finally:
        _kill_group(proc.pid)


def _kill_group(pgid: int) -> None:
    try:
        os.killpg(pgid, signal.SIGKILL)
    except ProcessLookupError:
        pass
