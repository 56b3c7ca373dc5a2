"""Sphinx configuration of symsph's documentation (built offline, warnings are errors:
``python -m sphinx -W -b html docs docs/_build/html``)."""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
# the tutorials run the package: keep their cache out of the user's home
os.environ.setdefault("SYMSPH_CACHE_DIR", str(ROOT / "docs" / "_build" / "cache"))

import symsph  # noqa: E402

project = "symsph"
author = "the symsph developers"
copyright = "2026, the symsph developers"
release = version = getattr(symsph, "__version__", "")

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinx_gallery.gen_gallery",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = [
    "_build",
    "tutorials/README.rst",
    "generated_tutorials/*.ipynb",
    "generated_tutorials/*.py",
    "generated_tutorials/*.zip",
    "generated_tutorials/*.md5",
    "generated_tutorials/*.json",
]
myst_heading_anchors = 3
suppress_warnings = ["myst.xref_missing", "config.cache"]

autosummary_generate = True
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_member_order = "bysource"
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_ivar = True

sphinx_gallery_conf = {
    "examples_dirs": "tutorials",
    "gallery_dirs": "generated_tutorials",
    "filename_pattern": r"/tutorial_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "within_subsection_order": "FileNameSortKey",
    "write_computation_times": False,
}

html_theme = "pydata_sphinx_theme"
html_title = "symsph"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}
