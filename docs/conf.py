"""Sphinx configuration of the uavland documentation.

Build (the project Makefile's ``make docs``)::

    sphinx-build -W --keep-going -q -b html docs docs/_build/html

The build treats every warning as an error, and nothing is suppressed: there is no
``suppress_warnings`` here.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

# Document the checkout's code even when the package is not installed (it normally is, editable).
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import uavland  # noqa: E402  (needs the path above)
from uavland.paper import figures_rst  # noqa: E402

# The paper's figures, generated from the package's one table (docs/paper.rst includes it).
_GENERATED = Path(__file__).resolve().parent / "_generated"
_GENERATED.mkdir(exist_ok=True)
(_GENERATED / "paper_figures.rst").write_text(figures_rst())

# -- Project ------------------------------------------------------------------------------------
project = "uavland"
author = "uavland developers"
copyright = "uavland developers, BSD-3-Clause"
release = uavland.__version__
version = ".".join(release.split(".")[:2])

# -- Extensions ---------------------------------------------------------------------------------
# docs/_ext: this build's own extension (replays, the gallery's figure scraper, the inventories)
sys.path.insert(0, str(Path(__file__).resolve().parent / "_ext"))
from uavland_docs import write_inventories  # noqa: E402  (needs the path above)

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinx.ext.intersphinx",
    "sphinx_gallery.gen_gallery",
    "uavland_docs",
]

# -- Intersphinx --------------------------------------------------------------------------------
# Links to Python, NumPy, SciPy, Matplotlib, pandas and Pinocchio from inventories written here,
# from the table in _ext/uavland_docs.py (the objects these docs refer to, with their public
# URLs), and never fetched: the project's machines and CI reach no documentation site, and a
# failed fetch is a warning, which -W makes an error. The links point at the public sites.
intersphinx_mapping = write_inventories(_GENERATED / "inventories")
intersphinx_timeout = 1  # [s] (nothing is fetched; a bound all the same)

# -- Gallery (sphinx-gallery) -------------------------------------------------------------------
# docs/gallery/*.py run at every build (each one timed on the build's
# sg_execution_times page); their figures and outputs become docs/auto_gallery/ (not committed).
sphinx_gallery_conf = {
    "examples_dirs": "gallery",
    "gallery_dirs": "auto_gallery",
    "filename_pattern": r"/plot_",
    "within_subsection_order": "uavland_docs.GalleryOrder",
    # uavland's plot functions return their Figures without pyplot: the scraper takes them
    # from the example's variables (and pyplot's own figures, if an example makes any)
    "image_scrapers": ("uavland_docs", "matplotlib"),
    # a Replay or a DataFrame as a block's last expression shows as HTML, as in a notebook
    "capture_repr": ("_repr_html_",),
    # the downloadable notebooks display the figures uavland returns (it never sets a backend)
    "first_notebook_cell": "%matplotlib inline",
    # the figures always show the current code: rerun every example, also when unchanged
    "run_stale_examples": True,
    "abort_on_example_error": True,
    "download_all_examples": False,
    "remove_config_comments": True,
    "reset_modules": ("matplotlib",),
    "show_signature": False,
    "backreferences_dir": None,
}

# -- Autodoc and napoleon -----------------------------------------------------------------------
autodoc_typehints = "description"
autodoc_member_order = "bysource"
autoclass_content = "class"
# Show numpy's array aliases by name instead of expanding their unions.
autodoc_type_aliases = {
    "ArrayLike": "numpy.typing.ArrayLike",
    "NDArray": "numpy.typing.NDArray",
    "FloatArray": "numpy.typing.NDArray",
}
napoleon_google_docstring = True
napoleon_numpy_docstring = False
# "Attributes:" sections become field lists, not attribute directives: the dataclass fields are
# then described once, in the class's docstring, with no duplicate-object warnings.
napoleon_use_ivar = True
nitpicky = False

# -- Sources ------------------------------------------------------------------------------------
# gallery/: the examples' sources (sphinx-gallery reads them, Sphinx reads its output)
exclude_patterns = ["_build", "gallery"]
root_doc = "index"

# -- HTML ---------------------------------------------------------------------------------------
html_theme = "furo" if importlib.util.find_spec("furo") is not None else "alabaster"
html_title = f"uavland {release}"
