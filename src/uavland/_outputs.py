"""Output paths checked before the work that fills them (the command line's ``--csv``, ...).

A long simulation or sweep must not end in a traceback because its output cannot be written:
:func:`check_output` refuses, before any work, a path whose format is unknown, that is a
directory, or that cannot be created (it tries, in the nearest existing folder, the way the
write will). The command line turns its :class:`~uavland.errors.ParameterError` into exit 2.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

from uavland.errors import ParameterError


def plot_formats() -> tuple[str, ...]:
    """The file suffixes matplotlib can save (``.png``, ``.pdf``, ``.svg``, ...)."""
    try:
        from matplotlib.backend_bases import FigureCanvasBase
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ParameterError("--plot", "needs matplotlib: pip install 'uavland[viz]'") from exc
    return tuple(sorted(f".{s}" for s in FigureCanvasBase.get_supported_filetypes()))


def check_output(
    path: str | os.PathLike[str], option: str, suffixes: Iterable[str] | None = None
) -> Path:
    """Refuse an output path that the work could not write; the path.

    Args:
        path: The file to be written (its folders are created when it is written).
        option: The option or argument that named it (for the message).
        suffixes: The allowed suffixes (lower case, with the dot); None: any.

    Raises:
        ParameterError: The suffix is not allowed, the path is a folder, a parent is a file,
            or the file cannot be created or replaced.
    """
    p = Path(path)
    if suffixes is not None:
        allowed = tuple(suffixes)
        if p.suffix.lower() not in allowed:
            raise ParameterError(option, f"must end in one of {', '.join(allowed)}, got {str(p)!r}")
    if p.is_dir():
        raise ParameterError(option, f"{str(p)!r} is a folder, not a file")
    if p.exists():
        try:
            with p.open("ab"):  # opened for writing, not changed
                pass
        except OSError as exc:
            raise ParameterError(option, f"cannot write {str(p)!r}: {exc.strerror}") from exc
        return p
    folder = p.absolute().parent
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir():
        raise ParameterError(option, f"cannot write {str(p)!r}: {str(folder)!r} is a file")
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise ParameterError(
            option, f"cannot write {str(p)!r}: folder {str(folder)!r}: {exc.strerror}"
        ) from exc
    return p
