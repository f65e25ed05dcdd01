"""The results store heals or refuses: bad rows, a damaged file, a foreign file, two drivers.

Every sweep here is the synthetic map of :mod:`uavland.sweep.synthetic` (no physics), so each
fault costs milliseconds; the two-driver tests start real driver processes on one store.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import random
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from uavland.cli import main
from uavland.errors import ForeignStoreError, ParameterError, StoreCorruptError
from uavland.sweep.boundary import stability_boundary
from uavland.sweep.executors import InlineExecutor
from uavland.sweep.options import SweepOptions
from uavland.sweep.progress import Progress
from uavland.sweep.runner import Runner
from uavland.sweep.store import APPLICATION_ID, ResultStore, check_store
from uavland.sweep.tasks import FunctionTask

SYNTH = "uavland.sweep.synthetic:intervals"
#: The synthetic map of the sweeps: two stable bands that move with the slope.
MAP = {"stable": [[-1.234, 1.5], [2.0, 2.6]], "tilt": 0.05}
SWEEP = {
    "slopes_deg": [0.0, 2.0, 4.0, 6.0],
    "vy_range": (-3.0, 3.0),
    "resolution": 0.01,
    "function": SYNTH,
    "options": SweepOptions(executor="inline", progress=False),
}
#: Exit statuses of the command line (docs/cli.rst).
EXIT_OK, EXIT_PROBLEMS, EXIT_BAD_INPUT = 0, 1, 2
#: Bytes of random data written inside a store to damage it (as the measured fault did).
DAMAGE_BYTES = 8192
#: Wall-clock bound of one driver process of the two-driver tests [s]: each does about 2 s
#: of work (176 tasks of 20 ms, split) after 1 to 2 s of imports; ten times that is a hang.
DRIVER_TIMEOUT_S = 60.0
#: Tasks the first driver of the kill test finishes before it stalls in the next one.
STALL_AFTER = 20
#: The store's row count unchanged this long [s]: the second driver waits for held tasks (its
#: own take 20 ms each, and it polls the held ones every 0.25 s).
STILL_S = 1.0


def _boundaries(result: object) -> list[dict]:
    return json.loads(result.to_json())["boundaries"]  # type: ignore[attr-defined]


def _sweep(db: Path | ResultStore | None, **params: object) -> object:
    options = SweepOptions(executor="inline", progress=False, db=db)
    return stability_boundary(function_params={**MAP, **params}, **{**SWEEP, "options": options})


def _fingerprint(path: Path, scratch: Path) -> tuple[str, int, list[str], str]:
    """Bytes, mtime, the files beside it, and its journal mode.

    The journal mode is read from a copy in ``scratch`` (it lives in the file's bytes), since
    opening a WAL-mode file makes SQLite create ``-wal`` and ``-shm`` files beside it.
    """
    data = path.read_bytes()
    beside = sorted(p.name for p in path.parent.iterdir())
    mode = "not SQLite"
    if data[:16] == b"SQLite format 3\x00":
        copy = scratch / f"copy-{len(list(scratch.iterdir()))}.db"
        copy.write_bytes(data)
        db = sqlite3.connect(copy)
        mode = db.execute("PRAGMA journal_mode").fetchone()[0]
        db.close()
    return hashlib.sha256(data).hexdigest(), path.stat().st_mtime_ns, beside, mode


def _damage(path: Path, seed: int = 1, at: float = 0.5) -> None:
    """Write DAMAGE_BYTES random bytes at a fraction ``at`` of the file (past its header)."""
    size = path.stat().st_size
    assert size > 3 * DAMAGE_BYTES, "the store is too small to damage inside"
    with path.open("r+b") as f:
        f.seek(int(size * at))
        f.write(random.Random(seed).randbytes(DAMAGE_BYTES))


# ---------------------------------------------------------------------------- bad rows
def test_rows_that_do_not_parse_are_recomputed_with_one_warning(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    db = tmp_path / "r.sqlite"
    clean = _boundaries(_sweep(db))
    with sqlite3.connect(db) as raw:
        n_rows = raw.execute("SELECT COUNT(*) FROM results").fetchone()[0]
        rowids = [r[0] for r in raw.execute("SELECT rowid FROM results ORDER BY rowid")]
        damage = {
            "metrics = '{bad'": rowids[:3],  # bad JSON
            "metrics = '[1, 2]'": rowids[3:4],  # JSON, not an object
            "wall_time_s = 'slow'": rowids[4:5],  # wrong types
            "attempts = 'x'": rowids[5:6],
            "message = x'00ff'": rowids[6:7],  # a blob
            # an outcome no task gives: before, it was reused and moved the boundary
            "outcome = 'maybe'": rowids[7:12],
        }
        for assignment, ids in damage.items():
            for rowid in ids:
                raw.execute(f"UPDATE results SET {assignment} WHERE rowid = ?", (rowid,))
    n_bad = sum(len(ids) for ids in damage.values())
    logger = logging.getLogger("uavland.sweep")
    caplog.set_level(logging.INFO, logger="uavland.sweep")
    # the command line's tests may have stopped its propagation to caplog's root handler
    own = not logger.propagate
    if own:
        logger.addHandler(caplog.handler)
    try:
        again = _sweep(db)
    finally:
        if own:
            logger.removeHandler(caplog.handler)
    assert _boundaries(again) == clean
    stats = again.stats  # type: ignore[attr-defined]
    assert stats.n_ran == n_bad and stats.n_reused == n_rows - n_bad
    warnings = [
        r for r in caplog.records if r.name == "uavland.sweep" and r.levelno >= logging.WARNING
    ]
    assert len(warnings) == 1, [r.getMessage() for r in warnings]
    assert f"discarded {n_bad} rows" in warnings[0].getMessage()
    # overwritten: the store is whole again, and a third run reuses everything
    report = check_store(db)
    assert report.healthy and report.valid == n_rows
    assert _sweep(db).stats.n_ran == 0  # type: ignore[attr-defined]


# ---------------------------------------------------------------------- damaged file
def _big_store(path: Path) -> int:
    """A store of a few hundred rows (big enough to damage inside); its row count."""
    with ResultStore(path) as store:
        Runner(InlineExecutor(), store, progress=Progress(False)).map(_big_tasks())
    return len(_big_tasks())


def _big_tasks() -> list[FunctionTask]:
    # a long list of speeds that never match makes each row's inputs about 1 kB
    never = [100.0 + k for k in range(60)]
    return [FunctionTask.create(SYNTH, 0.0, 0.01 * i, raise_at=never) for i in range(400)]


def test_a_damaged_file_is_refused_with_how_to_recover(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = tmp_path / "r.sqlite"
    n_rows = _big_store(db)
    _damage(db)
    with pytest.raises(StoreCorruptError) as caught:
        ResultStore(db)  # PRAGMA quick_check at open
    message = str(caught.value)
    assert "damaged" in message and "--db" in message
    assert f"uavland store check {db}" in message and f"uavland store repair {db}" in message
    # the command line: exit status 2 and that message on one line, before any landing
    status = main(["boundary", "--slopes", "0", "--db", str(db), "--executor", "inline", "--quiet"])
    assert status == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "uavland store repair" in err[0]
    # check: problems (exit 1), what is readable
    assert main(["store", "check", str(db), "--json"]) == EXIT_PROBLEMS
    report = json.loads(capsys.readouterr().out)
    assert not report["healthy"] and report["rows_read"] < n_rows
    # repair: the readable rows in a fresh store, the original kept
    assert main(["store", "repair", str(db), "--json"]) == EXIT_OK
    repaired = json.loads(capsys.readouterr().out)
    assert repaired["repaired"] and 0 < repaired["rows_kept"] < n_rows
    backup = Path(repaired["backup"])
    assert backup.name.startswith("r.sqlite.corrupt-") and backup.stat().st_size > 0
    assert main(["store", "check", str(db)]) == EXIT_OK
    assert "healthy" in capsys.readouterr().out
    with ResultStore(db) as store:
        assert len(store) == repaired["rows_kept"]


def test_damage_met_mid_sweep_is_the_uavland_error(tmp_path: Path) -> None:
    db = tmp_path / "r.sqlite"
    _big_store(db)
    # damage after the open check passed (check=False stands in for damage done later):
    # DAMAGE_BYTES of random bytes over the root pages of the results table and its key index,
    # which every read of a result goes through
    store = ResultStore(db, check=False)
    with sqlite3.connect(db) as raw:
        page_size = raw.execute("PRAGMA page_size").fetchone()[0]
        roots = sorted(
            r[0]
            for r in raw.execute(
                "SELECT rootpage FROM sqlite_master WHERE tbl_name = 'results' AND sql IS NULL "
                "OR name = 'results'"
            )
        )
    raw.close()
    noise = random.Random(1).randbytes(DAMAGE_BYTES)
    with db.open("r+b") as f:
        for i, page in enumerate(roots):
            f.seek((page - 1) * page_size)
            f.write(noise[i * page_size : (i + 1) * page_size])
    # (a random first byte is rarely a b-tree page type: this seed gives none)
    assert not {noise[i * page_size] for i in range(len(roots))} & {2, 5, 10, 13}
    try:
        with pytest.raises(StoreCorruptError, match="uavland store repair"):
            Runner(InlineExecutor(), store, progress=Progress(False)).map(_big_tasks())
    finally:
        store.close()
    assert issubclass(StoreCorruptError, ParameterError)  # the command line's exit status 2


def test_repair_keeps_every_valid_row_and_says_what_was_lost(tmp_path: Path) -> None:
    db = tmp_path / "r.sqlite"
    clean = _boundaries(_sweep(db))
    with sqlite3.connect(db) as raw:
        n_rows = raw.execute("SELECT COUNT(*) FROM results").fetchone()[0]
        raw.execute("UPDATE results SET metrics = '{bad' WHERE rowid IN (1, 2)")
        raw.execute("UPDATE results SET outcome = 'maybe' WHERE rowid = 3")
    assert main(["store", "check", str(db)]) == EXIT_PROBLEMS
    assert main(["store", "repair", str(db)]) == EXIT_OK
    with ResultStore(db) as store:
        assert len(store) == n_rows - 3
    backups = _backups(tmp_path)
    with ResultStore(backups[0]) as kept:
        assert len(backups) == 1 and len(kept) == n_rows
    again = _sweep(db)
    assert _boundaries(again) == clean and again.stats.n_ran == 3  # type: ignore[attr-defined]
    assert main(["store", "repair", str(db)]) == EXIT_OK  # healthy: left alone
    assert len(_backups(tmp_path)) == 1


def _backups(folder: Path) -> list[Path]:
    """The kept originals (their -wal and -shm files, if any, are moved beside them)."""
    found = folder.glob("r.sqlite.corrupt-*")
    return [p for p in found if not p.name.endswith(("-wal", "-shm"))]


# ---------------------------------------------------------------------- foreign file
def _foreign_sqlite(path: Path, journal_mode: str, application_id: int = 0) -> None:
    with sqlite3.connect(path) as db:
        db.execute(f"PRAGMA journal_mode={journal_mode}")
        db.execute(f"PRAGMA application_id={application_id}")
        db.execute("CREATE TABLE people (name TEXT)")
        db.execute("INSERT INTO people VALUES ('ada')")
    db.close()


@pytest.mark.parametrize(
    "kind", ["sqlite-delete", "sqlite-wal", "sqlite-other-application-id", "text", "meta-only"]
)
def test_a_foreign_file_is_refused_before_anything_is_written(
    tmp_path: Path, kind: str, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "theirs.db"
    if kind == "sqlite-delete":
        _foreign_sqlite(path, "delete")
    elif kind == "sqlite-wal":
        _foreign_sqlite(path, "wal")
    elif kind == "sqlite-other-application-id":
        _foreign_sqlite(path, "delete", application_id=0x12345678)
    elif kind == "meta-only":  # a table named like one of ours is not enough
        with sqlite3.connect(path) as db:
            db.execute("CREATE TABLE meta (name TEXT PRIMARY KEY, value TEXT NOT NULL)")
        db.close()
    else:
        path.write_text("name,age\nada,36\n" * 200)
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    before = _fingerprint(path, scratch)
    time.sleep(0.01)  # a write now would show in the mtime
    with pytest.raises(ForeignStoreError, match="not a uavland results store"):
        ResultStore(path)
    status = main(
        ["boundary", "--slopes", "0", "--db", str(path), "--executor", "inline", "--quiet"]
    )
    assert status == EXIT_BAD_INPUT
    assert "left untouched" in capsys.readouterr().err
    assert main(["store", "check", str(path)]) == EXIT_BAD_INPUT
    assert main(["store", "repair", str(path)]) == EXIT_BAD_INPUT
    assert _fingerprint(path, scratch) == before


def test_a_new_path_an_empty_file_and_an_older_store_are_taken(tmp_path: Path) -> None:
    new = tmp_path / "new.sqlite"
    empty = tmp_path / "empty.sqlite"
    empty.touch()
    for path in (new, empty):
        with ResultStore(path) as store:
            assert len(store) == 0
        with sqlite3.connect(path) as db:
            assert db.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
            assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        db.close()
    # a store of an earlier uavland: uavland's tables, no marker, no leases table
    older = tmp_path / "older.sqlite"
    with ResultStore(older) as store:
        store.put(*_one_result())
    with sqlite3.connect(older) as db:
        db.execute("DROP TABLE leases")
        db.execute("PRAGMA application_id = 0")
        db.execute("DELETE FROM meta WHERE name = 'application'")
    db.close()
    with ResultStore(older) as store:
        assert len(store) == 1
        assert store.claim(["k"]).granted == ["k"]  # the leases table is back
    with sqlite3.connect(older) as db:
        assert db.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    db.close()


def _one_result() -> tuple[FunctionTask, object]:
    from uavland.sweep.tasks import Result

    task = FunctionTask.create(SYNTH, 0.0, 0.0)
    return task, Result(task.key, "stable", {}, None, 0.01, "h:1")


# ----------------------------------------------------------------------- two drivers
COUNTED = '''
"""The synthetic map, counting its executions in a log file (one line per execution).

With STALL_AFTER=N in the environment, the process's execution N + 1 writes STALL_MARK and
sleeps for an hour, holding its task's lease until it is killed.
"""
import os
import time

from uavland.sweep.synthetic import intervals

_DONE = [0]


def counted(slope_deg, vy, log, **params):
    outcome = intervals(slope_deg, vy, **params)
    stall = os.environ.get("STALL_AFTER")
    if stall is not None and _DONE[0] >= int(stall):
        with open(os.environ["STALL_MARK"], "w") as f:
            f.write(f"{slope_deg!r} {vy!r}")
        time.sleep(3600.0)
    fd = os.open(log, os.O_WRONLY | os.O_APPEND | os.O_CREAT)
    os.write(fd, f"{os.getpid()} {slope_deg!r} {vy!r}\\n".encode())
    os.close(fd)
    _DONE[0] += 1
    return outcome
'''

DRIVER = """
import json
import sys

from uavland.sweep.boundary import stability_boundary
from uavland.sweep.options import SweepOptions

if __name__ == "__main__":
    db, log = sys.argv[1], sys.argv[2]
    result = stability_boundary(
        slopes_deg=[0.0, 2.0, 4.0, 6.0],
        vy_range=(-3.0, 3.0),
        resolution=0.01,
        function="counted:counted",
        function_params={**MAP, "delay": 0.02, "log": log},
        options=SweepOptions(executor="inline", db=db, progress=False),
    )
    print(result.to_json())
""".replace("**MAP", ", ".join(f"{k!r}: {v!r}" for k, v in MAP.items()))


def _drivers_dir(tmp_path: Path) -> Path:
    (tmp_path / "counted.py").write_text(COUNTED)
    (tmp_path / "driver.py").write_text(DRIVER)
    return tmp_path


def _start(folder: Path, db: Path, log: Path, **env: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, str(folder / "driver.py"), str(db), str(log)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "CI": "true", **env},
        start_new_session=True,
    )


def _stop(proc: subprocess.Popen[str]) -> None:
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)


def _executions(log: Path) -> list[str]:
    return log.read_text().splitlines() if log.exists() else []


@pytest.fixture(scope="module")
def reference() -> tuple[list[dict], int]:
    """One driver's table, in this process, and its task count."""
    result = _sweep(None)
    return _boundaries(result), result.stats.n_ran  # type: ignore[attr-defined]


def test_two_drivers_on_one_store_split_the_work(
    tmp_path: Path, reference: tuple[list[dict], int]
) -> None:
    table, n_tasks = reference
    folder = _drivers_dir(tmp_path)
    db, log = tmp_path / "shared.sqlite", tmp_path / "executions.log"
    ResultStore(db).close()  # created once, so both drivers open a store
    procs = [_start(folder, db, log), _start(folder, db, log)]
    try:
        outs = [p.communicate(timeout=DRIVER_TIMEOUT_S) for p in procs]
    finally:
        for p in procs:
            _stop(p)
    for p, (_, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err
    runs = [json.loads(out) for out, _ in outs]
    for run in runs:
        assert run["boundaries"] == table  # bit-identical to one driver's
    ran = [run["run"]["ran"] for run in runs]
    # A driver waiting for the other's leased tasks speculates (runs what its search will
    # likely ask next): beyond the search's tasks it may run some the search never asks.
    extra = sum(ran) - n_tasks
    assert 0 <= extra <= sum(run["run"]["speculated"] for run in runs), ran
    executions = _executions(log)
    assert len(executions) == len(set(executions)) == sum(ran)  # every task once, not twice
    assert min(ran) > 0, ran  # both did work
    for run in runs:  # each asked every task once: run, run on speculation, or reused
        r = run["run"]
        assert r["ran"] - r["speculated"] + r["speculated_used"] + r["reused"] == n_tasks, r
    with ResultStore(db) as store:
        assert len(store) == sum(ran) and store.leases() == []  # released at the end


def test_a_killed_driver_s_leased_task_is_taken_over(
    tmp_path: Path, reference: tuple[list[dict], int]
) -> None:
    table, n_tasks = reference
    folder = _drivers_dir(tmp_path)
    db, log, mark = tmp_path / "shared.sqlite", tmp_path / "executions.log", tmp_path / "stalled"
    ResultStore(db).close()
    # the first driver stalls in its task STALL_AFTER + 1, holding its lease, and is killed
    first = _start(folder, db, log, STALL_AFTER=str(STALL_AFTER), STALL_MARK=str(mark))
    second = None
    try:
        deadline = time.monotonic() + DRIVER_TIMEOUT_S
        while not mark.exists() and time.monotonic() < deadline and first.poll() is None:
            time.sleep(0.05)
        assert mark.exists(), first.communicate()[1] if first.poll() is not None else "no stall"
        with ResultStore(db) as store:
            held = [lease for lease in store.leases() if lease["pid"] == first.pid]
        assert held, "the stalled driver holds no lease"
        second = _start(folder, db, log)
        # until the second has done what it can and waits for the held tasks
        rows, still_since = -1, time.monotonic()
        while time.monotonic() < deadline and second.poll() is None:
            with ResultStore(db) as store:
                now_rows = len(store)
            if now_rows != rows:
                rows, still_since = now_rows, time.monotonic()
            elif rows > STALL_AFTER and time.monotonic() - still_since > STILL_S:
                break
            time.sleep(0.1)
        assert second.poll() is None, "the second driver did not wait for the held tasks"
        with ResultStore(db) as store:
            by_first = sum(r.result.worker.endswith(f":{first.pid}") for r in store.rows())
        os.kill(first.pid, signal.SIGKILL)
        first.wait(timeout=10)
        out, err = second.communicate(timeout=DRIVER_TIMEOUT_S)
        assert second.returncode == 0, err
    finally:
        _stop(first)
        if second is not None:
            _stop(second)
    run = json.loads(out)
    assert run["boundaries"] == table
    r = run["run"]  # the second asked every task once: run, run on speculation, or reused
    assert r["ran"] - r["speculated"] + r["speculated_used"] + r["reused"] == n_tasks, r
    with ResultStore(db) as store:
        # nothing the first stored ran again; beyond the search's tasks, only speculation's
        assert len(store) == by_first + r["ran"] and store.leases() == []
        assert n_tasks <= len(store) <= n_tasks + r["speculated"]
        workers = {row.key: row.result.worker for row in store.rows()}
    for lease in held:  # the killed driver's tasks, finished by the second
        assert workers[lease["key"]].endswith(f":{second.pid}")
    # Every task ran to its end once, but for a task the first driver had finished and not
    # yet stored when it stalled in the next one (the inline executor runs a claimed pair
    # before it stores either): that one result died with it and ran again.
    executions = _executions(log)
    assert sum(1 for line in executions if line.startswith(f"{first.pid} ")) == STALL_AFTER
    assert STALL_AFTER - by_first in (0, 1)
    assert len(executions) == by_first + r["ran"] + (STALL_AFTER - by_first)
