"""What the uavland docs build adds to Sphinx and sphinx-gallery (loaded by docs/conf.py).

* :func:`write_inventories`: the intersphinx inventories of the projects the docs link to,
  written from :data:`INVENTORIES` into ``docs/_generated/inventories`` (not committed) at
  every build, so intersphinx reads local files and never the network (this project's
  machines and CI reach only package registries, and a failed inventory fetch is a warning,
  which ``-W`` makes an error).
* :func:`figure_scraper`: a sphinx-gallery image scraper for the figures uavland's plot
  functions return. They are made with matplotlib's object-oriented API, not by pyplot, so
  sphinx-gallery's own matplotlib scraper (which asks pyplot for its open figures) never sees
  them.
* :class:`GalleryOrder`: the gallery's order (the paper's order, not the file names').
* :func:`write_replays`: the live replay docs/replay.rst embeds (a ``.. raw:: html`` iframe),
  written by :meth:`uavland.viz.meshcat.Replay.save_html` into the HTML build's static files.
"""

from __future__ import annotations

import time
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sphinx.util import logging

logger = logging.getLogger(__name__)

# ---------------------------------------------------------------------------- intersphinx


@dataclass(frozen=True)
class Inventory:
    """One project's intersphinx inventory: the objects the uavland docs refer to.

    Attributes:
        project: The project's name, as its own inventory gives it.
        base_url: Where its documentation lives (intersphinx joins each entry's page to it).
        entries: (name, domain:role, page relative to ``base_url``). Only the objects that
            uavland's docstrings and pages reference, and the spellings its type hints use.
    """

    project: str
    base_url: str
    entries: tuple[tuple[str, str, str], ...]


def _numpy_entries() -> tuple[tuple[str, str, str], ...]:
    generated = "reference/generated/{0}.html#{0}"
    scalars = "reference/arrays.scalars.html#{0}"
    typing_page = "reference/typing.html#{0}"
    out: list[tuple[str, str, str]] = [
        ("numpy", "py:module", "reference/index.html"),
        ("numpy.ndarray", "py:class", generated.format("numpy.ndarray")),
        ("numpy.dtype", "py:class", generated.format("numpy.dtype")),
    ]
    for scalar in ("float64", "int64", "bool_", "object_"):
        page = scalars.format(f"numpy.{scalar}")
        # the annotations spell numpy as np (``NDArray[np.float64]``): both names link
        out += [(f"numpy.{scalar}", "py:class", page), (f"np.{scalar}", "py:class", page)]
    for alias in ("ArrayLike", "NDArray"):
        page = typing_page.format(f"numpy.typing.{alias}")
        # numpy documents them as data; type hints refer to them as classes (py:class)
        for name in (f"numpy.typing.{alias}", alias):
            out += [(name, "py:data", page), (name, "py:class", page)]
    return tuple(out)


#: Pinocchio's C++ API reference (Doxygen; its Python bindings have the same names). A
#: function's anchor is Doxygen's id of the overload uavland calls.
_PINOCCHIO_FUNCTIONS = {
    # forwardKinematics(model, data, q)
    "forwardKinematics": "namespacepinocchio.html#a97be7e9cd332a591b1431e30bab2c51e",
    # updateGeometryPlacements(model, data, geom_model, geom_data, q)
    "updateGeometryPlacements": "namespacepinocchio.html#a765cd5ab48f2846d543f2f7aa2290e0a",
}
_PINOCCHIO_CLASSES = {
    "Model": "structpinocchio_1_1ModelTpl.html",
    "Data": "structpinocchio_1_1DataTpl.html",
    "GeometryModel": "structpinocchio_1_1GeometryModel.html",
}


def _pinocchio_entries() -> tuple[tuple[str, str, str], ...]:
    out: list[tuple[str, str, str]] = [("pinocchio", "py:module", "index.html")]
    for name, page in _PINOCCHIO_FUNCTIONS.items():
        out.append((f"pinocchio.{name}", "py:function", page))
    for name, page in _PINOCCHIO_CLASSES.items():
        # uavland imports pinocchio as pin; the bindings' classes live in a private module
        for prefix in ("pinocchio", "pin", "pinocchio.pinocchio_pywrap_default"):
            out.append((f"{prefix}.{name}", "py:class", page))
    return tuple(out)


#: Python classes that uavland's type hints name (their page: the module's).
_PYTHON_CLASSES = (
    "argparse.ArgumentParser",
    "concurrent.futures.Future",
    "collections.abc.Callable",
    "collections.abc.Generator",
    "collections.abc.Iterable",
    "collections.abc.Iterator",
    "collections.abc.Mapping",
    "collections.abc.Sequence",
)

_FIGURE_PAGE = "api/_as_gen/matplotlib.figure.Figure.html#matplotlib.figure.Figure"
_AXES_PAGE = "api/_as_gen/matplotlib.axes.Axes.html#matplotlib.axes.Axes"

#: The projects the docs link to, by intersphinx name.
INVENTORIES: dict[str, Inventory] = {
    "python": Inventory(
        "Python",
        "https://docs.python.org/3/",
        (
            ("pathlib.Path", "py:class", "library/pathlib.html#pathlib.Path"),
            ("Path", "py:class", "library/pathlib.html#pathlib.Path"),
            ("os.PathLike", "py:class", "library/os.html#os.PathLike"),
            ("collections.Counter", "py:class", "library/collections.html#collections.Counter"),
            *(
                (name, "py:class", f"library/{name.rsplit('.', 1)[0]}.html#{name}")
                for name in _PYTHON_CLASSES
            ),
        ),
    ),
    "numpy": Inventory("NumPy", "https://numpy.org/doc/stable/", _numpy_entries()),
    "scipy": Inventory(
        "SciPy",
        "https://docs.scipy.org/doc/scipy/",
        (
            *(
                (name, role, f"reference/generated/{name}.html#{name}")
                for name, role in (
                    ("scipy.optimize.brentq", "py:function"),
                    ("scipy.spatial.transform.Rotation", "py:class"),
                )
            ),
        ),
    ),
    "matplotlib": Inventory(
        "Matplotlib",
        "https://matplotlib.org/stable/",
        (
            ("matplotlib.figure.Figure", "py:class", _FIGURE_PAGE),
            # a class is called to make a figure: a :func: reference lands on the same page
            ("matplotlib.figure.Figure", "py:function", _FIGURE_PAGE),
            ("Figure", "py:class", _FIGURE_PAGE),
            (
                "matplotlib.figure.Figure.savefig",
                "py:method",
                "api/_as_gen/matplotlib.figure.Figure.savefig.html#matplotlib.figure.Figure.savefig",
            ),
            ("matplotlib.axes.Axes", "py:class", _AXES_PAGE),
            ("Axes", "py:class", _AXES_PAGE),
        ),
    ),
    "pandas": Inventory(
        "pandas",
        "https://pandas.pydata.org/docs/",
        (("pandas.DataFrame", "py:class", "reference/api/pandas.DataFrame.html#pandas.DataFrame"),),
    ),
    "pinocchio": Inventory(
        "Pinocchio",
        "https://gepettoweb.laas.fr/doc/stack-of-tasks/pinocchio/master/doxygen-html/",
        _pinocchio_entries(),
    ),
}


def inventory_bytes(inventory: Inventory) -> bytes:
    """The inventory in Sphinx's format (version 2: four header lines, then zlib)."""
    header = (
        "# Sphinx inventory version 2\n"
        f"# Project: {inventory.project}\n"
        "# Version: stable\n"
        "# The remainder of this file is compressed using zlib.\n"
    )
    # "-": the display name is the object's name
    body = "".join(f"{name} {role} 1 {page} -\n" for name, role, page in inventory.entries)
    return header.encode() + zlib.compress(body.encode(), 9)


def write_inventories(directory: Path) -> dict[str, tuple[str, str]]:
    """Write every inventory into ``directory``; the ``intersphinx_mapping`` that reads them."""
    directory.mkdir(parents=True, exist_ok=True)
    mapping = {}
    for name, inventory in INVENTORIES.items():
        path = directory / f"{name}.inv"
        data = inventory_bytes(inventory)
        if not path.is_file() or path.read_bytes() != data:  # keep the mtime: no re-read
            path.write_bytes(data)
        mapping[name] = (inventory.base_url, str(path))
    return mapping


# ------------------------------------------------------------------------- sphinx-gallery

#: The gallery's examples in reading order: the paper's order.
GALLERY_ORDER = (
    "plot_drop_tests.py",
    "plot_landing_cases.py",
    "plot_boundary.py",
    "plot_sensitivity.py",
    "plot_replay.py",
)


class GalleryOrder:
    """Sort key of sphinx-gallery's ``within_subsection_order``: :data:`GALLERY_ORDER`."""

    def __init__(self, src_dir: str) -> None:
        self.src_dir = src_dir

    def __call__(self, filename: str) -> tuple[int, str]:
        known = filename in GALLERY_ORDER
        return (GALLERY_ORDER.index(filename) if known else len(GALLERY_ORDER), filename)

    def __repr__(self) -> str:  # sphinx-gallery keys its cache on it
        return f"GalleryOrder({GALLERY_ORDER})"


#: Resolution of the gallery's figures [dots per inch] (uavland's figures are 10 to 12 inch
#: wide: 1000 to 1200 px).
GALLERY_DPI = 100


def _title(fig: Any) -> str:
    """The figure's titles, for the image's alt text."""
    suptitle = fig.get_suptitle() if hasattr(fig, "get_suptitle") else ""  # matplotlib >= 3.8
    titles = [suptitle] + [ax.get_title() for ax in fig.axes]
    return ", ".join(t for t in titles if t)


def figure_scraper(block: Any, block_vars: dict[str, Any], gallery_conf: dict[str, Any]) -> str:
    """Save the Figures a gallery example holds in its variables, each once, in order.

    Args:
        block: The code block just run.
        block_vars: The example's variables (``example_globals``) and its image paths.
        gallery_conf: sphinx-gallery's configuration.

    Returns:
        The reST of the new images.
    """
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    seen: list[Any] = block_vars.setdefault("uavland_scraped_figures", [])
    paths = block_vars["image_path_iterator"]
    found: list[tuple[str, str]] = []
    for value in list(block_vars["example_globals"].values()):
        if not isinstance(value, Figure) or any(value is f for f in seen):
            continue
        seen.append(value)
        path = next(paths)
        value.savefig(path, dpi=GALLERY_DPI)
        found.append((str(path), _title(value)))
    return "".join(figure_rst([path], gallery_conf["src_dir"], title) for path, title in found)


def _get_sg_image_scraper() -> Any:
    """sphinx-gallery's hook: ``image_scrapers = ("uavland_docs",)`` gives this scraper."""
    return figure_scraper


# ----------------------------------------------------------------------------- replays

#: The replay docs/replay.rst embeds, in the HTML build's ``_static``.
REPLAY = "replays/drop_step.html"


def write_replays(app: Any, exception: Exception | None) -> None:
    """Sphinx ``build-finished``: write the embedded replay into the HTML build.

    ``drop_step.html`` is what ``uavland drop --terrain step:0.05 --html drop_step.html``
    writes (a 2 s drop at 1.5 m/s; docs/replay.rst shows it).
    """
    if exception is not None or app.builder.format != "html":
        return
    import uavland as ul
    from uavland.viz.meshcat import Replay

    start = time.perf_counter()
    result = ul.drop_test(None, ul.Step(step_height=0.05), vz=1.5, duration=2.0)  # [m], [m/s], [s]
    replay = Replay(result.trajectory, vehicle=result.vehicle, terrain=result.terrain)
    path = replay.save_html(Path(app.outdir) / "_static" / REPLAY)
    took = time.perf_counter() - start
    logger.verbose("uavland: wrote %s (%.0f kB) in %.1f s", path, path.stat().st_size / 1e3, took)


def setup(app: Any) -> dict[str, Any]:
    """The Sphinx extension: the replay (the rest is configuration that conf.py reads)."""
    app.connect("build-finished", write_replays)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
