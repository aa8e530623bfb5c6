"""Sphinx configuration of the anguilliform documentation (MyST markdown).

Build: ``sphinx-build -W --keep-going -b html docs docs/_build/html`` (warnings are errors).
The parameter, CLI and API references are generated at build time by ``_ext/anguilliform_docs.py``
from the configuration models, the typer application and ``anguilliform.__all__``.

The notebooks (``notebooks/*.md``, MyST-NB text notebooks stored without outputs) are executed
by every build (myst-nb, each in a temporary directory; an error in a cell fails the build) and
rendered with their outputs in the gallery. ``ANGUILLIFORM_NB_EXECUTE=off`` builds the site
without executing them (the site test does: it checks links, not the notebooks).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SRC = str(HERE.parent / "src")
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, SRC)  # the checkout's package, installed or not
# ... and in the notebooks' kernels too
os.environ["PYTHONPATH"] = os.pathsep.join(
    [SRC, *[p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]]
)

from anguilliform import __version__  # noqa: E402

project = "anguilliform"
author = "the anguilliform developers"
copyright = "2024–2026, the anguilliform developers"
release = version = __version__

extensions = [
    "myst_nb",  # MyST markdown (it includes myst_parser) and the executed notebooks
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "anguilliform_docs",
]
root_doc = "index"
exclude_patterns = ["_build", "fluid_study.md", "three_fluids/**", "readings/journal.jsonl.gz"]

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

nb_execution_mode = os.environ.get("ANGUILLIFORM_NB_EXECUTE", "force")
nb_execution_raise_on_error = True  # a failing cell fails the build
nb_execution_timeout = 300  # s per cell
nb_execution_in_temp = True  # sweep directories and files written by a notebook go to a temp dir
nb_merge_streams = True
nb_execution_show_tb = True

napoleon_numpy_docstring = True
napoleon_google_docstring = False
autodoc_member_order = "bysource"
autodoc_typehints = "description"

html_theme = "alabaster"
html_title = f"anguilliform {release}"
html_static_path: list[str] = []
