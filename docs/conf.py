"""The manual's Sphinx configuration: the API reference from the numpydoc docstrings, the gallery executed at its
small size (``--small``), the architecture and the command line from the project's own files, and the pages on the
commands and the studies written in Markdown (myst-parser)."""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))  # the gallery's scripts import their shared _common
sys.path.insert(0, str(ROOT / "docs"))  # gallery_argv

# The config reference is written from the declared fields the checker uses, so it cannot drift from the program.
from mrptmd.validation.api.reference import config_reference_markdown  # noqa: E402

(ROOT / "docs" / "generated").mkdir(exist_ok=True)
(ROOT / "docs" / "generated" / "config_reference.md").write_text(config_reference_markdown())

project = "mrptmd"
author = "the mrptmd developers"
copyright = "2026, the mrptmd developers"  # noqa: A001  Sphinx's name for it
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
]
autosummary_generate = True
autodoc_typehints = "none"  # numpydoc's Parameters sections say the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
exclude_patterns = ["_build"]
html_theme = "alabaster"
html_title = "mrptmd"
html_static_path = []
html_theme_options = {"page_width": "1180px", "sidebar_width": "240px"}


sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "gallery",
    # The notebook-style examples; the others are command-line scripts (their usage in their docstrings).
    "filename_pattern": r"python_api\.py$",
    "ignore_pattern": r"(_common|derive_equations|design_device|own_record|small_ensemble)\.py$",
    "reset_argv": "gallery_argv.small_argv",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
}
