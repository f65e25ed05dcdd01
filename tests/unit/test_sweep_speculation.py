"""Speculation: idle workers run the landings a search will likely ask next, never changing it.

The map search names its likely next round (:class:`~uavland.sweep.runner.Batch`); the runner
runs those on workers that would wait for a round's slowest landing. Checked on analytic maps
(no simulation): the prediction is exact when the round's results are all in, the answers
are the same with and without speculation, the accounting adds up, and what speculation ran is
stored like any result.
"""

from __future__ import annotations

import concurrent.futures as cf
from pathlib import Path

import pytest

from uavland.errors import ParameterError
from uavland.sweep import stability_boundary
from uavland.sweep.boundary import SearchSpec, map_search
from uavland.sweep.executors import SweepExecutor
from uavland.sweep.options import SweepOptions
from uavland.sweep.runner import Batch
from uavland.sweep.tasks import FunctionTask, Result, Task, execute

SLOPES = [0.5 * i for i in range(21)]
FUNCTION = "uavland.sweep.synthetic:intervals"
#: A map like the paper's: a stable interval whose ends move with the slope.
PARAMS = {"stable": [[-9.85, 3.1]], "tilt": 0.02}


def _outcome(slope: float, vy: float) -> str:
    return execute(
        FunctionTask.create(FUNCTION, slope, vy, **PARAMS), None
    ).outcome  # the task's own verdict


class ThreadExecutor(SweepExecutor):
    """Two worker threads: tasks run at once and finish in any order."""

    name = "threads"
    workers = 2

    def __init__(self) -> None:
        self.pool = cf.ThreadPoolExecutor(max_workers=self.workers)

    def submit(self, task: Task, timeout: float | None) -> cf.Future[Result]:
        return self.pool.submit(execute, task, None)

    def close(self, *, abandon: bool = False) -> None:
        self.pool.shutdown(wait=not abandon)


def test_the_map_search_predicts_its_next_round_exactly_from_a_complete_round() -> None:
    proto = FunctionTask.create(FUNCTION, 0.0, 0.0, **PARAMS)
    search = map_search(SLOPES, proto, SearchSpec(scan=2.0))
    batch = next(search)
    rounds = 0
    try:
        while True:
            assert isinstance(batch, Batch) and batch.speculate is not None
            got = {t.key: Result(key=t.key, outcome=_outcome(t.slope_deg, t.vy)) for t in batch}
            # all in: the first guess is the next round itself (its order, then the rest)
            guess = list(batch.speculate(got))
            # one left out: the next round is among its two guesses
            partial = dict(list(got.items())[1:])
            guess_partial = {t.key for t in batch.speculate(partial)}
            batch = search.send(got)
            rounds += 1
            nxt = [t.key for t in batch]
            assert [t.key for t in guess[: len(nxt)]] == nxt
            assert set(nxt) <= guess_partial | {next(iter(got))}
    except StopIteration:
        pass
    assert rounds > 5


def test_speculation_changes_no_answer_and_its_accounting_adds_up(tmp_path: Path) -> None:
    def run(speculate: bool, db: Path):  # noqa: ANN202
        executor = ThreadExecutor()
        try:
            return stability_boundary(
                slopes_deg=SLOPES,
                function=FUNCTION,
                function_params={**PARAMS, "delay": 0.004},
                options=SweepOptions(
                    executor=executor, db=db, timeout=None, progress=False, speculate=speculate
                ),
            )
        finally:
            executor.close()

    plain = run(False, tmp_path / "plain.db")
    fast = run(True, tmp_path / "fast.db")
    assert [b.to_dict() for b in fast.boundaries] == [b.to_dict() for b in plain.boundaries]
    assert plain.stats.speculated == 0
    # two worker threads and rounds of one or two tasks: a worker is free, so it speculates
    assert fast.stats.speculated > 0
    assert 0 <= fast.stats.speculated_used <= fast.stats.speculated
    # what the search asked is the same; speculation ran that plus what it never used
    asked = plain.stats.n_ran
    assert fast.stats.n_ran == asked + fast.stats.speculated - fast.stats.speculated_used
    assert "on speculation" in fast.stats.summary()
    # every speculative result is in the store: a rerun computes nothing
    again = run(True, tmp_path / "fast.db")
    assert again.stats.n_ran == 0
    assert [b.to_dict() for b in again.boundaries] == [b.to_dict() for b in plain.boundaries]


def test_speculate_must_be_a_bool() -> None:
    with pytest.raises(ParameterError, match="speculate"):
        SweepOptions(speculate=1)  # type: ignore[arg-type]
