"""The command line's contract: exit statuses, ``--json`` output, signals handled like Ctrl-C.

The exit statuses are a contract (docs/cli.rst): :data:`EXIT_OK` success,
:data:`EXIT_FAILED` failed work, :data:`EXIT_BAD_INPUT` bad input, :data:`EXIT_UNSAFE` an
``envelope query`` verdict of UNSAFE, ``128 + signal`` when interrupted
(:data:`EXIT_INTERRUPTED` for Ctrl-C).

``SIGTERM`` (``kill``, a batch system's time limit) and ``SIGHUP`` (a closed terminal) raise
:class:`Interrupted`, a :class:`KeyboardInterrupt`: the command stops the way Ctrl-C stops it
(workers killed, the store closed, a resume message) and exits with ``128 + signal``, the
status a shell reports for a process that signal ended.
"""

from __future__ import annotations

import contextlib
import json
import signal
import threading
from collections.abc import Iterator, Mapping
from types import FrameType
from typing import Any

#: The work was done.
EXIT_OK = 0
#: The work failed (a simulation diverged, a fit did not converge, a sweep task errored).
EXIT_FAILED = 1
#: The input was refused before any work (a parameter out of range, an unreadable model).
EXIT_BAD_INPUT = 2
#: ``uavland envelope query``: the landing is outside the safe envelope (a verdict, not a
#: failure: scripts branch on it, ``uavland envelope query ... || abort``).
EXIT_UNSAFE = 3
#: Ctrl-C (128 + SIGINT), as a shell reports it; SIGTERM gives 143 and SIGHUP 129.
EXIT_INTERRUPTED = 130

#: The signals turned into :class:`Interrupted` while a command runs.
HANDLED = (signal.SIGTERM, signal.SIGHUP)


class Interrupted(KeyboardInterrupt):
    """A termination signal arrived (``signum``: which)."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"interrupted by {signal.Signals(signum).name}")
        self.signum = signum


def emit_json(payload: Mapping[str, Any]) -> None:
    """Print the one JSON object of ``--json`` (the last line on stdout)."""
    print(json.dumps(payload, sort_keys=False))


def exit_status(exc: KeyboardInterrupt) -> int:
    """The exit status for an interruption: 128 + the signal (130 for Ctrl-C)."""
    return 128 + int(getattr(exc, "signum", signal.SIGINT))


def _raise(signum: int, frame: FrameType | None) -> None:
    raise Interrupted(signum)


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """Within the block, SIGTERM and SIGHUP raise :class:`Interrupted` (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _raise) for s in HANDLED}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
