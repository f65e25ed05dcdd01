"""Optional backends, imported when first used, with a message that says what to install.

The library needs none of them: matplotlib draws the figures and Meshcat the replays (the
``viz`` extra), pandas and pyarrow give data frames and Parquet files (the ``data`` extra),
rasterio reads GeoTIFFs (``geo``), Gymnasium hosts the environment (``rl``). Each is imported
through :func:`require`, the one place that words the message.
"""

from __future__ import annotations

import sys
from types import ModuleType
from typing import Any

from uavland.errors import ParameterError


def require(name: str, extra: str, purpose: str, *submodules: str) -> ModuleType:
    """Import an optional package (and ``submodules`` of it), or say what to install.

    Args:
        name: The package, e.g. ``"pandas"``.
        extra: uavland's extra that installs it, e.g. ``"data"``.
        purpose: What needs it, for the message (e.g. ``"Trajectory.to_dataframe"``).
        submodules: Further modules to import with it (``"meshcat.geometry"``, ...).

    Raises:
        ParameterError: It is not installed (the message says what to install).
    """
    try:
        # __import__ as an import statement does (fromlist: the module itself, not its package)
        module: ModuleType = __import__(name, fromlist=["__name__"])
        for sub in submodules:
            __import__(sub)
    except ImportError as exc:
        raise ParameterError(
            name, f"is not installed; {purpose} needs it: pip install 'uavland[{extra}]'"
        ) from exc
    return module


def import_pandas(purpose: str = "a data frame") -> ModuleType:
    """The ``pandas`` module (see :func:`require`)."""
    return require("pandas", "data", purpose)


def import_pyarrow(purpose: str = "a Parquet file") -> ModuleType:
    """The ``pyarrow`` module, the Parquet engine (see :func:`require`)."""
    return require("pyarrow", "data", purpose)


def figure_class() -> Any:
    """:class:`matplotlib.figure.Figure`, imported without touching pyplot or the backend."""
    require("matplotlib", "viz", "drawing a figure", "matplotlib.figure")
    return sys.modules["matplotlib.figure"].Figure
