"""Where tasks run: one interface over concurrent.futures-style executors.

* :class:`ProcessExecutor` (the default): local worker processes, one per core, no server.
  Workers start by forkserver (a clean interpreter, never a fork of a driver holding threads)
  and are warmed (the compiled kernel loaded, the paper's vehicle built) before the sweep's
  clock starts. A worker killed mid-task breaks the pool: the executor starts a new one and
  the runner resubmits what was in flight.
* :class:`DaskExecutor`: a Dask cluster, given by its scheduler's address
  (``tcp://HOST:PORT``), or a :class:`dask.distributed.LocalCluster` started for the sweep
  (one single-threaded worker process per core) when no address is given. Needs
  ``pip install 'uavland[dask]'``. Dask reschedules the tasks of a lost worker itself.
* :class:`InlineExecutor`: in this process, one task at a time (debugging, tests).

Every executor runs :func:`uavland.sweep.tasks.execute`, which never raises, and hands back
:class:`concurrent.futures.Future` objects.
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import multiprocessing
import os
from abc import ABC, abstractmethod
from typing import Any

from uavland._lifetime import end_with
from uavland.errors import ParameterError, UavlandError
from uavland.sweep.tasks import Result, Task, execute, warm_up

log = logging.getLogger("uavland.sweep")

EXECUTORS = ("processes", "dask", "inline")


def default_workers() -> int:
    """Worker processes for this machine: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class SweepExecutor(ABC):
    """Runs tasks; hands back futures of :class:`~uavland.sweep.tasks.Result`."""

    #: Name shown in logs and reports.
    name = "executor"
    #: Worker count (tasks that can run at once).
    workers = 1

    @abstractmethod
    def submit(self, task: Task, timeout: float | None) -> cf.Future[Result]:
        """Start one task."""

    def restart(self) -> None:  # noqa: B027 - optional for executors that never break
        """Replace broken workers (after a worker died)."""

    def kill_workers(self) -> bool:
        """Kill the workers (a hung task); False if this executor cannot."""
        return False

    def describe(self) -> str:
        """One line for the log."""
        return f"{self.name} ({self.workers} workers)"

    @abstractmethod
    def close(self, *, abandon: bool = False) -> None:
        """Stop the workers; ``abandon``: do not wait for the tasks in flight (interrupted)."""

    def __enter__(self) -> SweepExecutor:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        self.close(abandon=exc_type is not None)


class InlineExecutor(SweepExecutor):
    """Runs each task at once, in this process."""

    name = "inline"
    workers = 1

    def submit(self, task: Task, timeout: float | None) -> cf.Future[Result]:
        """Run the task now; a finished future."""
        future: cf.Future[Result] = cf.Future()
        future.set_running_or_notify_cancel()
        future.set_result(execute(task, timeout))
        return future

    def close(self, *, abandon: bool = False) -> None:
        """Nothing to stop."""


def workers_failed_to_start() -> UavlandError:
    """The error for a process pool whose workers died at start-up, with the usual cause."""
    return UavlandError(
        "the worker processes could not start. Their usual cause: a script that starts parallel "
        "work at its top level. Each worker imports the main script again (Python's "
        "forkserver and spawn start methods), so guard the script's top level with "
        "'if __name__ == \"__main__\":', or run in this process (executor='inline', "
        "workers=1)"
    )


def _init_worker(driver_pid: int, warm: bool) -> None:
    # A worker ends with its driver, however the driver ends (uavland._lifetime).
    end_with(driver_pid)
    if warm:
        warm_up()


def kill_pool(pool: cf.ProcessPoolExecutor) -> bool:
    """Kill a pool's worker processes at once (the pool breaks); False if it had none."""
    processes = getattr(pool, "_processes", None) or {}
    for process in list(processes.values()):
        process.kill()
    return bool(processes)


def process_pool(
    workers: int, *, warm: bool = False, start_method: str = "forkserver"
) -> cf.ProcessPoolExecutor:
    """A process pool whose workers end with this process (the one path to local workers).

    Args:
        workers: Number of processes.
        warm: Warm each worker when it starts (load the kernel, build the paper's vehicle).
        start_method: multiprocessing start method (``forkserver``, ``spawn`` or ``fork``).
    """
    context = multiprocessing.get_context(start_method)
    if start_method == "forkserver":
        # The server imports these once; each worker is a fork of it, uavland loaded.
        context.set_forkserver_preload(["uavland.sweep.tasks"])
    return cf.ProcessPoolExecutor(
        max_workers=workers,
        mp_context=context,
        initializer=_init_worker,
        initargs=(os.getpid(), warm),
    )


class ProcessExecutor(SweepExecutor):
    """Local worker processes.

    Args:
        workers: Number of processes (default: one per core).
        warm: Warm each worker when it starts (load the kernel, build the paper's vehicle).
        start_method: multiprocessing start method (``forkserver``, ``spawn`` or ``fork``).
    """

    name = "processes"

    def __init__(
        self, workers: int | None = None, *, warm: bool = True, start_method: str = "forkserver"
    ) -> None:
        if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
            raise ParameterError("--workers", f"must be an integer >= 1, got {workers!r}")
        if start_method not in multiprocessing.get_all_start_methods():
            raise ParameterError(
                "start_method",
                f"must be one of {multiprocessing.get_all_start_methods()}, got {start_method!r}",
            )
        self.workers = int(workers) if workers is not None else default_workers()
        self.warm = warm
        self.start_method = start_method
        self._pool = self._start()

    def _start(self) -> cf.ProcessPoolExecutor:
        pool = process_pool(self.workers, warm=self.warm, start_method=self.start_method)
        if self.warm:
            # Start every worker now (and wait for its warm-up), not on the first tasks.
            try:
                list(pool.map(_ping, range(self.workers)))
            except cf.process.BrokenProcessPool as exc:
                pool.shutdown(wait=False, cancel_futures=True)
                raise workers_failed_to_start() from exc
        return pool

    def submit(self, task: Task, timeout: float | None) -> cf.Future[Result]:
        """Queue a task on the pool."""
        return self._pool.submit(execute, task, timeout)

    def restart(self) -> None:
        """Start a new pool after the old one broke."""
        log.warning("a worker process died: starting %d new workers", self.workers)
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = self._start()

    def kill_workers(self) -> bool:
        """Kill every worker process (the pool breaks; :meth:`restart` replaces it)."""
        return kill_pool(self._pool)

    def close(self, *, abandon: bool = False) -> None:
        """Stop the workers; ``abandon``: kill them rather than wait for tasks in flight."""
        if abandon:
            kill_pool(self._pool)
        self._pool.shutdown(wait=True, cancel_futures=True)


def _ping(_: int) -> int:
    return os.getpid()


class DaskExecutor(SweepExecutor):
    """A Dask cluster.

    Args:
        scheduler: Address of a running scheduler (``tcp://HOST:PORT``); None starts a
            :class:`~dask.distributed.LocalCluster` for this sweep.
        workers: Workers of the local cluster (default one per core); ignored with a
            scheduler address.
        processes: Local cluster workers are processes (True) or threads of this process.
        warm: Warm each worker before the sweep.
    """

    name = "dask"

    def __init__(
        self,
        scheduler: str | None = None,
        workers: int | None = None,
        *,
        processes: bool = True,
        warm: bool = True,
    ) -> None:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError as exc:
            raise ParameterError(
                "--executor", "dask needs dask.distributed: pip install 'uavland[dask]'"
            ) from exc
        if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
            raise ParameterError("--workers", f"must be an integer >= 1, got {workers!r}")
        self.cluster: Any = None
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError, ValueError) as exc:  # ValueError: no port, ...
                raise ParameterError(
                    "--scheduler", f"cannot reach {scheduler!r}: {type(exc).__name__}: {exc}"
                ) from exc
        else:
            self.cluster = LocalCluster(
                n_workers=int(workers) if workers is not None else default_workers(),
                threads_per_worker=1,
                processes=processes,
                dashboard_address=None,
                silence_logs=logging.WARNING,
            )
            self.client = Client(self.cluster)
        self.address = str(self.client.scheduler.address)
        self.workers = max(1, sum(self.client.nthreads().values()))
        if warm:
            self.client.run(warm_up)
        self._executor = self.client.get_executor(pure=False)

    def submit(self, task: Task, timeout: float | None) -> cf.Future[Result]:
        """Send a task to the cluster."""
        return self._executor.submit(execute, task, timeout)

    def describe(self) -> str:
        """One line for the log."""
        where = "local cluster" if self.cluster is not None else "cluster"
        return f"dask {where} at {self.address} ({self.workers} worker threads)"

    def close(self, *, abandon: bool = False) -> None:
        """Disconnect (and stop the local cluster)."""
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def make_executor(
    kind: str = "processes",
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    **kwargs: Any,
) -> SweepExecutor:
    """An executor by name: ``processes`` (default), ``dask`` or ``inline``.

    Args:
        kind: ``processes``, ``dask`` or ``inline``.
        workers: Worker count (processes, local Dask cluster).
        scheduler: Dask scheduler address (``dask`` only).
        **kwargs: Passed to the executor's class.
    """
    if kind not in EXECUTORS:
        raise ParameterError("--executor", f"must be one of {', '.join(EXECUTORS)}, got {kind!r}")
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise ParameterError("--workers", f"must be an integer >= 1, got {workers!r}")
    if scheduler and kind != "dask":
        raise ParameterError("--scheduler", f"needs --executor dask, got --executor {kind}")
    if kind == "dask":
        return DaskExecutor(scheduler, workers, **kwargs)
    if kind == "inline":
        return InlineExecutor()
    return ProcessExecutor(workers, **kwargs)


__all__ = [
    "EXECUTORS",
    "DaskExecutor",
    "InlineExecutor",
    "ProcessExecutor",
    "SweepExecutor",
    "default_workers",
    "kill_pool",
    "make_executor",
    "process_pool",
]
