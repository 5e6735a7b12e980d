"""Sphinx configuration of collide's documentation site.

Build: ``pip install -e '.[docs]'`` then
``python -m sphinx -W --keep-going -b html docs docs/_build/html``.
"""

import os
import re
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import collide  # noqa: E402
from collide_docs import xref_aliases  # noqa: E402

project = "collide"
author = "the collide developers"
copyright = "2026, " + author
release = version = collide.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "matplotlib.sphinxext.plot_directive",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "sphinx-mathjax-offline",  # MathJax 3 from its wheel into _static/mathjax: no network
    "collide_docs",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "README.md", "measured/*", "tutorials/*.ipynb", "tutorials/*.py",
                    "tutorials/*.zip", "tutorials/*.json", "tutorials/*.md5"]
templates_path = ["_templates"]

# --- checks: every warning fails the build (-W --keep-going) -------------------------------
nitpicky = True
# third-party names (numpy, sympy, jax, ...) are not resolved offline: only collide's own
# cross-references must resolve
nitpick_ignore_regex = [(r"py:.*", r"(?!collide\b).*")]

# --- API ------------------------------------------------------------------------------------
autosummary_generate = True
autosummary_ignore_module_all = False
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"  # the numpydoc sections carry the types and units
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = True
# numpydoc's default aliases point at numpy's and Python's intersphinx inventories, which an
# offline build does not have: keep them as plain (ignored) class names
from numpydoc.xref import DEFAULT_LINKS  # noqa: E402

numpydoc_xref_aliases = {k: k for k, v in DEFAULT_LINKS.items() if v.startswith(":")}
numpydoc_xref_aliases.update(xref_aliases())
numpydoc_xref_ignore = {"optional", "or", "of", "default", "shape", "the", "same", "as",
                        "and", "to", "in", "a", "an", "with", "each", "one", "per", "None"}
# a public name without a docstring, or a docstring listing a parameter the signature lacks,
# fails; PR01 (every parameter listed) applies to collide_strict_modules below
numpydoc_validation_checks = {"GL08", "PR02", "PR10"}
numpydoc_validation_exclude = {r"\.__\w+__$", r"^collide\.cli\."}
# modules whose every function and class must list all its parameters (PR01); add a module
# once its docstrings are complete (95 docstrings elsewhere still miss some, see docs/README.md)
collide_strict_modules = ["collide.symbolic", "collide.contact"]

# --- Markdown (the READMEs are included, not copied) ---------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3
suppress_warnings = ["myst.header"]

# --- tutorials (sphinx-gallery runs every examples/*.py and keeps its figures) ---------------
# Tutorials written but not executed yet; the lead flips this when their API lands.
NOT_EXECUTED_TUTORIALS = []  # e.g. ["tut_3_calibrate_A.py"] while an API it needs is missing
sphinx_gallery_conf = {
    "examples_dirs": str(DOCS.parent / "examples"),
    "gallery_dirs": "tutorials",
    # files matching are executed; the others are rendered (code and text) without running
    "filename_pattern": "/" + "".join(rf"(?!{re.escape(n)})" for n in NOT_EXECUTED_TUTORIALS)
    + "tut_",
    "ignore_pattern": r"__init__\.py",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "abort_on_example_error": False,  # run them all, then fail the build on any error
    "plot_gallery": "True",
    "image_scrapers": ("matplotlib",),
    "matplotlib_animations": False,
    "show_memory": False,
    "min_reported_time": 1,
}

# --- HTML -------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"collide {release}"
html_static_path = []
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "use_edit_page_button": False,
    "navbar_end": ["theme-switcher", "navbar-icon-links"],
}
html_show_sourcelink = False

# figures computed at build time on the Numerics page
plot_html_show_source_link = False
plot_html_show_formats = False
plot_formats = [("png", 110)]
