"""What every uavland figure shares: its creation, the axes it is given, and its file.

Figures are made with matplotlib's object-oriented API (:class:`matplotlib.figure.Figure`),
never through pyplot, so no plot call selects or changes matplotlib's backend: a Jupyter
notebook keeps its inline backend, and with it on (``%matplotlib inline``) a returned Figure
is displayed as the cell's value. A figure drawn into axes the caller gives belongs to the
caller's figure.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from uavland._optional import figure_class
from uavland.errors import ParameterError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: Resolution of raster files (.png) [dots per inch]; vector files (.pdf, .svg) ignore it
#: except for the few raster images they embed (none in uavland's figures).
DPI = 150.0
#: Suffixes saved as vector graphics.
VECTOR_SUFFIXES = (".pdf", ".svg", ".eps", ".ps")


def new_figure(figsize: tuple[float, float]) -> Figure:
    """A Figure outside pyplot (no backend involved) with the constrained layout.

    Args:
        figsize: Width and height [inch].
    """
    figure: Figure = figure_class()(figsize=figsize, layout="constrained")
    return figure


def root_figure(ax: Axes) -> Figure:
    """The top-level Figure holding an Axes (through any SubFigure)."""
    fig: Any = ax.figure
    while fig is not None and getattr(fig, "figure", fig) is not fig:
        fig = fig.figure
    if fig is None:
        raise ParameterError("ax", "is not in a figure")
    return fig


def panels(
    axes: Axes | Sequence[Any] | Any | None,
    shape: tuple[int, int],
    figsize: tuple[float, float],
    name: str = "axes",
    **subplots: Any,
) -> tuple[Figure, Any, bool]:
    """The axes to draw into: the caller's, or a new figure's grid.

    Args:
        axes: None (a new figure), one Axes (when ``shape`` has one cell), or as many axes as
            ``shape`` has cells (a list, or an array such as ``plt.subplots``' second value).
        shape: Rows and columns of panels.
        figsize: Size of a new figure [inch].
        name: The argument's name, for the message.
        **subplots: Passed to :meth:`Figure.subplots` for a new figure (``sharex``, ...).

    Returns:
        (figure, axes as an array of ``shape``, whether the figure is new).

    Raises:
        ParameterError: ``axes`` holds another number of axes than ``shape`` needs.
    """
    n = shape[0] * shape[1]
    if axes is None:
        fig = new_figure(figsize)
        grid = fig.subplots(*shape, squeeze=False, **subplots)
        return fig, np.asarray(grid, dtype=object).reshape(shape), True
    flat = np.asarray([axes] if hasattr(axes, "plot") else list(np.ravel(axes)), dtype=object)
    flat = flat.ravel()
    if flat.size != n or not all(hasattr(a, "plot") for a in flat):
        raise ParameterError(
            name, f"must hold {n} matplotlib Axes (panels {shape[0]} x {shape[1]}), got {axes!r}"
        )
    return root_figure(flat[0]), flat.reshape(shape), False


def save(fig: Figure, path: str | Path, dpi: float = DPI) -> Path:
    """Write a figure; the format comes from the suffix (.png, .pdf, .svg, ...).

    PDF and SVG files are vector graphics, written without a creation date and, for SVG, with
    fixed element ids (the same figure gives the same bytes).

    Args:
        fig: The figure.
        path: The file (its folders are created).
        dpi: Resolution of a raster file [dots per inch].

    Raises:
        ParameterError: A suffix matplotlib cannot write, or a dpi that is not > 0.
    """
    path = Path(path)
    if not (isinstance(dpi, (int, float)) and np.isfinite(dpi) and dpi > 0):
        raise ParameterError("dpi", f"must be > 0 [dots per inch], got {dpi!r}")
    suffix = path.suffix.lower()
    known = fig.canvas.get_supported_filetypes()
    if suffix[1:] not in known:
        raise ParameterError(
            "path", f"must end in one of {', '.join('.' + k for k in sorted(known))}, got {path}"
        )
    metadata: dict[str, Any] | None = None
    if suffix == ".svg":
        metadata = {"Date": None}
    elif suffix == ".pdf":
        metadata = {"CreationDate": None}
    path.parent.mkdir(parents=True, exist_ok=True)
    from matplotlib import rc_context

    # SVG element ids are random unless salted; a salt for this call only
    with rc_context({"svg.hashsalt": "uavland"}):
        fig.savefig(path, dpi=dpi, metadata=metadata)
    return path
