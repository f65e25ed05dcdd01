"""Unit tests of the results store and the runner (reuse, retries, failures, statistics)."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from uavland.errors import ParameterError
from uavland.sweep.boundary import stability_boundary
from uavland.sweep.executors import InlineExecutor, make_executor
from uavland.sweep.progress import Progress
from uavland.sweep.runner import Runner
from uavland.sweep.store import ResultStore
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
        executor="inline",
        progress=False,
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
