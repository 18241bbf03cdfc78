"""Sphinx configuration: the documentation site of qcontrol and eye_vision.

Build with ``sphinx-build -W -b html docs build/html`` (``.ci/run`` does, warnings as
errors).  The pages are the markdown files of this folder (MyST); the API reference is
generated from the numpydoc docstrings (autodoc + autosummary + numpydoc).
"""

from qcontrol.version import __version__

project = "qcontrol + eye_vision"
author = "qcontrol developers"
copyright = "qcontrol developers, MIT licence"  # noqa: A001 - Sphinx's name
release = version = __version__

extensions = [
    "myst_parser",             # the markdown pages
    "sphinx.ext.autodoc",      # API reference from the docstrings
    "sphinx.ext.autosummary",  # one page per public object
    "numpydoc",                # the docstrings' numpydoc sections
    "sphinx.ext.mathjax",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}  # the API pages are rst (autosummary)
root_doc = "index"
exclude_patterns = ["_build", "build"]
myst_heading_anchors = 3                  # links to "page.md#a-heading" resolve
myst_enable_extensions = ["dollarmath"]

autosummary_generate = True               # writes docs/api/generated/ (ignored by git)
autosummary_imported_members = True
autodoc_default_options = {"members": False}
autodoc_typehints = "none"                # the numpydoc Parameters say the types
numpydoc_show_class_members = False       # dataclass fields are in each class's docstring
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "alabaster"
html_title = f"qcontrol {release}"
html_theme_options = {"description": "Command design for quantized, compliant actuators, "
                                     "and dynamics-based vision", "page_width": "1100px"}
suppress_warnings = ["myst.header"]       # pages start at their own level (## in README style)
