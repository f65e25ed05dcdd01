"""The live replay's server listens on 127.0.0.1 only, unless asked, and ends with uavland.

Each test saves a short drop, starts ``uavland replay FILE --open`` in a session of its own,
reads the listening sockets of every process of that session from ``/proc/net/tcp`` and
``/proc/net/tcp6``, then ends the command by PID and requires the server gone within
:data:`GONE_WITHIN_S`. Every server here listens on 127.0.0.1 except the one test that asks
for another address; that one binds the loopback address 127.0.0.2 (still this machine only).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("meshcat")

#: The guarantee: the server is gone this long after its uavland process [s] (it watches its
#: parent through a pidfd and ends at once).
GONE_WITHIN_S = 5.0
#: Time allowed for the server to start and listen [s], generous for a loaded machine.
START_WITHIN_S = 60.0
COMMAND = [sys.executable, "-m", "uavland"]


@pytest.fixture(scope="module")
def saved_drop(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("replay") / "drop.npz"
    subprocess.run(
        [*COMMAND, "drop", "--duration", "0.02", "--save", str(path)],
        check=True,
        capture_output=True,
    )
    return path


def _group(pgid: int) -> list[int]:
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == pgid and fields[0] != "Z":
                pids.append(int(entry.name))
    return pids


def _socket_inodes(pid: int) -> set[int]:
    inodes = set()
    try:
        for fd in (Path("/proc") / str(pid) / "fd").iterdir():
            target = os.readlink(fd)
            if target.startswith("socket:["):
                inodes.add(int(target[8:-1]))
    except OSError:
        pass
    return inodes


def _address(hex_address: str) -> str:
    """``/proc/net/tcp``'s ``0100007F`` (little-endian words) as ``127.0.0.1``."""
    raw = bytes.fromhex(hex_address)
    if len(raw) == 4:
        return ".".join(str(b) for b in reversed(raw))
    words = [raw[i : i + 4][::-1] for i in range(0, 16, 4)]
    return ":".join(b"".join(words).hex()[i : i + 4] for i in range(0, 32, 4))


def _listening(pids: list[int]) -> list[tuple[str, int]]:
    """(address, port) of every listening TCP socket of the processes."""
    inodes = set().union(*(_socket_inodes(p) for p in pids)) if pids else set()
    found = []
    for table in ("tcp", "tcp6"):
        lines = Path(f"/proc/net/{table}").read_text().splitlines()[1:]
        for line in lines:
            fields = line.split()
            local, state, inode = fields[1], fields[3], int(fields[9])
            if state == "0A" and inode in inodes:  # 0A: TCP_LISTEN
                address, port = local.split(":")
                found.append((_address(address), int(port, 16)))
    return found


def _kill_group(pgid: int) -> None:
    # The server runs in a session of its own: found through its --parent argument.
    for pid in _server_pids(pgid):
        os.kill(pid, signal.SIGKILL)
    try:
        os.killpg(pgid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def _server_pids(parent: int) -> list[int]:
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                cmdline = (entry / "cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            if b"uavland.viz.meshcat_server" in cmdline and str(parent).encode() in cmdline:
                pids.append(int(entry.name))
    return pids


def _listening_of_replay(proc: subprocess.Popen[bytes]) -> list[tuple[str, int]]:
    return _listening(_group(proc.pid) + _server_pids(proc.pid))


def _start_replay(
    drop: Path, *extra: str
) -> tuple[subprocess.Popen[bytes], list[tuple[str, int]], str]:
    """Start ``uavland replay --open``: the process, its listening sockets, the URL printed."""
    proc = subprocess.Popen(
        [*COMMAND, "replay", str(drop), "--open", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    deadline = time.monotonic() + START_WITHIN_S
    # Two listening sockets: the web server and Meshcat's ZMQ socket.
    while len(listening := _listening_of_replay(proc)) < 2:
        if proc.poll() is not None or time.monotonic() > deadline:
            _kill_group(proc.pid)
            pytest.fail(f"no replay server: {proc.communicate(timeout=10)[1].decode()}")
        time.sleep(0.2)
    assert proc.stdout is not None
    return proc, listening, proc.stdout.readline().decode().strip()


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_server_binds_loopback_and_ends_with_uavland(saved_drop: Path, sig: int) -> None:
    proc, listening, url = _start_replay(saved_drop)
    try:
        assert all(address == "127.0.0.1" for address, _ in listening), listening
        assert url.startswith("http://127.0.0.1:"), url
        servers = _server_pids(proc.pid)
        assert servers
        os.kill(proc.pid, sig)
        proc.communicate(timeout=GONE_WITHIN_S)
        start = time.monotonic()
        while any(Path(f"/proc/{p}").exists() for p in servers) or _listening_of_replay(proc):
            assert time.monotonic() - start < GONE_WITHIN_S, "the replay server outlived uavland"
            time.sleep(0.1)
    finally:
        _kill_group(proc.pid)


def test_another_host_is_served_with_a_warning(saved_drop: Path) -> None:
    proc, listening, url = _start_replay(saved_drop, "--host", "127.0.0.2")
    try:
        assert {address for address, _ in listening} == {"127.0.0.2"}, listening
        assert url.startswith("http://127.0.0.2:"), url
        os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=GONE_WITHIN_S)
        assert "uavland: warning: the replay server listens on 127.0.0.2" in err.decode()
        assert proc.returncode == 0  # Ctrl-C is how a viewer is meant to stop
    finally:
        _kill_group(proc.pid)
