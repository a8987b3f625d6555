"""Sphinx configuration of the dfcn documentation.

Build with ``sphinx-build -W -b html docs <out>`` from the repository root
(warnings are errors).
"""

import os
import sys

sys.path.insert(0, os.path.abspath(".."))

project = "dfcn"
author = "the dfcn developers"
copyright = "the dfcn developers"
release = "0.1.0"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.doctest",
    "numpydoc",
]

# numpydoc: no member tables on class pages (the dataclass attributes are
# documented in their Attributes sections), no autosummary stubs.
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

autodoc_member_order = "bysource"
autodoc_typehints = "none"
autodoc_default_options = {"members": False}

# Docstrings write code in double back-quotes; a single back-quote is a
# literal, not a cross-reference.
default_role = "literal"

html_theme = "alabaster"
html_static_path = []
exclude_patterns = ["_build"]
templates_path = []
