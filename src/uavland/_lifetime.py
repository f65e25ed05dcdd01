"""Helper processes that end with the process they serve (pool workers, the Meshcat server).

A pool worker blocks on a pipe to its driver whose write end it also holds, so it never sees
the driver die; a server started in a session of its own never gets its terminal's signals.
:func:`end_with` gives either a watcher thread that ends the process as soon as the process it
serves has ended, whatever ended it (SIGKILL included).
"""

from __future__ import annotations

import os
import select
import threading
import time

#: Exit status of a helper process that ends itself because the process it serves is gone.
ORPHAN_EXIT = 70
#: How often to look for the served process where the kernel cannot say when it ends (a
#: pidfd needs Linux >= 5.3) [s]: a helper is gone within this time of the process it serves.
ORPHAN_POLL_S = 0.5


def wait_for_exit(pid: int) -> None:
    """Block until process ``pid`` has ended."""
    try:
        fd = os.pidfd_open(pid)
    except (AttributeError, OSError):
        fd = -1
    if fd >= 0:
        # A pidfd becomes readable when its process ends: no polling, no PID-reuse race.
        select.select([fd], [], [])
        return
    while True:  # pragma: no cover - kernels without pidfd
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        except PermissionError:
            pass
        time.sleep(ORPHAN_POLL_S)


def _exit_after(pid: int) -> None:
    wait_for_exit(pid)
    # Nothing will read this process's results. Ending at once (no clean-up handlers, which
    # could block on the dead process's pipes) releases the pipes that the forkserver and the
    # resource tracker wait on, so they end too.
    os._exit(ORPHAN_EXIT)


def end_with(pid: int) -> None:
    """End this process as soon as process ``pid`` ends (a daemon watcher thread)."""
    if pid == os.getpid():
        return
    threading.Thread(
        target=_exit_after, args=(pid,), name=f"uavland-end-with-{pid}", daemon=True
    ).start()
