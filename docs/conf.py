"""Sphinx configuration of the sb3-slgail documentation.

Build (warnings are errors, as in ``tests/test_docs.py``)::

    sphinx-build -W -b html docs docs/_build/html
"""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# The library and the env package, also when the project is not installed.
sys.path[:0] = [str(ROOT), str(ROOT / "envs")]
os.environ.setdefault("OMP_NUM_THREADS", "1")

import sb3_slgail  # noqa: E402

project = "sb3-slgail"
author = "sb3-slgail contributors"
copyright = "2026, sb3-slgail contributors"
release = sb3_slgail.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.viewcode",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build"]
myst_heading_anchors = 3

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"show-inheritance": True}

html_theme = "furo"
html_title = f"sb3-slgail {release}"
# Document what this project writes: an override without a docstring does not inherit gymnasium's or
# SB3's (gymnasium's Env.step docstring is not valid reStructuredText).
autodoc_inherit_docstrings = False
