"""Sphinx configuration of the API reference (``make docs``, CONTRIBUTING.md).

The reference is generated from the docstrings of the packages in :data:`PACKAGES`:
autosummary walks each one recursively and writes one page per module (its stubs go
to ``docs/api/``, which is generated and git-ignored), and autodoc documents the
module's members on it.  The Markdown guide in ``docs/`` is read with MyST.
"""

import shutil
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path[:0] = [str(ROOT), str(DOCS)]

PACKAGES = ("cptlogs", "cptlogs.sim", "cptlogs.cli")
"""The packages documented: the one place that names them."""

API = DOCS / "api"
"""Where the reference's pages are generated (wiped and rewritten by every build)."""

project = "cptlogs"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.autosummary", "myst_parser", "apiref"]
templates_path = ["_templates"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
myst_heading_anchors = 4
"""The Markdown guide links to headings down to level 4 (``results.md#performance``)."""

autosummary_generate = True
autodoc_default_options = {"members": True, "undoc-members": True, "show-inheritance": True,
                           "ignore-module-all": True}
autodoc_member_order = "bysource"
autodoc_inherit_docstrings = False

nitpicky = True
html_theme_options = {"sidebar_includehidden": False}
html_show_copyright = False
api_packages = PACKAGES


def write_api_index(app, config) -> None:
    """Write ``docs/api/index.rst``, the autosummary of :data:`PACKAGES`, afresh (so that
    no page of a removed module is left behind)."""
    shutil.rmtree(API, ignore_errors=True)
    API.mkdir()
    entries = "".join(f"   {name}\n" for name in PACKAGES)
    (API / "index.rst").write_text(
        "API reference\n=============\n\n"
        ".. autosummary::\n   :toctree: .\n   :recursive:\n\n" + entries, encoding="utf-8")


def setup(app) -> None:
    app.connect("config-inited", write_api_index)
