"""Optional backends, imported when first used, with a message that says what to install.

The library needs none of them: matplotlib draws the figures (the ``viz`` extra), pandas and
pyarrow give data frames and Parquet files (the ``data`` extra).
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

from uavland.errors import ParameterError


def import_pandas(purpose: str = "a data frame") -> ModuleType:
    """The ``pandas`` module.

    Args:
        purpose: What needs it, for the message (e.g. ``"Trajectory.to_dataframe"``).

    Raises:
        ParameterError: pandas is not installed (the message says what to install).
    """
    try:
        import pandas
    except ImportError as exc:
        raise ParameterError(
            "pandas", f"is not installed; {purpose} needs it: pip install 'uavland[data]'"
        ) from exc
    return pandas


def import_pyarrow(purpose: str = "a Parquet file") -> ModuleType:
    """The ``pyarrow`` module (the Parquet engine).

    Raises:
        ParameterError: pyarrow is not installed (the message says what to install).
    """
    try:
        import pyarrow
    except ImportError as exc:
        raise ParameterError(
            "pyarrow", f"is not installed; {purpose} needs it: pip install 'uavland[data]'"
        ) from exc
    return pyarrow


def figure_class() -> Any:
    """:class:`matplotlib.figure.Figure`, imported without touching pyplot or the backend.

    Raises:
        ParameterError: matplotlib is not installed (the message says what to install).
    """
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise ParameterError(
            "matplotlib", "is not installed; the figures need it: pip install 'uavland[viz]'"
        ) from exc
    return Figure
