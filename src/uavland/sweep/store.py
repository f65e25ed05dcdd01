"""The results store: one SQLite file, one row per simulation, written as results arrive.

SQLite in WAL mode (readers never block the writer; a killed writer loses nothing it has
committed). Each result is committed as soon as it arrives, so a driver killed mid-sweep loses
at most the simulations in flight; rerunning the same sweep finds every finished key and runs
only the rest.

Table ``results``, keyed by the task's content key, one row per simulation:

* ``key``: SHA-256 of the task's canonical inputs (the primary key);
* ``family``: the same hash without the point (the rows of one map share it);
* ``kind``: ``landing`` (a simulation) or ``function`` (an analytic map);
* ``slope_deg`` and ``vy_mps``: the point;
* ``inputs``: the task's inputs, canonical JSON;
* ``outcome``: ``stable``, ``overturned``, ``diverged``, ``beyond adaptation limit``,
  ``error`` or ``timeout``;
* ``message``: why, for the outcomes other than stable and overturned;
* ``metrics``: JSON of the metrics;
* ``wall_time_s``: the task's wall time in its worker [s];
* ``attempts``: how many times it ran (a retried failure counts twice);
* ``worker``: ``host:pid``; ``finished_unix_s``: when it was recorded; ``version``: the
  uavland version that computed it.

The store heals, or refuses:

* **A row that does not parse** (bad JSON, wrong types) or holds an outcome outside
  :data:`~uavland.sweep.landing.OUTCOMES` counts as missing: the sweep computes it again and
  overwrites it (:attr:`ResultStore.discarded` names them; the runner logs one warning).
* **A damaged file** (SQLite's ``PRAGMA quick_check`` fails when it is opened, or any read or
  write reports a malformed image) raises :class:`~uavland.errors.StoreCorruptError`, whose
  message says how to recover: :func:`check_store` and :func:`repair_store` (``uavland store
  check|repair FILE``).
* **Another application's file** is refused before anything is written to it
  (:class:`~uavland.errors.ForeignStoreError`). A uavland store carries a marker: SQLite's
  header field ``application_id`` is :data:`APPLICATION_ID` (``"UAVL"``), and table ``meta``
  holds ``application = uavland``. A store of an earlier uavland, without the marker but with
  uavland's tables and nothing else, gets it; an empty file, or none, becomes a new store.

Table ``leases`` lets several drivers share one store without repeating work
(:meth:`ResultStore.claim`): before a driver submits a task it takes the task's lease, in
the same write transaction that checks the task has no result yet; a lease held by another
live driver makes it wait and read that driver's result from the store. A lease names its
driver (a random id), pid and host and expires :data:`LEASE_TTL_S` after its last renewal (a
heartbeat thread renews a driver's leases every :data:`HEARTBEAT_S`); a result's commit
releases its lease, and the driver releases the rest when it ends. A lease whose holder is
dead (its pid gone on this host) or expired is taken over.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import socket
import sqlite3
import threading
import time
import uuid
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uavland.errors import (
    ForeignStoreError,
    ParameterError,
    StoreCorruptError,
    StoreError,
)
from uavland.sweep.landing import OUTCOMES
from uavland.sweep.tasks import Result, Task, canonical_json

log = logging.getLogger("uavland.sweep")

#: Schema version, stored in the ``meta`` table; a store of another version is refused.
SCHEMA_VERSION = 1
#: How long a writer waits for another process's transaction [s].
BUSY_TIMEOUT_S = 30.0
#: SQLite header ``application_id`` of a uavland store: ASCII "UAVL".
APPLICATION_ID = 0x5541564C
#: A lease's life after its last renewal [s]. It only decides for a holder that is alive
#: but silent (stopped with Ctrl-Z, its machine asleep, another host): a dead holder on this
#: host is seen at once by its pid. Six missed heartbeats: long enough that a loaded machine
#: never loses a live driver's leases (that would only repeat work), short enough that a
#: stopped driver holds the others up for half a minute at most.
LEASE_TTL_S = 30.0
#: How often a driver renews its leases [s] (a sixth of :data:`LEASE_TTL_S`).
HEARTBEAT_S = LEASE_TTL_S / 6.0
#: Keys per SQL statement (SQLite's default limit of bound parameters is 999).
_CHUNK = 500
#: Rowids per read of :func:`_salvage` (a damaged range is bisected down to single rows).
_SALVAGE_WINDOW = 256
#: SQLite's primary result codes for a damaged file: SQLITE_CORRUPT, SQLITE_NOTADB.
_CORRUPT_CODES = (11, 26)
#: SQLite's primary result code SQLITE_BUSY.
_BUSY_CODE = 5
_MAGIC = b"SQLite format 3\x00"

_SCHEMA = (
    "CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL)",
    """CREATE TABLE IF NOT EXISTS results (
    key TEXT PRIMARY KEY,
    family TEXT NOT NULL,
    kind TEXT NOT NULL,
    slope_deg REAL NOT NULL,
    vy_mps REAL NOT NULL,
    inputs TEXT NOT NULL,
    outcome TEXT NOT NULL,
    message TEXT,
    metrics TEXT NOT NULL,
    wall_time_s REAL NOT NULL,
    attempts INTEGER NOT NULL,
    worker TEXT NOT NULL,
    finished_unix_s REAL NOT NULL,
    version TEXT NOT NULL
)""",
    "CREATE INDEX IF NOT EXISTS results_family ON results (family, slope_deg, vy_mps)",
    """CREATE TABLE IF NOT EXISTS leases (
    key TEXT PRIMARY KEY,
    driver TEXT NOT NULL,
    pid INTEGER NOT NULL,
    host TEXT NOT NULL,
    acquired_unix_s REAL NOT NULL,
    expires_unix_s REAL NOT NULL
)""",
    "CREATE INDEX IF NOT EXISTS leases_driver ON leases (driver)",
)
#: The tables of a store (a file with any other table is another application's).
_TABLES = frozenset({"meta", "results", "leases"})
_RESULT_COLUMNS = (
    "key",
    "family",
    "kind",
    "slope_deg",
    "vy_mps",
    "inputs",
    "outcome",
    "message",
    "metrics",
    "wall_time_s",
    "attempts",
    "worker",
    "finished_unix_s",
    "version",
)
_RESULT_SQL = "key, outcome, message, metrics, wall_time_s, attempts, worker"
#: The columns of :meth:`ResultStore.rows`, in :func:`_stored_row`'s order.
_ROW_COLUMNS = (
    *_RESULT_SQL.split(", "),
    "family",
    "kind",
    "slope_deg",
    "vy_mps",
    "inputs",
    "finished_unix_s",
)


@dataclass(frozen=True, slots=True)
class StoredRow:
    """One row of the store.

    Attributes:
        key: Content key.
        family: Family key (the inputs without the point).
        kind: ``landing`` or ``function``.
        slope_deg: Slope [deg].
        vy_mps: Horizontal speed [m/s].
        inputs: The task's inputs.
        result: The result (``reused=True``).
        finished_unix_s: When it was recorded [s since the epoch].
    """

    key: str
    family: str
    kind: str
    slope_deg: float
    vy_mps: float
    inputs: dict[str, Any]
    result: Result
    finished_unix_s: float


@dataclass(frozen=True, slots=True)
class Claim:
    """What :meth:`ResultStore.claim` found for some keys.

    Attributes:
        granted: Keys now leased to this driver: run them.
        done: Keys with a valid stored result (a driver finished them): use it.
        busy: Keys leased by another live driver: wait, and claim them again later.
        taken_over: Of ``granted``, keys whose lease was another driver's, dead or expired.
    """

    granted: list[str]
    done: dict[str, Result]
    busy: list[str]
    taken_over: list[str] = field(default_factory=list)


class _BadRow(ValueError):
    """A row that does not parse; ``reason`` is its category for the reports."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f"{reason}: {detail}")
        self.reason = reason


class ResultStore:
    """A SQLite results store (use as a context manager, or call :meth:`close`).

    Args:
        path: The database file (created if absent or empty), or ``":memory:"``.
        check: Run SQLite's ``PRAGMA quick_check`` on opening and refuse a damaged file
            (measured on 5000 landing rows, 11 MB: 6 ms with the file in the page cache,
            0.18 s read from disk).
        lease_ttl_s: Life of this driver's leases after each renewal [s].

    Raises:
        ForeignStoreError: The file is another application's (or not SQLite).
        StoreCorruptError: The file is damaged.
        StoreError: Another reason it cannot be used (schema version, locked, I/O).
    """

    def __init__(
        self, path: str | Path, *, check: bool = True, lease_ttl_s: float = LEASE_TTL_S
    ) -> None:
        self.path = str(path)
        if not (math.isfinite(lease_ttl_s) and lease_ttl_s > 0.0):
            raise ParameterError("lease_ttl_s", f"must be > 0 [s], got {lease_ttl_s!r}")
        self.lease_ttl_s = float(lease_ttl_s)
        #: This driver's id in the leases table.
        self.driver_id = uuid.uuid4().hex
        self.pid = os.getpid()
        self.host = socket.gethostname()
        #: Keys of the rows found invalid since opening (kept after they are overwritten),
        #: and why.
        self.discarded: dict[str, str] = {}
        if self.path != ":memory:":
            parent = Path(self.path).resolve().parent
            if not parent.is_dir():
                raise ParameterError("--db", f"directory {str(parent)!r} does not exist")
            _inspect(Path(self.path))  # refuses a foreign or damaged file, writing nothing
        try:
            self._db = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S, isolation_level=None)
            self._db.text_factory = _decode_text
        except sqlite3.Error as exc:
            raise _translate(exc, self.path, "opening it") from exc
        try:
            with self._guard("opening it"):
                self._create()
                self._wal()
                # NORMAL in WAL mode: a committed row survives a killed process (only a power
                # loss can take back the last transactions).
                self._db.execute("PRAGMA synchronous=NORMAL")
                row = self._db.execute("SELECT value FROM meta WHERE name = 'schema'").fetchone()
                if row is None or str(row[0]) != str(SCHEMA_VERSION):
                    raise StoreError(
                        self.path,
                        f"{self.path!r} has schema {None if row is None else row[0]}, this "
                        f"uavland reads {SCHEMA_VERSION}",
                    )
                if check:
                    problems = _quick_check(self._db)
                    if problems:
                        raise StoreCorruptError(self.path, f"quick_check: {problems[0]}")
        except BaseException:
            self._db.close()
            raise

    def _create(self) -> None:
        """Create the tables and the marker (idempotent; refuses another application's file)."""
        with self._transaction():
            # (a no-op on a marked store: no statement below changes a page of it)
            _classify(self._db, self.path)
            for statement in _SCHEMA:  # new, or a store of an earlier uavland: no leases
                self._db.execute(statement)
            if int(self._db.execute("PRAGMA application_id").fetchone()[0]) != APPLICATION_ID:
                self._db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
            self._db.execute(
                "INSERT OR IGNORE INTO meta (name, value) VALUES ('schema', ?), "
                "('application', 'uavland')",
                (str(SCHEMA_VERSION),),
            )

    def _wal(self) -> None:
        """Switch to WAL mode (a no-op once a store is in it).

        SQLite answers a switch at once with "database is locked", without waiting, while
        another connection has the file open (two drivers creating one store): retried for
        up to :data:`BUSY_TIMEOUT_S`.
        """
        deadline = time.monotonic() + BUSY_TIMEOUT_S
        while True:
            try:
                mode = str(self._db.execute("PRAGMA journal_mode=WAL").fetchone()[0])
                if mode.lower() == "wal" or self.path == ":memory:":
                    return
            except sqlite3.OperationalError as exc:
                if "locked" not in str(exc) or time.monotonic() > deadline:
                    raise
            if time.monotonic() > deadline:
                raise StoreError(self.path, f"{self.path!r} cannot be put in WAL mode")
            time.sleep(0.01)

    # ------------------------------------------------------------------------- access
    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the connection."""
        self._db.close()

    def __len__(self) -> int:
        with self._guard("counting the rows"):
            return int(self._db.execute("SELECT COUNT(*) FROM results").fetchone()[0])

    def __contains__(self, key: object) -> bool:
        with self._guard("reading a row"):
            found = self._db.execute("SELECT 1 FROM results WHERE key = ?", (key,)).fetchone()
        return found is not None

    def get(self, key: str) -> Result | None:
        """The stored result of a key, or None (also for a row that does not parse)."""
        found = self.get_many([key])
        return found.get(key)

    def get_many(self, keys: Iterable[str]) -> dict[str, Result]:
        """The stored results of some keys.

        Absent keys are left out, and so are rows that do not parse or hold an invalid
        outcome (recorded in :attr:`discarded`): they count as missing.
        """
        with self._guard("reading results"):
            return self._valid_results(list(keys))

    def _valid_results(self, keys: list[str]) -> dict[str, Result]:
        out: dict[str, Result] = {}
        for i in range(0, len(keys), _CHUNK):
            chunk = keys[i : i + _CHUNK]
            marks = ",".join("?" * len(chunk))
            for row in self._db.execute(
                f"SELECT {_RESULT_SQL} FROM results WHERE key IN ({marks})", chunk
            ):
                try:
                    out[row[0]] = _result(row)
                except _BadRow as bad:
                    self.discarded[str(row[0])] = str(bad)
        return out

    def put(self, task: Task, result: Result) -> None:
        """Record (or replace) the result of a task, committed at once; releases its lease."""
        inputs = task.inputs()
        with self._guard("recording a result"), self._transaction():
            self._db.execute(
                "INSERT OR REPLACE INTO results (key, family, kind, slope_deg, vy_mps, inputs, "
                "outcome, message, metrics, wall_time_s, attempts, worker, finished_unix_s, "
                "version) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    task.key,
                    task.family,
                    str(inputs.get("kind", "")),
                    float(task.slope_deg),
                    float(task.vy),
                    canonical_json(inputs),
                    result.outcome,
                    result.message,
                    canonical_json(result.metrics),
                    float(result.wall_time_s),
                    int(result.attempts),
                    result.worker,
                    time.time(),
                    str(inputs.get("version", "")),
                ),
            )
            self._db.execute(
                "DELETE FROM leases WHERE key = ? AND driver = ?", (task.key, self.driver_id)
            )

    def keys(self) -> list[str]:
        """Every key in the store."""
        with self._guard("reading the keys"):
            return [r[0] for r in self._db.execute("SELECT key FROM results ORDER BY key")]

    def rows(self, family: str | None = None) -> Iterator[StoredRow]:
        """The valid rows, of one family or all, ordered by family, slope and vy.

        A row that does not parse is left out, recorded in :attr:`discarded` and counted in
        one warning once the rows are read.
        """
        sql = f"SELECT {', '.join(_ROW_COLUMNS)} FROM results"
        args: tuple[Any, ...] = ()
        if family is not None:
            sql += " WHERE family = ?"
            args = (family,)
        sql += " ORDER BY family, slope_deg, vy_mps"
        bad = 0
        with self._guard("reading the rows"):
            for row in self._db.execute(sql, args):
                try:
                    parsed = _stored_row(row)
                except _BadRow as exc:
                    self.discarded[str(row[0])] = str(exc)
                    bad += 1
                    continue
                yield parsed
        if bad:
            log.warning(
                "left out %d rows of the store %s that do not parse or hold an invalid outcome",
                bad,
                self.path,
            )

    def families(self) -> list[dict[str, Any]]:
        """One summary per family: key, row count, slope range and the shared inputs."""
        out = []
        with self._guard("reading the families"):
            summary = self._db.execute(
                "SELECT family, COUNT(*), MIN(slope_deg), MAX(slope_deg), MIN(inputs) "
                "FROM results GROUP BY family ORDER BY COUNT(*) DESC"
            ).fetchall()
            for family, count, lo, hi, inputs in summary:
                if not isinstance(family, str) or _BadText in (type(lo), type(hi)):
                    continue  # damaged rows: a family key or slopes that do not read
                try:
                    slope_range = [float(lo), float(hi)]
                except (TypeError, ValueError):
                    continue
                parsed = _json_object(inputs)
                if parsed is None:  # that row is damaged: any other of the family will do
                    for (other,) in self._db.execute(
                        "SELECT inputs FROM results WHERE family = ?", (family,)
                    ):
                        parsed = _json_object(other)
                        if parsed is not None:
                            break
                shared = {
                    k: v for k, v in (parsed or {}).items() if k not in ("slope_deg", "vy_mps")
                }
                out.append(
                    {
                        "family": family,
                        "rows": int(count),
                        "slope_deg_range": slope_range,
                        "inputs": shared,
                    }
                )
        return out

    def outcome_counts(self, family: str | None = None) -> dict[str, int]:
        """Rows per outcome."""
        sql = "SELECT outcome, COUNT(*) FROM results"
        args: tuple[Any, ...] = ()
        if family is not None:
            sql += " WHERE family = ?"
            args = (family,)
        with self._guard("counting the outcomes"):
            return {o: int(n) for o, n in self._db.execute(sql + " GROUP BY outcome", args)}

    # ------------------------------------------------------------------------- leases
    def claim(self, keys: Sequence[str], stale: Mapping[str, int] | None = None) -> Claim:
        """Lease some keys to this driver, in one write transaction.

        Each key is ``done`` (a valid result is stored), ``busy`` (leased by another driver
        that is alive and whose lease has not expired) or ``granted`` (now leased to this
        driver, until its result is put, :meth:`release` or the lease expires).

        Args:
            keys: Content keys.
            stale: Keys whose stored result is a failure to run again, with its attempts: a
                stored result counts as done only with more attempts than that.
        """
        keys = list(dict.fromkeys(keys))
        stale = stale or {}
        granted: list[str] = []
        busy: list[str] = []
        taken_over: list[str] = []
        dead: set[tuple[str, int, str]] = set()
        if not keys:
            return Claim(granted, {}, busy)
        now = time.time()
        with self._guard("taking leases"), self._transaction():
            done = {
                k: r
                for k, r in self._valid_results(keys).items()
                if k not in stale or r.attempts > stale[k]
            }
            leases: dict[str, tuple[str, int, str, float]] = {}
            for i in range(0, len(keys), _CHUNK):
                chunk = keys[i : i + _CHUNK]
                marks = ",".join("?" * len(chunk))
                for key, driver, pid, host, expires in self._db.execute(
                    "SELECT key, driver, pid, host, expires_unix_s FROM leases "
                    f"WHERE key IN ({marks})",
                    chunk,
                ):
                    leases[key] = (driver, pid, host, expires)
            for key in keys:
                if key in done:
                    continue
                lease = leases.get(key)
                if lease is None or lease[0] == self.driver_id:
                    granted.append(key)
                elif _lease_alive(*lease[1:], now=now, this_host=self.host):
                    busy.append(key)
                else:
                    granted.append(key)
                    taken_over.append(key)
                    dead.add(lease[:3])
            self._db.executemany(
                "INSERT OR REPLACE INTO leases (key, driver, pid, host, acquired_unix_s, "
                "expires_unix_s) VALUES (?, ?, ?, ?, ?, ?)",
                [
                    (k, self.driver_id, self.pid, self.host, now, now + self.lease_ttl_s)
                    for k in granted
                ],
            )
        if taken_over:
            holders = ", ".join(f"pid {pid} on {host}" for _, pid, host in sorted(dead))
            log.info(
                "took over %d tasks leased by a driver that is gone (%s)", len(taken_over), holders
            )
        return Claim(granted, done, busy, taken_over)

    def renew(self) -> None:
        """Extend this driver's leases by :attr:`lease_ttl_s` from now."""
        with self._guard("renewing leases"):
            self._db.execute(
                "UPDATE leases SET expires_unix_s = ? WHERE driver = ?",
                (time.time() + self.lease_ttl_s, self.driver_id),
            )

    def release(self) -> None:
        """Give up every lease of this driver."""
        with self._guard("releasing leases"):
            self._db.execute("DELETE FROM leases WHERE driver = ?", (self.driver_id,))

    def leases(self) -> list[dict[str, Any]]:
        """Every lease: key, driver, pid, host, acquired and expiry times [s since the epoch]."""
        with self._guard("reading the leases"):
            rows = self._db.execute(
                "SELECT key, driver, pid, host, acquired_unix_s, expires_unix_s FROM leases "
                "ORDER BY acquired_unix_s"
            ).fetchall()
        names = ("key", "driver", "pid", "host", "acquired_unix_s", "expires_unix_s")
        return [dict(zip(names, row, strict=True)) for row in rows]

    @contextlib.contextmanager
    def leasing(self) -> Iterator[None]:
        """Within the block, a heartbeat thread renews this driver's leases.

        At its end they are released (a failed release is logged: they then expire).
        """
        beat = None if self.path == ":memory:" else _Heartbeat(self)
        if beat is not None:
            beat.start()
        failed = False
        try:
            yield
        except BaseException:
            failed = True
            raise
        finally:
            if beat is not None:
                beat.stop()
            try:
                self.release()
            except StoreError as exc:
                # After a failure (a damaged store, most likely) its error says it all.
                (log.debug if failed else log.warning)(
                    "could not release the leases of this driver: %s", exc
                )

    # ---------------------------------------------------------------------- internals
    @contextlib.contextmanager
    def _transaction(self) -> Iterator[None]:
        """A write transaction (BEGIN IMMEDIATE: the write lock first, so no deadlock)."""
        self._db.execute("BEGIN IMMEDIATE")
        try:
            yield
        except BaseException:
            if self._db.in_transaction:
                self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")

    @contextlib.contextmanager
    def _guard(self, doing: str) -> Iterator[None]:
        """SQLite's errors as uavland's (a damaged file: :class:`StoreCorruptError`)."""
        try:
            yield
        except sqlite3.ProgrammingError:
            raise  # a bug of uavland's, not the file's
        except sqlite3.DatabaseError as exc:
            raise _translate(exc, self.path, doing) from exc


class _Heartbeat:
    """A daemon thread that renews a driver's leases every :data:`HEARTBEAT_S`.

    It has its own connection: a sqlite3 connection belongs to the thread that made it.
    """

    def __init__(self, store: ResultStore) -> None:
        self.path = store.path
        self.driver = store.driver_id
        self.ttl_s = store.lease_ttl_s
        self.interval_s = min(HEARTBEAT_S, store.lease_ttl_s / 6.0)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="uavland-leases", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()

    def _run(self) -> None:
        try:
            db = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S, isolation_level=None)
        except sqlite3.Error as exc:  # pragma: no cover - the main connection opened it
            log.warning("lease heartbeat: cannot open %s: %s", self.path, exc)
            return
        try:
            db.execute("PRAGMA synchronous=NORMAL")
            while not self._stop.wait(self.interval_s):
                try:
                    db.execute(
                        "UPDATE leases SET expires_unix_s = ? WHERE driver = ?",
                        (time.time() + self.ttl_s, self.driver),
                    )
                except sqlite3.Error as exc:
                    # The main connection reports a damaged store; a missed beat only lets
                    # the leases run towards their expiry.
                    log.debug("lease heartbeat failed: %s", exc)
        finally:
            db.close()


def _lease_alive(pid: Any, host: Any, expires: Any, *, now: float, this_host: str) -> bool:
    """Whether a lease's holder may still be working: not expired, and alive if on this host."""
    if isinstance(expires, bool) or not isinstance(expires, (int, float)) or expires < now:
        return False
    if host == this_host and isinstance(pid, int):
        return pid_alive(pid)
    return True


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host (a zombie, killed but not reaped, is dead)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # another user's: it exists
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True
    state = stat.rpartition(")")[2].split()[:1]
    return state not in (["Z"], ["X"])


# -------------------------------------------------------------------------- parsing rows
def _number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _BadRow("wrong type", f"{name} is {type(value).__name__} {value!r}")
    if not math.isfinite(value):
        raise _BadRow("wrong type", f"{name} is {value!r}")
    return float(value)


class _BadText(bytes):
    """A TEXT value that is not UTF-8 (damaged bytes inside a page SQLite can still read)."""


def _decode_text(raw: bytes) -> str | _BadText:
    """The connections' text factory: an undecodable value makes its row invalid.

    sqlite3's default factory would fail the whole query instead.
    """
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return _BadText(raw)


def _text(value: Any, name: str) -> str:
    if isinstance(value, _BadText):
        raise _BadRow("bad text", f"{name} is not UTF-8: {bytes(value[:20])!r}")
    if not isinstance(value, str):
        raise _BadRow("wrong type", f"{name} is {type(value).__name__} {value!r}")
    return value


def _json_object(value: Any) -> dict[str, Any] | None:
    if not isinstance(value, str):
        return None
    try:
        parsed = json.loads(value)
    except ValueError:
        return None
    return parsed if isinstance(parsed, dict) else None


def _result(row: Sequence[Any]) -> Result:
    """A result from ``key, outcome, message, metrics, wall_time_s, attempts, worker``.

    Raises:
        _BadRow: A value of the wrong type, metrics that are not a JSON object, or an
            outcome outside OUTCOMES.
    """
    key, outcome, message, metrics, wall_time_s, attempts, worker = row[:7]
    _text(key, "key")
    if not isinstance(outcome, str) or outcome not in OUTCOMES:
        raise _BadRow("invalid outcome", f"outcome {outcome!r}")
    if message is not None:
        _text(message, "message")
    parsed = _json_object(_text(metrics, "metrics"))
    if parsed is None:
        raise _BadRow("bad JSON", f"metrics {metrics[:40]!r} are not a JSON object")
    wall = _number(wall_time_s, "wall_time_s")
    if wall < 0.0:
        raise _BadRow("wrong type", f"wall_time_s is {wall!r}")
    if isinstance(attempts, bool) or not isinstance(attempts, int) or attempts < 1:
        raise _BadRow("wrong type", f"attempts is {attempts!r}")
    return Result(
        key=key,
        outcome=outcome,
        message=message,
        metrics=parsed,
        wall_time_s=wall,
        attempts=attempts,
        worker=_text(worker, "worker"),
        reused=True,
    )


def _stored_row(row: Sequence[Any]) -> StoredRow:
    """A StoredRow from :meth:`ResultStore.rows`'s columns (raises _BadRow)."""
    result = _result(row[:7])
    inputs = _json_object(_text(row[11], "inputs"))
    if inputs is None:
        raise _BadRow("bad JSON", f"inputs {row[11][:40]!r} are not a JSON object")
    return StoredRow(
        key=row[0],
        family=_text(row[7], "family"),
        kind=_text(row[8], "kind"),
        slope_deg=_number(row[9], "slope_deg"),
        vy_mps=_number(row[10], "vy_mps"),
        inputs=inputs,
        result=result,
        finished_unix_s=_number(row[12], "finished_unix_s"),
    )


def _full_row(row: Sequence[Any]) -> None:
    """Check a row of every column in :data:`_RESULT_COLUMNS` order (raises _BadRow)."""
    names = dict(zip(_RESULT_COLUMNS, row, strict=True))
    _stored_row([names[c] for c in _ROW_COLUMNS])
    _text(names["version"], "version")


# ----------------------------------------------------------------------- file handling
def _translate(exc: sqlite3.Error, path: str, doing: str, field: str = "--db") -> StoreError:
    """The uavland error for a SQLite error on the store ``path``."""
    code = getattr(exc, "sqlite_errorcode", None)
    primary = code & 0xFF if isinstance(code, int) else None
    text = " ".join(str(exc).split())
    if primary in _CORRUPT_CODES or "malformed" in text or "not a database" in text:
        return StoreCorruptError(path, f"SQLite: {text}", field)
    if primary == _BUSY_CODE or "locked" in text:
        return StoreError(
            path,
            f"{path!r} stayed locked by another process for {BUSY_TIMEOUT_S:g} s while "
            f"{doing}: {text}",
            field,
        )
    return StoreError(path, f"{path!r}: {doing} failed: SQLite: {text}", field)


def _header(path: Path) -> bytes:
    with path.open("rb") as f:
        return f.read(100)


def _inspect(path: Path, field: str = "--db") -> str:
    """What the file is, found without writing anything: ``new`` (absent, empty) or ``store``.

    Another application's file raises ForeignStoreError, a damaged one StoreCorruptError.
    """
    if not path.exists():
        return "new"
    if path.is_dir():
        raise ForeignStoreError(str(path), "it is a directory", field)
    if path.stat().st_size == 0:
        return "new"
    head = _header(path)
    if len(head) < 100 or not head.startswith(_MAGIC):
        raise ForeignStoreError(
            str(path),
            "it is not a SQLite file, or its first page is destroyed",
            field,
        )
    app = int.from_bytes(head[68:72], "big", signed=True)
    if app == APPLICATION_ID:
        return "store"  # the marker, in the header: nothing else to read
    if app != 0:
        raise ForeignStoreError(
            str(path),
            f"its SQLite application_id is {app:#010x}, a store's {APPLICATION_ID:#x}",
            field,
        )
    # A store of an earlier uavland (no marker), an empty SQLite file, or another
    # application's: look at its tables, read-only. A WAL-mode file without a WAL file is
    # read as immutable, so that not even SQLite's -shm and -wal files appear beside it.
    uri = path.resolve().as_uri() + "?mode=ro"
    wal_mode = head[18] == 2
    if wal_mode and not Path(f"{path}-wal").exists():
        uri += "&immutable=1"
    try:
        db = sqlite3.connect(uri, uri=True, timeout=BUSY_TIMEOUT_S)
        try:
            return _classify(db, str(path), field)
        finally:
            db.close()
    except sqlite3.DatabaseError as exc:
        raise _translate(exc, str(path), "reading its tables", field) from exc


def _classify(db: sqlite3.Connection, path: str, field: str = "--db") -> str:
    """``store`` (uavland's, marked or of an earlier uavland) or ``new`` (no tables at all).

    Another application's file raises ForeignStoreError.
    """
    app = int(db.execute("PRAGMA application_id").fetchone()[0])
    if app == APPLICATION_ID:
        return "store"
    if app != 0:
        raise ForeignStoreError(
            path, f"its SQLite application_id is {app:#010x}, a store's {APPLICATION_ID:#x}", field
        )
    tables = {
        str(r[0])
        for r in db.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'"
        )
    }
    if not tables:
        return "new"
    if tables <= _TABLES and {"meta", "results"} <= tables:
        columns = {str(r[1]) for r in db.execute("PRAGMA table_info(results)")}
        marker = dict(db.execute("SELECT name, value FROM meta").fetchall())
        if set(_RESULT_COLUMNS) <= columns and "schema" in marker:
            if marker.get("application", "uavland") == "uavland":
                return "store"
    shown = ", ".join(sorted(tables)[:8]) + (", ..." if len(tables) > 8 else "")
    raise ForeignStoreError(path, f"it holds the tables {shown}, not uavland's", field)


def _quick_check(db: sqlite3.Connection, full: bool = False) -> list[str]:
    """SQLite's integrity check; its messages, one line each (empty when healthy)."""
    pragma = "integrity_check" if full else "quick_check"
    rows = [" ".join(str(r[0]).split()) for r in db.execute(f"PRAGMA {pragma}")]
    return [] if rows == ["ok"] else rows


# ------------------------------------------------------------------- check and repair
@dataclass(frozen=True, slots=True)
class StoreReport:
    """What :func:`check_store` found.

    Attributes:
        path: The file.
        schema: Its schema version (None: empty file, a store to be).
        integrity: SQLite's ``integrity_check`` messages (empty: healthy), or why the file
            could not be read at all.
        table_rows: Rows the results table says it holds (None: that count fails).
        read: Rows read.
        valid: Of those, rows that parse with a valid outcome (what a sweep reuses).
        invalid: Rows that do not parse or hold an invalid outcome, by reason.
        invalid_keys: The first of their keys.
        unreadable: Rowids in damaged ranges that could not be read (at most that many
            rows are lost there).
        leases_live: Leases of live drivers (a sweep is using the store).
        leases_stale: Leases of dead or expired drivers (harmless: taken over).
    """

    path: str
    schema: str | None
    integrity: tuple[str, ...]
    table_rows: int | None
    read: int
    valid: int
    invalid: dict[str, int]
    invalid_keys: tuple[str, ...]
    unreadable: int
    leases_live: int
    leases_stale: int

    @property
    def healthy(self) -> bool:
        """No integrity message, no invalid or unreadable row."""
        return (
            not self.integrity
            and not self.invalid
            and not self.unreadable
            and self.table_rows == self.read
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "path": self.path,
            "healthy": self.healthy,
            "schema": self.schema,
            "integrity": list(self.integrity) or ["ok"],
            "table_rows": self.table_rows,
            "rows_read": self.read,
            "rows_valid": self.valid,
            "rows_invalid": sum(self.invalid.values()),
            "invalid_by_reason": dict(sorted(self.invalid.items())),
            "invalid_keys": list(self.invalid_keys),
            "rowids_unreadable": self.unreadable,
            "leases_live": self.leases_live,
            "leases_stale": self.leases_stale,
        }


@dataclass(frozen=True, slots=True)
class RepairReport:
    """What :func:`repair_store` did.

    Attributes:
        path: The store (now the fresh file, when repaired).
        repaired: Whether a fresh file replaced it (False: it was healthy, left alone).
        backup: Where the damaged original is kept (None: not repaired).
        kept: Rows copied into the fresh store.
        dropped: Rows left behind because they do not parse or hold an invalid outcome, by
            reason.
        unreadable: Rowids in damaged ranges that could not be read.
        before: The check of the original.
    """

    path: str
    repaired: bool
    backup: str | None
    kept: int
    dropped: dict[str, int]
    unreadable: int
    before: StoreReport

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {
            "path": self.path,
            "repaired": self.repaired,
            "backup": self.backup,
            "rows_kept": self.kept,
            "rows_dropped": sum(self.dropped.values()),
            "dropped_by_reason": dict(sorted(self.dropped.items())),
            "rowids_unreadable": self.unreadable,
            "before": self.before.to_dict(),
        }


@dataclass(slots=True)
class _Salvage:
    rows: list[tuple[Any, ...]] = field(default_factory=list)
    invalid: dict[str, int] = field(default_factory=dict)
    invalid_keys: list[str] = field(default_factory=list)
    unreadable: int = 0
    read: int = 0


def _salvage(db: sqlite3.Connection) -> _Salvage:
    """Every readable row, read by rowid windows.

    A window that fails is bisected down to single rowids, so that a damaged page loses only
    its own rows.
    """
    out = _Salvage()
    columns = ", ".join(_RESULT_COLUMNS)
    seen: set[str] = set()

    def take(rows: list[tuple[Any, ...]]) -> None:
        for row in rows:
            out.read += 1
            key = row[0]
            try:
                _full_row(row)
            except _BadRow as bad:
                out.invalid[bad.reason] = out.invalid.get(bad.reason, 0) + 1
                if len(out.invalid_keys) < 20:
                    out.invalid_keys.append(str(key))
                continue
            if key not in seen:
                seen.add(key)
                out.rows.append(tuple(row))

    def window(lo: int, hi: int) -> None:
        try:
            rows = db.execute(
                f"SELECT {columns} FROM results WHERE rowid BETWEEN ? AND ? ORDER BY rowid",
                (lo, hi),
            ).fetchall()
        except sqlite3.DatabaseError:
            if lo == hi:
                out.unreadable += 1
                return
            mid = (lo + hi) // 2
            window(lo, mid)
            window(mid + 1, hi)
            return
        take(rows)

    try:
        lo, hi = db.execute("SELECT MIN(rowid), MAX(rowid) FROM results").fetchone()
    except sqlite3.DatabaseError:
        lo = hi = None
    if lo is None or hi is None:
        # The ends cannot be read (or the table is empty): a plain scan, as far as it goes.
        rows: list[tuple[Any, ...]] = []
        try:
            for row in db.execute(f"SELECT {columns} FROM results"):
                rows.append(row)
        except sqlite3.DatabaseError:
            out.unreadable += 1
        take(rows)
        return out
    for start in range(int(lo), int(hi) + 1, _SALVAGE_WINDOW):
        window(start, min(start + _SALVAGE_WINDOW - 1, int(hi)))
    return out


def _existing(path: str | Path, field: str) -> Path:
    p = Path(path)
    if not p.is_file():
        raise ParameterError(field, f"no such file: {str(p)!r}")
    return p


def _open_read_only(p: Path) -> sqlite3.Connection:
    db = sqlite3.connect(p.resolve().as_uri() + "?mode=ro", uri=True, timeout=BUSY_TIMEOUT_S)
    db.text_factory = _decode_text
    return db


def check_store(path: str | Path, *, field: str = "FILE") -> StoreReport:
    """Check a results store without writing to it: integrity, rows, invalid rows, leases.

    Args:
        path: The store's file.
        field: The name of the argument in error messages.

    Raises:
        ParameterError: No such file.
        ForeignStoreError: It is not a uavland store (another application's SQLite file,
            or not SQLite).
    """
    p = _existing(path, field)
    empty = StoreReport(str(p), None, (), 0, 0, 0, {}, (), 0, 0, 0)
    try:
        if _inspect(p, field) == "new":
            return empty
    except StoreCorruptError as exc:
        return StoreReport(str(p), None, (exc.detail,), None, 0, 0, {}, (), 0, 0, 0)
    db = _open_read_only(p)
    try:
        try:
            row = db.execute("SELECT value FROM meta WHERE name = 'schema'").fetchone()
            schema = None if row is None else str(row[0])
        except sqlite3.DatabaseError as exc:
            schema = f"unreadable ({exc})"
        try:
            integrity = tuple(_quick_check(db, full=True))
        except sqlite3.DatabaseError as exc:
            integrity = (f"integrity_check failed: SQLite: {exc}",)
        try:
            table_rows: int | None = int(db.execute("SELECT COUNT(*) FROM results").fetchone()[0])
        except sqlite3.DatabaseError:
            table_rows = None
        salvage = _salvage(db)
        live = stale = 0
        try:
            host_name, now = socket.gethostname(), time.time()
            for pid, host, expires in db.execute("SELECT pid, host, expires_unix_s FROM leases"):
                if _lease_alive(pid, host, expires, now=now, this_host=host_name):
                    live += 1
                else:
                    stale += 1
        except sqlite3.DatabaseError:
            pass  # a store of an earlier uavland has no leases table; a damaged one says so
    finally:
        db.close()
    return StoreReport(
        path=str(p),
        schema=schema,
        integrity=integrity,
        table_rows=table_rows,
        read=salvage.read,
        valid=len(salvage.rows),
        invalid=salvage.invalid,
        invalid_keys=tuple(salvage.invalid_keys),
        unreadable=salvage.unreadable,
        leases_live=live,
        leases_stale=stale,
    )


def repair_store(path: str | Path, *, field: str = "FILE") -> RepairReport:
    """Save every readable valid row of a damaged store into a fresh file at its path.

    The original (with its ``-wal`` file, if any) is renamed ``FILE.corrupt-YYYYmmddTHHMMSS``
    and kept; the fresh store is written beside it first and renamed into place, so an
    interrupted repair leaves the original where it was. A healthy store is left alone.

    Args:
        path: The store's file.
        field: The name of the argument in error messages.

    Raises:
        ParameterError: No such file.
        ForeignStoreError: It is not a uavland store.
        StoreError: A sweep is using it (live leases), or it cannot be told to be a uavland
            store because nothing in it can be read.
    """
    p = _existing(path, field)
    before = check_store(p, field=field)
    if before.healthy:
        return RepairReport(str(p), False, None, before.valid, {}, 0, before)
    if before.leases_live:
        raise StoreError(
            str(p),
            f"{str(p)!r} is in use: {before.leases_live} tasks are leased by a running sweep; "
            "stop it (or wait for it) before repairing",
            field,
        )
    head = _header(p)
    marked = len(head) >= 72 and int.from_bytes(head[68:72], "big") == APPLICATION_ID
    if before.schema is None and not marked:
        raise StoreError(
            str(p),
            f"nothing in {str(p)!r} can be read, not even whether it is a uavland store "
            f"({'; '.join(before.integrity)}): move it aside yourself",
            field,
        )
    salvage = _Salvage()
    try:
        db = _open_read_only(p)
        try:
            salvage = _salvage(db)
        finally:
            db.close()
    except sqlite3.DatabaseError:
        pass  # nothing readable: the fresh store is empty
    fresh = p.with_name(f"{p.name}.repair-{os.getpid()}")
    for leftover in (fresh, Path(f"{fresh}-wal"), Path(f"{fresh}-shm")):
        leftover.unlink(missing_ok=True)
    store = ResultStore(fresh, check=False)
    try:
        with store._guard("writing the fresh store"), store._transaction():
            store._db.executemany(
                f"INSERT OR IGNORE INTO results ({', '.join(_RESULT_COLUMNS)}) VALUES "
                f"({', '.join('?' * len(_RESULT_COLUMNS))})",
                salvage.rows,
            )
    finally:
        store.close()  # the last connection: its WAL is checkpointed into the file
    stamp = time.strftime("%Y%m%dT%H%M%S")
    backup = p.with_name(f"{p.name}.corrupt-{stamp}")
    n = 1
    while backup.exists():
        n += 1
        backup = p.with_name(f"{p.name}.corrupt-{stamp}-{n}")
    os.replace(p, backup)
    for suffix in ("-wal", "-shm"):
        side = Path(f"{p}{suffix}")
        if side.exists():
            os.replace(side, Path(f"{backup}{suffix}"))
    os.replace(fresh, p)
    return RepairReport(
        path=str(p),
        repaired=True,
        backup=str(backup),
        kept=len(salvage.rows),
        dropped=salvage.invalid,
        unreadable=salvage.unreadable,
        before=before,
    )


__all__ = [
    "APPLICATION_ID",
    "HEARTBEAT_S",
    "LEASE_TTL_S",
    "SCHEMA_VERSION",
    "Claim",
    "RepairReport",
    "ResultStore",
    "StoreReport",
    "StoredRow",
    "check_store",
    "pid_alive",
    "repair_store",
]
