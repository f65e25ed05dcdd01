"""Unit tests of the results store and the runner (reuse, retries, failures, statistics, leases)."""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from uavland.errors import ParameterError
from uavland.sweep.boundary import stability_boundary
from uavland.sweep.executors import InlineExecutor, make_executor
from uavland.sweep.options import SweepOptions
from uavland.sweep.progress import Progress
from uavland.sweep.runner import Runner
from uavland.sweep.store import ResultStore, pid_alive
from uavland.sweep.tasks import FunctionTask, Result

SYNTH = "uavland.sweep.synthetic:intervals"


def _tasks(n: int = 5, **params) -> list[FunctionTask]:
    return [FunctionTask.create(SYNTH, 0.0, 0.5 * i, **params) for i in range(n)]


def test_store_round_trip_and_wal(tmp_path: Path) -> None:
    path = tmp_path / "r.sqlite"
    task = _tasks(1)[0]
    with ResultStore(path) as store:
        assert len(store) == 0 and task.key not in store
        store.put(task, Result(task.key, "stable", {"x": [1.0, 2.0]}, None, 0.01, "h:1"))
        assert task.key in store and len(store) == 1
    with ResultStore(path) as store:
        got = store.get(task.key)
        assert got is not None and got.reused and got.metrics == {"x": [1.0, 2.0]}
        assert store.get("nope") is None
        (row,) = list(store.rows())
        assert row.inputs == task.inputs() and row.family == task.family
        assert store.families()[0]["rows"] == 1
        assert store.outcome_counts() == {"stable": 1}
    mode = sqlite3.connect(path).execute("PRAGMA journal_mode").fetchone()[0]
    assert mode == "wal"


def test_store_refuses_other_files(tmp_path: Path) -> None:
    bad = tmp_path / "bad.sqlite"
    bad.write_bytes(b"not a database at all" * 100)
    with pytest.raises(ParameterError, match="--db"):
        ResultStore(bad)
    with pytest.raises(ParameterError, match="does not exist"):
        ResultStore(tmp_path / "missing" / "r.sqlite")
    other = tmp_path / "other.sqlite"
    ResultStore(other).close()
    sqlite3.connect(other).execute(
        "UPDATE meta SET value = '99' WHERE name = 'schema'"
    ).connection.commit()
    with pytest.raises(ParameterError, match="schema"):
        ResultStore(other)


def test_runner_reuses_stored_results(tmp_path: Path) -> None:
    tasks = _tasks()
    with ResultStore(tmp_path / "r.sqlite") as store:
        first = Runner(InlineExecutor(), store, progress=Progress(False))
        first.map(tasks)
        assert first.stats.n_ran == 5 and first.stats.n_reused == 0
        again = Runner(InlineExecutor(), store, progress=Progress(False))
        results = again.map(tasks + _tasks(7)[5:])
        assert again.stats.n_reused == 5 and again.stats.n_ran == 2
        assert all(results[t.key].reused for t in tasks)
        assert "reused 5 stored results" in again.stats.summary()
        assert len(store) == 7


def test_failures_are_recorded_and_retried_once_on_request(tmp_path: Path) -> None:
    tasks = _tasks(4, raise_at=[0.5], diverge_at=[1.0])
    with ResultStore(tmp_path / "r.sqlite") as store:
        r = Runner(InlineExecutor(), store, progress=Progress(False))
        out = r.map(tasks)
        assert [out[t.key].outcome for t in tasks] == ["stable", "error", "diverged", "stable"]
        assert r.stats.ran == {"stable": 2, "error": 1, "diverged": 1}
        # without the request, the failure is reused as it is
        plain = Runner(InlineExecutor(), store, progress=Progress(False))
        plain.map(tasks)
        assert plain.stats.n_ran == 0
        # with it, the error (not the divergence: a physical outcome) runs once more
        retry = Runner(InlineExecutor(), store, retry_failed=True, progress=Progress(False))
        retry.map(tasks)
        assert retry.stats.retried == 1 and retry.stats.n_ran == 1
        assert store.get(tasks[1].key).attempts == 2
        assert len(store) == 4


def test_a_failing_map_never_aborts_the_search() -> None:
    result = stability_boundary(
        slopes_deg=[0.0],
        function="uavland.sweep.synthetic:always_fails",
        options=SweepOptions(executor="inline", progress=False),
        vy_range=(-1.0, 1.0),
    )
    b = result.boundaries[0]
    assert b.vy_max_mps is None and b.transitions == ()
    assert set(b.outcome_counts()) == {"diverged"}


def test_make_executor_validates() -> None:
    with pytest.raises(ParameterError, match="--executor"):
        make_executor("threads")
    with pytest.raises(ParameterError, match="--scheduler"):
        make_executor("processes", scheduler="tcp://127.0.0.1:1")
    with pytest.raises(ParameterError, match="--workers"):
        make_executor("processes", workers=0)
    with pytest.raises(ParameterError, match="--timeout"):
        Runner(InlineExecutor(), timeout=0.0)


def test_progress_bar_counts(capsys: pytest.CaptureFixture[str]) -> None:
    import io

    stream = io.StringIO()
    bar = Progress(enabled=True, stream=stream)
    bar.expect(3)
    bar.done("stable")
    bar.done("overturned", reused=True)
    bar.close()
    text = stream.getvalue()
    assert "1/3" in text and "reused=1" in text
    assert Progress(enabled=None, stream=io.StringIO()).enabled is False  # not a terminal


# ------------------------------------------------------------------------------ leases
#: A lease life short enough to watch expire [s]; the heartbeat renews at a sixth of it.
SHORT_TTL_S = 0.6


def _result(task: FunctionTask, outcome: str = "stable", attempts: int = 1) -> Result:
    return Result(task.key, outcome, {}, None, 0.01, "h:1", attempts)


def test_claim_grants_waits_and_reports_done(tmp_path: Path) -> None:
    path = tmp_path / "r.sqlite"
    t1, t2, t3 = _tasks(3)
    with ResultStore(path) as one, ResultStore(path) as two:
        first = one.claim([t1.key, t2.key, t1.key])
        assert first.granted == [t1.key, t2.key] and not first.busy and not first.done
        second = two.claim([t1.key, t3.key])
        assert second.busy == [t1.key] and second.granted == [t3.key]
        assert one.claim([t1.key]).granted == [t1.key]  # its own lease: granted again
        one.put(t1, _result(t1))  # the result releases its lease
        third = two.claim([t1.key, t2.key])
        assert set(third.done) == {t1.key} and third.busy == [t2.key]
        assert {lease["key"] for lease in one.leases()} == {t2.key, t3.key}
        lease = next(x for x in one.leases() if x["key"] == t2.key)
        assert lease["pid"] == os.getpid() and lease["driver"] == one.driver_id
        one.release()
        assert two.claim([t2.key]).granted == [t2.key]
        assert two.claim([]).granted == []


def test_an_expired_lease_is_taken_over(tmp_path: Path) -> None:
    path = tmp_path / "r.sqlite"
    (task,) = _tasks(1)
    with ResultStore(path, lease_ttl_s=SHORT_TTL_S) as one, ResultStore(path) as two:
        one.claim([task.key])  # no heartbeat: outside leasing()
        assert two.claim([task.key]).busy == [task.key]  # its holder (this process) lives
        time.sleep(SHORT_TTL_S * 1.5)
        took = two.claim([task.key])
        assert took.granted == took.taken_over == [task.key]


def test_a_dead_holders_lease_is_taken_over(tmp_path: Path) -> None:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    deadline = time.monotonic() + 10.0
    while pid_alive(child.pid) and time.monotonic() < deadline:
        time.sleep(0.01)  # exited, not yet reaped: a zombie is dead
    assert not pid_alive(child.pid)
    child.wait()
    assert not pid_alive(child.pid) and pid_alive(os.getpid())
    (task,) = _tasks(1)
    with ResultStore(tmp_path / "r.sqlite") as store:
        store._db.execute(
            "INSERT INTO leases VALUES (?, 'gone', ?, ?, ?, ?)",
            (task.key, child.pid, store.host, time.time(), time.time() + 3600.0),
        )
        took = store.claim([task.key])
        assert took.granted == took.taken_over == [task.key]
        # on another host only the expiry can tell: an unexpired lease there is busy
        store._db.execute(
            "UPDATE leases SET driver = 'far', host = 'elsewhere' WHERE key = ?", (task.key,)
        )
        assert store.claim([task.key]).busy == [task.key]


def test_the_heartbeat_renews_and_leasing_releases(tmp_path: Path) -> None:
    path = tmp_path / "r.sqlite"
    (task,) = _tasks(1)
    with ResultStore(path, lease_ttl_s=SHORT_TTL_S) as one, ResultStore(path) as two:
        with one.leasing():
            one.claim([task.key])
            time.sleep(SHORT_TTL_S * 2.0)  # past the first expiry: renewed meanwhile
            assert two.claim([task.key]).busy == [task.key]
        assert one.leases() == []


def test_a_retried_failure_is_not_done_until_its_retry_is_stored(tmp_path: Path) -> None:
    (task,) = _tasks(1)
    with ResultStore(tmp_path / "r.sqlite") as store:
        store.put(task, _result(task, "error"))
        assert store.claim([task.key]).done  # without the retry: the failure is the result
        store.release()
        stale = {task.key: 1}
        assert store.claim([task.key], stale).granted == [task.key]
        store.put(task, _result(task, "stable", attempts=2))
        assert store.claim([task.key], stale).done[task.key].outcome == "stable"


def test_the_runner_waits_for_another_driver_and_reads_its_results(tmp_path: Path) -> None:
    path = tmp_path / "r.sqlite"
    tasks = _tasks(6)
    theirs = tasks[1:4]
    leased = threading.Event()

    def other_driver() -> None:  # in a thread: a sqlite3 connection belongs to its thread
        with ResultStore(path) as store:
            store.claim([t.key for t in theirs])
            leased.set()
            time.sleep(0.5)
            for t in theirs:
                store.put(t, _result(t, "overturned"))

    ResultStore(path).close()
    thread = threading.Thread(target=other_driver)
    thread.start()
    try:
        assert leased.wait(10.0)
        with ResultStore(path) as store:
            runner = Runner(InlineExecutor(), store, progress=Progress(False))
            out = runner.map(tasks)
    finally:
        thread.join()
    assert runner.stats.n_ran == 3 and runner.stats.from_other_drivers == 3
    assert [out[t.key].outcome for t in theirs] == ["overturned"] * 3  # theirs, not rerun
    assert "3 computed by another driver" in runner.stats.summary()


def test_an_in_memory_store_leases_without_a_heartbeat() -> None:
    with ResultStore(":memory:") as store:
        runner = Runner(InlineExecutor(), store, progress=Progress(False))
        assert len(runner.map(_tasks(3))) == 3 and store.leases() == []
