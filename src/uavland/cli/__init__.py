"""The ``uavland`` command line.

One command with subcommands; ``--json`` makes the last line printed one JSON object. Bad
input exits with status 2 and a one-line message naming the parameter, its value and the
allowed range; a failure of the work itself exits with status 1 and says why (the statuses
are :mod:`uavland._status`'s).

One module per family of commands, each registering its subcommands (``add_commands``) and
importing what its commands need only when one runs (``import uavland.cli`` loads neither the
sweep machinery nor the figures):

* :mod:`uavland.cli.model`: ``info``, ``urdf``, ``adapt``;
* :mod:`uavland.cli.simulate`: ``drop``, ``replay``, ``warmup``;
* :mod:`uavland.cli.experiments`: ``calibrate``, ``validate``, ``sensitivity``;
* :mod:`uavland.cli.sweep`: ``boundary``, ``envelope``;
* :mod:`uavland.cli.store`: ``store check``, ``store repair``.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from uavland._status import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_UNSAFE,
    exit_status,
    interruptible,
)
from uavland._version import __version__
from uavland.cli import experiments, model, simulate, store, sweep
from uavland.cli._args import Parser
from uavland.errors import AdaptationError, ModelError, ParameterError, UavlandError

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_UNSAFE",
    "build_parser",
    "main",
]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``uavland`` command."""
    parser = Parser(
        prog="uavland",
        description="Landing dynamics of multirotor UAVs with legged, adaptive landing gear.",
    )
    parser.add_argument("--version", action="version", version=f"uavland {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    # The order of ``uavland --help``.
    for family in (model, simulate, experiments, sweep, store):
        family.add_commands(sub)
    return parser


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    """A warning as the command line shows it: one line, no source location."""
    print(f"uavland: warning: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int] | None = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        with interruptible(), warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return func(args)
    except (ParameterError, AdaptationError, ModelError) as exc:
        # Out-of-range input, including a terrain beyond the gear's adaptation limits.
        print(f"uavland: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except UavlandError as exc:
        print(f"uavland: failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt as exc:
        # Ctrl-C, SIGTERM or SIGHUP (uavland._status): no traceback, 128 + the signal.
        print(f"uavland: {str(exc) or 'interrupted'}", file=sys.stderr)
        return exit_status(exc)
    except BrokenPipeError:
        # The reader of stdout went away (``uavland ... | head``): nothing more to say to it.
        # Point stdout at /dev/null so that the interpreter's final flush does not fail again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_FAILED


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
