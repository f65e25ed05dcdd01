"""The driver of a sweep: tasks to an executor, results to the store, searches fed as they go.

A sweep is one or more *searches*: generators that yield a batch of tasks, receive their
results (a dict by key) and yield the next batch, until they return their answer. The runner
keeps the executor busy with the batches of every search at once (the deepest bisection
rounds first, so no search waits at the end), and for each task:

* a key already in the store is **reused** (never run again), unless its outcome is a failure
  (``error``, ``timeout``) and ``retry_failed`` is set: then it runs once more;
* otherwise it is **run**; its result is committed to the store the moment it arrives.

What can go wrong is recorded, never raised: a task that raises or diverges is a result like
any other (:func:`~uavland.sweep.tasks.execute`); one that hangs is cut at its ``timeout``
(in the worker, and by the runner's backstop if the worker does not answer); a worker process
that dies is replaced, and the tasks it had in flight are rerun one at a time, so that the one
that kills its worker (twice: :data:`MAX_WORKER_DEATHS`) is recorded as an ``error`` and the
others complete. At most ``max_in_flight``
tasks are out at once (two per worker), which bounds what a killed driver loses.

**Speculation** (``speculate``, on by default). A search may yield a :class:`Batch`, which
names the tasks its next batch will likely hold given the results of this one so far
(:attr:`Batch.speculate`). When a worker would otherwise wait for the slowest task of a
batch (nothing is queued and fewer tasks than workers are out), the runner runs the next of
those. The search is never told: it asks what it asks, as without speculation, and a result
it asks that speculation computed is simply there; so its answer is the same bit for bit,
and only the otherwise idle time of the workers is spent (a speculative task is taken only
when a worker is free, so a task a search asks waits behind at most one per worker). Every
speculative result is stored like any other. :attr:`RunStats.speculated` counts them,
:attr:`RunStats.speculated_used` those a search asked for later.

Several drivers can share one store and split the work: before a task is submitted its lease
is taken (:meth:`~uavland.sweep.store.ResultStore.claim`, in the transaction that checks the
store has no result for it yet). A task leased by another live driver waits: the runner polls
its lease every :data:`LEASE_POLL_S` and, once that driver has stored the result, reads it from
the store (counted as reused, so the answers are the same as one driver's); if that driver
died (or its lease expired) the task's lease is taken over and the task run here.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import heapq
import itertools
import logging
import time
from collections import Counter, deque
from collections.abc import Callable, Generator, Iterable, Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any, TypeVar

from uavland.errors import ParameterError
from uavland.sweep.executors import SweepExecutor
from uavland.sweep.landing import ERROR, FAILED, TIMEOUT
from uavland.sweep.progress import Progress
from uavland.sweep.store import Claim, ResultStore
from uavland.sweep.tasks import Result, Task

log = logging.getLogger("uavland.sweep")

T = TypeVar("T")
#: A search: yields batches of tasks, is sent their results, returns its answer.
Search = Generator[Sequence[Task], Mapping[str, Result], T]
#: Most speculative candidates looked at each time a worker is free (a bound on the driver's
#: time spent looking: candidates already known are skipped).
SPECULATION_LOOKAHEAD = 64


class Batch(list[Task]):
    """A batch of a search's tasks, with the tasks its next batch will likely ask.

    Args:
        tasks: The tasks of this batch.
        speculate: Given the results of this batch so far (by key; the runner's, a superset),
            the tasks the search's next batch will likely hold, the likeliest first (lazily:
            the runner takes only as many as it has free workers). It must not change the
            search's state.
    """

    def __init__(
        self,
        tasks: Iterable[Task],
        speculate: Callable[[Mapping[str, Result]], Iterable[Task]] | None = None,
    ) -> None:
        super().__init__(tasks)
        self.speculate = speculate


#: A task in flight when this many workers died is recorded as an error.
MAX_WORKER_DEATHS = 2
#: Default wall-clock budget of one task [s]: a 2.2 s landing takes well under 1 s.
DEFAULT_TIMEOUT_S = 120.0
#: How often the leases of tasks another driver holds are looked at again [s]: the delay
#: before this driver reads their results, or takes over the tasks of a driver that died.
LEASE_POLL_S = 0.25


@dataclass(slots=True)
class RunStats:
    """What a sweep did.

    Attributes:
        ran: Results computed in this sweep, by outcome.
        reused: Results taken from the store, by outcome.
        retried: Failed results run again (``retry_failed``).
        from_other_drivers: Of ``reused``, results another driver on the same store computed
            while this one waited for them.
        worker_deaths: Times the executor lost a worker.
        speculated: Of ``ran``, tasks run on speculation (a worker was free while a search
            waited; see the module docstring).
        speculated_used: Of ``speculated``, those a search asked for afterwards.
        wall_time_s: Wall time of the sweep [s] (the executor's start-up excluded).
        task_time_s: Sum of the tasks' own wall times [s].
    """

    ran: Counter[str] = field(default_factory=Counter)
    reused: Counter[str] = field(default_factory=Counter)
    retried: int = 0
    from_other_drivers: int = 0
    worker_deaths: int = 0
    speculated: int = 0
    speculated_used: int = 0
    wall_time_s: float = 0.0
    task_time_s: float = 0.0

    @property
    def n_ran(self) -> int:
        """Simulations run in this sweep."""
        return sum(self.ran.values())

    @property
    def n_reused(self) -> int:
        """Results reused from the store."""
        return sum(self.reused.values())

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        n = self.n_ran
        return {
            "ran": self.n_ran,
            "reused": self.n_reused,
            "ran_by_outcome": dict(sorted(self.ran.items())),
            "reused_by_outcome": dict(sorted(self.reused.items())),
            "retried": self.retried,
            "from_other_drivers": self.from_other_drivers,
            "worker_deaths": self.worker_deaths,
            "speculated": self.speculated,
            "speculated_used": self.speculated_used,
            "wall_time_s": self.wall_time_s,
            "task_time_s": self.task_time_s,
            "mean_task_time_s": self.task_time_s / n if n else None,
        }

    def summary(self) -> str:
        """One line: what was reused and what was run."""

        def fmt(c: Counter[str]) -> str:
            return ", ".join(f"{v} {k}" for k, v in sorted(c.items())) or "none"

        text = (
            f"reused {self.n_reused} stored results ({fmt(self.reused)}); "
            f"ran {self.n_ran} simulations ({fmt(self.ran)}) in {self.wall_time_s:.1f} s"
        )
        if self.retried:
            text += f"; retried {self.retried} failed"
        if self.from_other_drivers:
            text += f"; {self.from_other_drivers} computed by another driver on the store"
        if self.speculated:
            text += (
                f"; {self.speculated} of them on speculation while a worker was free "
                f"({self.speculated_used} used)"
            )
        if self.worker_deaths:
            text += f"; {self.worker_deaths} worker deaths"
        return text


class Runner:
    """Runs searches on an executor, with an optional store.

    Args:
        executor: Where tasks run.
        store: Results store (None: results live in memory for this sweep only).
        timeout: Wall-clock budget of one task [s] (None: unlimited).
        retry_failed: Run stored ``error``/``timeout`` results once more.
        progress: Progress display (default: a bar on an interactive terminal).
        max_in_flight: Tasks out at once (default two per worker).
        grace: Added to twice the timeout before the backstop gives up on a worker [s].
        speculate: Run the tasks a waiting search's :class:`Batch` names as likely next on
            workers that would otherwise be idle (see the module docstring).
    """

    def __init__(
        self,
        executor: SweepExecutor,
        store: ResultStore | None = None,
        *,
        timeout: float | None = DEFAULT_TIMEOUT_S,
        retry_failed: bool = False,
        progress: Progress | None = None,
        max_in_flight: int | None = None,
        grace: float = 30.0,
        speculate: bool = True,
    ) -> None:
        if timeout is not None and not timeout > 0.0:
            raise ParameterError("--timeout", f"must be > 0 [s], got {timeout!r}")
        self.executor = executor
        self.store = store
        self.timeout = timeout
        self.retry_failed = retry_failed
        self.progress = progress or Progress()
        self.max_in_flight = max_in_flight or 2 * executor.workers
        self.grace = grace
        self.speculate = bool(speculate)
        self.stats = RunStats()
        self.results: dict[str, Result] = {}
        self._retried: set[str] = set()
        # keys whose stored failure is being retried -> its attempts (a result with more
        # attempts is the retry's, by this driver or another)
        self._stale: dict[str, int] = {}

    # ----------------------------------------------------------------------- public
    def map(self, tasks: Iterable[Task]) -> dict[str, Result]:
        """Results of some tasks, by key."""

        def once(batch: list[Task]) -> Search[dict[str, Result]]:
            got = yield batch
            return dict(got)

        return self.drive([once(list(tasks))])[0]

    def drive(self, searches: Sequence[Search[T]]) -> list[T]:
        """Run searches to their ends; their answers, in order."""
        start = time.perf_counter()
        store = self.store
        discarded = set(store.discarded) if store is not None else set()
        try:
            with store.leasing() if store is not None else contextlib.nullcontext():
                return self._drive(list(searches))
        finally:
            self.stats.wall_time_s += time.perf_counter() - start
            self.progress.close()
            if store is not None and set(store.discarded) - discarded:
                log.warning(
                    "discarded %d rows of the store %s that do not parse or hold an invalid "
                    "outcome: they counted as missing and were computed again",
                    len(set(store.discarded) - discarded),
                    store.path,
                )

    # ---------------------------------------------------------------------- internals
    def _drive(self, searches: list[Search[T]]) -> list[T]:
        answers: list[Any] = [None] * len(searches)
        rounds = [0] * len(searches)
        need: dict[int, set[str]] = {}  # search -> keys it still waits for
        asked: dict[int, list[str]] = {}  # search -> keys of its current batch
        waiters: dict[str, list[int]] = {}  # key -> searches waiting for it
        tasks: dict[str, Task] = {}
        queue: list[tuple[int, int, str]] = []  # (priority, order, key)
        queued: set[str] = set()
        order = itertools.count()
        ready: deque[tuple[int, Mapping[str, Result] | None]] = deque(
            (i, None) for i in range(len(searches))
        )
        in_flight: dict[cf.Future[Result], tuple[str, float]] = {}
        deaths: Counter[str] = Counter()
        # speculation: search -> its waiting batch's source of likely next tasks; the keys
        # run on speculation (all, and those no search has asked yet); keys not to speculate
        # on again (stored already, or leased by another driver)
        speculators: dict[int, Any] = {}
        speculated: set[str] = set()
        unasked: set[str] = set()
        passed: set[str] = set()

        def advance(i: int, sent: Mapping[str, Result] | None) -> None:
            speculators.pop(i, None)
            try:
                batch = searches[i].send(sent) if sent is not None else next(searches[i])
            except StopIteration as stop:
                answers[i] = stop.value
                return
            rounds[i] += 1
            keys = []
            for task in batch:
                keys.append(task.key)
                tasks.setdefault(task.key, task)
                if task.key in unasked:
                    unasked.discard(task.key)
                    self.stats.speculated_used += 1
            asked[i] = keys
            missing = {k for k in keys if k not in self.results}
            if missing:
                self._from_store(missing, tasks)
                missing = {k for k in missing if k not in self.results}
            if not missing:
                ready.append((i, {k: self.results[k] for k in keys}))
                return
            need[i] = missing
            source = getattr(batch, "speculate", None)
            if self.speculate and source is not None:
                speculators[i] = source
            fresh = [k for k in missing if k not in queued]
            for k in missing:
                waiters.setdefault(k, []).append(i)
            for k in fresh:
                queued.add(k)
                heapq.heappush(queue, (-rounds[i], next(order), k))
            self.progress.expect(len(fresh))

        def resolve(key: str, result: Result) -> None:
            self.results[key] = result
            for i in waiters.pop(key, []):
                need[i].discard(key)
                if not need[i]:
                    del need[i]
                    ready.append((i, {k: self.results[k] for k in asked[i]}))

        suspects: deque[str] = deque()  # in flight when a worker died: rerun one at a time
        # leased by another live driver: key -> its place in the queue, where it goes back
        # every LEASE_POLL_S to be claimed again
        waiting: dict[str, tuple[int, int]] = {}
        polled = time.perf_counter()

        def start(picked: list[tuple[int, int, str]]) -> None:
            """Claim tasks: submit the granted, resolve the done, set the busy waiting."""
            claim = self._claim([key for _, _, key in picked])
            for key, result in claim.done.items():
                self._reuse(result)
                resolve(key, result)
            busy = set(claim.busy)
            for priority, n, key in picked:
                if key in busy:
                    waiting[key] = (priority, n)
            for key in claim.granted:
                in_flight[self.executor.submit(tasks[key], self.timeout)] = (
                    key,
                    time.perf_counter(),
                )

        def speculate(free: int) -> None:
            """Submit up to ``free`` tasks the waiting searches will likely ask next."""
            picked: dict[str, Task] = {}
            for i, source in list(speculators.items()):
                if i not in need:
                    continue
                for n, task in enumerate(source(self.results)):
                    if n >= SPECULATION_LOOKAHEAD or len(picked) >= free:
                        break
                    key = task.key
                    if key in self.results or key in queued or key in passed:
                        continue
                    picked[key] = task
                if len(picked) >= free:
                    break
            if not picked:
                return
            if self.store is not None:
                stored = set(self.store.get_many(list(picked)))
                passed.update(stored)
                picked = {k: t for k, t in picked.items() if k not in stored}
            claim = self._claim(list(picked))
            passed.update(claim.done)
            passed.update(claim.busy)
            for key in claim.granted:
                tasks.setdefault(key, picked[key])
                queued.add(key)
                speculated.add(key)
                unasked.add(key)
                self.progress.expect(1)
                in_flight[self.executor.submit(tasks[key], self.timeout)] = (
                    key,
                    time.perf_counter(),
                )

        while True:
            while ready:
                advance(*ready.popleft())
            if not queue and not in_flight and not suspects and not waiting:
                break
            if waiting:
                idle = not in_flight and not queue and not suspects
                if idle:  # only tasks of other drivers are left: wait for them
                    time.sleep(max(0.0, LEASE_POLL_S - (time.perf_counter() - polled)))
                if idle or time.perf_counter() - polled >= LEASE_POLL_S:
                    polled = time.perf_counter()
                    for key, (priority, n) in waiting.items():
                        heapq.heappush(queue, (priority, n, key))
                    waiting.clear()
            if suspects:
                # Alone on the pool, a suspect either finishes (it was innocent) or kills its
                # worker again (it is the culprit), never taking others down with it.
                if not in_flight:
                    key = suspects.popleft()
                    in_flight[self.executor.submit(tasks[key], self.timeout)] = (
                        key,
                        time.perf_counter(),
                    )
            else:
                while queue and len(in_flight) < self.max_in_flight:
                    free = self.max_in_flight - len(in_flight)
                    start([heapq.heappop(queue) for _ in range(min(free, len(queue)))])
                if speculators and not queue and len(in_flight) < self.executor.workers:
                    speculate(self.executor.workers - len(in_flight))
            if not in_flight:
                continue  # every task left is another driver's, or a search is ready
            done, _ = cf.wait(
                list(in_flight),
                timeout=LEASE_POLL_S if waiting else 1.0,
                return_when=cf.FIRST_COMPLETED,
            )
            broken = False
            for future in done:
                key, _ = in_flight.pop(future)
                try:
                    result = future.result()
                except BrokenProcessPool:
                    broken = True
                    deaths[key] += 1
                    if deaths[key] >= MAX_WORKER_DEATHS:
                        result = Result(
                            key=key,
                            outcome=ERROR,
                            message=f"the worker process died {deaths[key]} times running it",
                        )
                    else:
                        suspects.append(key)
                        continue
                except Exception as exc:  # noqa: BLE001 - recorded, the sweep goes on
                    result = Result(key=key, outcome=ERROR, message=f"{type(exc).__name__}: {exc}")
                if key in speculated:
                    self.stats.speculated += 1
                self._record(tasks[key], result)
                resolve(key, result)
            if broken:
                self.stats.worker_deaths += 1
                for future, (key, _) in list(in_flight.items()):
                    # lost with the pool while not yet failed: suspects too
                    future.cancel()
                    deaths[key] += 1
                    suspects.append(key)
                in_flight.clear()
                self.executor.restart()
                continue
            self._backstop(in_flight, queue, order, tasks, resolve)
        return answers

    def _from_store(self, keys: set[str], tasks: Mapping[str, Task]) -> None:
        if self.store is None:
            return
        for key, result in self.store.get_many(keys).items():
            if result.outcome in FAILED and self.retry_failed and key not in self._retried:
                self._retried.add(key)
                self._stale[key] = result.attempts
                self.stats.retried += 1
                continue
            self.results[key] = result
            self.stats.reused[result.outcome] += 1
            self.progress.done(result.outcome, reused=True)

    def _claim(self, keys: list[str]) -> Claim:
        """Take the leases of some tasks before they are submitted (all, without a store)."""
        if self.store is None:
            return Claim(granted=keys, done={}, busy=[])
        return self.store.claim(keys, self._stale)

    def _reuse(self, result: Result) -> None:
        """A result another driver on the store computed while this one waited."""
        self.stats.reused[result.outcome] += 1
        self.stats.from_other_drivers += 1
        self.progress.done(result.outcome, reused=True)

    def _record(self, task: Task, result: Result) -> None:
        if task.key in self._retried and self.store is not None:
            previous = self.store.get(task.key)
            attempts = (previous.attempts if previous else 0) + 1
            result = Result(
                key=result.key,
                outcome=result.outcome,
                metrics=result.metrics,
                message=result.message,
                wall_time_s=result.wall_time_s,
                worker=result.worker,
                attempts=attempts,
            )
        if self.store is not None:
            self.store.put(task, result)
        self.stats.ran[result.outcome] += 1
        self.stats.task_time_s += result.wall_time_s
        self.progress.done(result.outcome)
        if result.outcome in FAILED:
            log.warning(
                "slope %g deg, vy %g m/s: %s (%s)",
                task.slope_deg,
                task.vy,
                result.outcome,
                result.message,
            )

    def _requeue_after_restart(
        self,
        in_flight: dict[cf.Future[Result], tuple[str, float]],
        queue: list[tuple[int, int, str]],
        order: Iterable[int],
    ) -> None:
        """The pool broke: every future still out is lost; resubmit them on a new pool."""
        counter = iter(order)
        for future, (key, _) in list(in_flight.items()):
            future.cancel()
            heapq.heappush(queue, (-(10**6), next(counter), key))
        in_flight.clear()
        self.executor.restart()

    def _backstop(
        self,
        in_flight: dict[cf.Future[Result], tuple[str, float]],
        queue: list[tuple[int, int, str]],
        order: Iterable[int],
        tasks: Mapping[str, Task],
        resolve: Any,
    ) -> None:
        """Cut tasks whose worker never answered (a hang the worker could not interrupt).

        A task waits behind at most one other on its worker (two in flight per worker), so
        an answer is overdue after twice the timeout plus a grace for start-up.
        """
        if self.timeout is None:
            return
        limit = 2.0 * self.timeout + self.grace
        now = time.perf_counter()
        overdue = [f for f, (_, t0) in in_flight.items() if now - t0 > limit]
        if not overdue:
            return
        for future in overdue:
            key, t0 = in_flight.pop(future)
            future.cancel()
            result = Result(
                key=key,
                outcome=TIMEOUT,
                message=f"no answer from the worker after {now - t0:.0f} s (timeout "
                f"{self.timeout:g} s); the worker was stopped",
                wall_time_s=now - t0,
            )
            self._record(tasks[key], result)
            resolve(key, result)
        if self.executor.kill_workers():
            self.stats.worker_deaths += 1
            self._requeue_after_restart(in_flight, queue, order)


__all__ = [
    "DEFAULT_TIMEOUT_S",
    "LEASE_POLL_S",
    "MAX_WORKER_DEATHS",
    "SPECULATION_LOOKAHEAD",
    "Batch",
    "RunStats",
    "Runner",
    "Search",
]
