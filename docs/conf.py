"""Sphinx configuration of the anguilliform documentation (MyST markdown).

Build: ``sphinx-build -W --keep-going -b html docs docs/_build/html`` (warnings are errors).
The parameter, CLI and API references are generated at build time by ``_ext/anguilliform_docs.py``
from the configuration models, the typer application and ``anguilliform.__all__``.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent / "src"))  # the checkout's package, installed or not

from anguilliform import __version__  # noqa: E402

project = "anguilliform"
author = "the anguilliform developers"
copyright = "2024–2026, the anguilliform developers"
release = version = __version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "anguilliform_docs",
]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "fluid_study.md", "readings/journal.jsonl.gz"]

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

napoleon_numpy_docstring = True
napoleon_google_docstring = False
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": False}

html_theme = "alabaster"
html_title = f"anguilliform {release}"
html_static_path: list[str] = []
