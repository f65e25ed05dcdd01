"""What every command of the ``uavland`` command line shares: the parser, argument types.

:class:`Parser` prints a usage error as one line and exits with status 2; its help shows every
option's default. The argument types refuse bad input with the parameter's name and the
allowed range.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from uavland._status import EXIT_BAD_INPUT
from uavland.errors import ParameterError

#: Suffixes of a browser replay page.
HTML_SUFFIXES = (".html", ".htm")
#: The landing gears a command takes.
GEARS = ("adaptive", "conventional")


class _DefaultsFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows each option's default, except where there is none to show (None, a flag's False)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None or action.default is False or action.help is None:
            return action.help
        return super()._get_help_string(action)


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2.

    Its help shows every option's default (``uavland boundary --help`` documents them all).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", _DefaultsFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # type: ignore[override]
        """Print a one-line usage error and exit with status 2."""
        sys.stderr.write(f"uavland: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def load_vehicle(args: argparse.Namespace) -> Any:
    """The vehicle of ``--urdf``/``--contact-frames``, or the paper's UAV with ``--gear``."""
    from uavland.vehicle import Vehicle

    urdf = getattr(args, "urdf", None)
    if urdf:
        frames = [f for f in (args.contact_frames or "").split(",") if f]
        if not frames:
            raise ParameterError("--contact-frames", "is required with --urdf (comma-separated)")
        return Vehicle.from_urdf(urdf, contact_frames=frames, contact_radius=args.contact_radius)
    return Vehicle.paper(gear=args.gear)


def pair(name: str, text: str) -> tuple[float, float]:
    """``X,Y`` as two finite numbers [m] (``name``: the option, for the message)."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 2 or not all(math.isfinite(v) for v in values):
        raise ParameterError(name, f"must be 'X,Y' with finite numbers [m], got {text!r}")
    return values[0], values[1]


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return value


def help_of(parser: argparse.ArgumentParser) -> Any:
    """A command function that prints the help of a command given no action (exit 2)."""

    def show(args: argparse.Namespace) -> int:
        parser.print_help()
        return EXIT_BAD_INPUT

    return show
