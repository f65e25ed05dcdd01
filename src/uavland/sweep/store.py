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
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uavland.errors import ParameterError
from uavland.sweep.tasks import Result, Task, canonical_json

#: Schema version, stored in the ``meta`` table; a store of another version is refused.
SCHEMA_VERSION = 1
#: How long a writer waits for another process's transaction [s].
BUSY_TIMEOUT_S = 30.0

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS results (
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
);
CREATE INDEX IF NOT EXISTS results_family ON results (family, slope_deg, vy_mps);
"""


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


class ResultStore:
    """A SQLite results store (use as a context manager, or call :meth:`close`).

    Args:
        path: The database file (created if absent), or ``":memory:"``.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = str(path)
        if self.path != ":memory:":
            parent = Path(self.path).resolve().parent
            if not parent.is_dir():
                raise ParameterError("--db", f"directory {str(parent)!r} does not exist")
        try:
            self._db = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S, isolation_level=None)
            self._db.execute("PRAGMA journal_mode=WAL")
            # NORMAL in WAL mode: a committed row survives a killed process (only a power
            # loss can take back the last transactions).
            self._db.execute("PRAGMA synchronous=NORMAL")
            self._db.executescript(_SCHEMA)
            row = self._db.execute("SELECT value FROM meta WHERE name = 'schema'").fetchone()
        except sqlite3.DatabaseError as exc:
            raise ParameterError("--db", f"{self.path!r} is not a results store: {exc}") from exc
        if row is None:
            self._db.execute(
                "INSERT OR IGNORE INTO meta (name, value) VALUES ('schema', ?)",
                (str(SCHEMA_VERSION),),
            )
        elif int(row[0]) != SCHEMA_VERSION:
            raise ParameterError(
                "--db", f"{self.path!r} has schema {row[0]}, this uavland reads {SCHEMA_VERSION}"
            )

    # ------------------------------------------------------------------------- access
    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the connection."""
        self._db.close()

    def __len__(self) -> int:
        return int(self._db.execute("SELECT COUNT(*) FROM results").fetchone()[0])

    def __contains__(self, key: object) -> bool:
        return (
            self._db.execute("SELECT 1 FROM results WHERE key = ?", (key,)).fetchone() is not None
        )

    def get(self, key: str) -> Result | None:
        """The stored result of a key, or None."""
        found = self.get_many([key])
        return found.get(key)

    def get_many(self, keys: Iterable[str]) -> dict[str, Result]:
        """The stored results of some keys (absent keys are left out)."""
        keys = list(keys)
        out: dict[str, Result] = {}
        for i in range(0, len(keys), 500):
            chunk = keys[i : i + 500]
            marks = ",".join("?" * len(chunk))
            for row in self._db.execute(
                "SELECT key, outcome, message, metrics, wall_time_s, attempts, worker "
                f"FROM results WHERE key IN ({marks})",
                chunk,
            ):
                out[row[0]] = _result(row)
        return out

    def put(self, task: Task, result: Result) -> None:
        """Record (or replace) the result of a task, committed at once."""
        inputs = task.inputs()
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

    def keys(self) -> list[str]:
        """Every key in the store."""
        return [r[0] for r in self._db.execute("SELECT key FROM results ORDER BY key")]

    def rows(self, family: str | None = None) -> Iterator[StoredRow]:
        """The rows, of one family or all, ordered by family, slope and vy."""
        sql = (
            "SELECT key, outcome, message, metrics, wall_time_s, attempts, worker, family, "
            "kind, slope_deg, vy_mps, inputs, finished_unix_s FROM results"
        )
        args: tuple[Any, ...] = ()
        if family is not None:
            sql += " WHERE family = ?"
            args = (family,)
        sql += " ORDER BY family, slope_deg, vy_mps"
        for row in self._db.execute(sql, args):
            yield StoredRow(
                key=row[0],
                family=row[7],
                kind=row[8],
                slope_deg=float(row[9]),
                vy_mps=float(row[10]),
                inputs=json.loads(row[11]),
                result=_result(row[:7]),
                finished_unix_s=float(row[12]),
            )

    def families(self) -> list[dict[str, Any]]:
        """One summary per family: key, row count, slope range and the shared inputs."""
        out = []
        for family, count, lo, hi, inputs in self._db.execute(
            "SELECT family, COUNT(*), MIN(slope_deg), MAX(slope_deg), MIN(inputs) "
            "FROM results GROUP BY family ORDER BY COUNT(*) DESC"
        ):
            shared = {
                k: v for k, v in json.loads(inputs).items() if k not in ("slope_deg", "vy_mps")
            }
            out.append(
                {
                    "family": family,
                    "rows": int(count),
                    "slope_deg_range": [float(lo), float(hi)],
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
        return {o: int(n) for o, n in self._db.execute(sql + " GROUP BY outcome", args)}


def _result(row: Any) -> Result:
    return Result(
        key=row[0],
        outcome=row[1],
        message=row[2],
        metrics=json.loads(row[3]),
        wall_time_s=float(row[4]),
        attempts=int(row[5]),
        worker=row[6],
        reused=True,
    )


__all__ = ["SCHEMA_VERSION", "ResultStore", "StoredRow"]
