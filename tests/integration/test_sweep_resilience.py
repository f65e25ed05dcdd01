"""The sweep survives its failures: raises, divergences, hangs, dead workers, a killed driver."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from uavland.sweep.executors import ProcessExecutor
from uavland.sweep.progress import Progress
from uavland.sweep.runner import Runner
from uavland.sweep.store import ResultStore
from uavland.sweep.tasks import FunctionTask

SYNTH = "uavland.sweep.synthetic:intervals"


@pytest.fixture(scope="module")
def pool():
    with ProcessExecutor(2) as executor:
        yield executor


def _tasks(**params) -> list[FunctionTask]:
    return [FunctionTask.create(SYNTH, 0.0, 0.25 * i, **params) for i in range(8)]


def test_raise_diverge_and_hang_are_recorded_and_the_sweep_goes_on(pool, tmp_path: Path) -> None:
    tasks = _tasks(raise_at=[0.25], diverge_at=[0.5], hang_at=[0.75])
    with ResultStore(tmp_path / "r.sqlite") as store:
        runner = Runner(pool, store, timeout=1.0, progress=Progress(False))
        start = time.perf_counter()
        out = runner.map(tasks)
        assert time.perf_counter() - start < 20.0
        outcomes = [out[t.key].outcome for t in tasks]
        assert outcomes[:4] == ["stable", "error", "diverged", "timeout"]
        assert outcomes[4:] == ["stable", "stable", "stable", "overturned"]
        counts = {"stable": 4, "error": 1, "diverged": 1, "timeout": 1, "overturned": 1}
        assert store.outcome_counts() == counts
        assert "RuntimeError" in store.get(tasks[1].key).message


def test_a_hang_the_worker_cannot_cut_is_ended_by_the_backstop(pool) -> None:
    tasks = _tasks(hang_hard_at=[0.5])
    runner = Runner(pool, timeout=0.5, grace=1.0, progress=Progress(False))
    out = runner.map(tasks)
    assert out[tasks[2].key].outcome == "timeout"
    assert "no answer from the worker" in out[tasks[2].key].message
    assert all(
        out[t.key].outcome in ("stable", "overturned") for i, t in enumerate(tasks) if i != 2
    )
    assert runner.stats.worker_deaths == 1


def test_a_dead_worker_is_replaced_and_its_task_recorded(pool) -> None:
    # every task takes 0.1 s, so others are in flight on the other worker when it dies
    tasks = _tasks(die_at=[1.0], delay=0.1)
    runner = Runner(pool, progress=Progress(False))
    out = runner.map(tasks)
    assert out[tasks[4].key].outcome == "error"
    assert "died 2 times" in out[tasks[4].key].message
    assert runner.stats.worker_deaths == 2
    # the tasks lost with it were rerun one at a time: each has its own answer
    outcomes = [out[t.key].outcome for i, t in enumerate(tasks) if i != 4]
    assert outcomes == ["stable"] * 6 + ["overturned"]


DRIVER = """
import sys
from uavland.sweep.boundary import stability_boundary
from uavland.sweep.options import SweepOptions

if __name__ == "__main__":
    result = stability_boundary(
        slopes_deg=[0.0, 2.0, 4.0, 6.0],
        vy_range=(-3.0, 3.0),
        resolution=0.01,
        function="uavland.sweep.synthetic:intervals",
        function_params={"stable": [[-1.234, 1.5], [2.0, 2.6]], "tilt": 0.05, "delay": 0.02},
        options=SweepOptions(workers=2, db=sys.argv[1], progress=False),
    )
    print(result.to_json())
"""


def _table(text: str) -> list:
    return json.loads(text)["boundaries"]


def test_a_killed_driver_resumes_to_the_same_table(tmp_path: Path) -> None:
    script = tmp_path / "driver.py"
    script.write_text(DRIVER)
    env = {**os.environ, "CI": "true"}
    # uninterrupted
    full_db = tmp_path / "full.sqlite"
    done = subprocess.run(
        [sys.executable, str(script), str(full_db)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    # interrupted: SIGKILL the driver once it has recorded some results
    db = tmp_path / "killed.sqlite"
    proc = subprocess.Popen(
        [sys.executable, str(script), str(db)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60.0
        rows = 0
        while time.monotonic() < deadline and proc.poll() is None:
            if db.exists():
                try:
                    with ResultStore(db) as store:
                        rows = len(store)
                except Exception:  # noqa: BLE001 - the file may be mid-creation
                    rows = 0
                if rows >= 40:
                    break
            time.sleep(0.05)
        assert proc.poll() is None, "the driver finished before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        try:  # its worker processes, orphaned by the kill
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    with ResultStore(db) as store:
        partial = len(store)
    with ResultStore(full_db) as store:
        total = len(store)
    assert 40 <= partial < total
    again = subprocess.run(
        [sys.executable, str(script), str(db)], capture_output=True, text=True, env=env, timeout=120
    )
    assert again.returncode == 0, again.stderr
    resumed = json.loads(again.stdout)
    assert _table(again.stdout) == _table(done.stdout)
    # Each run asked the same tasks once: run, run ahead on speculation, or reused. Beyond
    # them, each may have run a few speculative tasks its search never asked (timing decides
    # which); the tasks asked are in both stores.
    full = json.loads(done.stdout)["run"]

    def asked(run: dict) -> int:
        return run["ran"] - run["speculated"] + run["speculated_used"] + run["reused"]

    assert asked(resumed["run"]) == asked(full)
    assert asked(full) <= total <= asked(full) + full["speculated"]
    with ResultStore(db) as a, ResultStore(full_db) as b:
        # nothing the killed run stored ran again: every run added a row
        assert len(a) == partial + resumed["run"]["ran"]
        assert len(b) == total
        assert len(set(a.keys()) & set(b.keys())) >= asked(full)
