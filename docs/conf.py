"""Sphinx configuration of the FOWT simulator's documentation (`make docs`).

MyST Markdown pages; the reference tables are written at build time from the code
(`_ext/fowt_docs.py`), the `fowt` commands from their parsers (sphinx-argparse,
`_ext/fowt_parsers.py`), the Python API from the docstrings (autodoc + napoleon).
"""

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
# The packages import from a source checkout too (make venv installs them editable).
for package in ("fowt_msgs_py", "fowt_sim", "fowt_control"):
    sys.path.insert(0, str(HERE.parent / "src" / package))
os.environ.setdefault("MPLBACKEND", "Agg")

project = "FOWT real-time simulator"
author = "the FOWT project"
copyright = "the FOWT project"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinxarg.ext",
    "fowt_docs",
]
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build", "README.md"]
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

autodoc_member_order = "bysource"
autodoc_typehints = "none"          # the signatures carry them; the docstrings say the units
autodoc_default_options = {"members": True, "show-inheritance": False}
napoleon_google_docstring = True
napoleon_numpy_docstring = True

html_theme = "furo"
html_title = "FOWT simulator"
html_static_path = []

# `make docs` checks the internal links only: the build machines reach no web site but PyPI.
linkcheck_ignore = [r"^https?://"]
nitpicky = False
autodoc_default_options["ignore-module-all"] = True   # a package's re-exports: in their module
default_role = "code"        # `name` in a docstring is code, as in the Markdown pages
