"""Sphinx configuration of the uavland documentation.

Build (the project Makefile's ``make docs``)::

    sphinx-build -W --keep-going -q -b html docs docs/_build/html

The build treats every warning as an error, and nothing is suppressed: there is no
``suppress_warnings`` here.
"""

from __future__ import annotations

import importlib.util
import os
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
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
]

# Intersphinx (links to the Python and NumPy docs) is OFF by default. Sphinx logs a failed
# inventory fetch as an untyped warning, which -W turns into an error and which
# ``suppress_warnings`` cannot filter; so an offline build (CI without network, this project's
# sandbox) would fail. Set UAVLAND_DOCS_INTERSPHINX=1 for an online build with the links; it
# then fails if the inventories cannot be fetched within the timeout.
if os.environ.get("UAVLAND_DOCS_INTERSPHINX", "") == "1":
    extensions.append("sphinx.ext.intersphinx")
    intersphinx_mapping = {
        "python": ("https://docs.python.org/3", None),
        "numpy": ("https://numpy.org/doc/stable", None),
    }
    intersphinx_timeout = 1  # [s]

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
exclude_patterns = ["_build"]
root_doc = "index"

# -- HTML ---------------------------------------------------------------------------------------
html_theme = "furo" if importlib.util.find_spec("furo") is not None else "alabaster"
html_title = f"uavland {release}"
