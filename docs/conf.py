"""The manual's Sphinx configuration: the API reference from the numpydoc docstrings, the gallery executed at its
small size (``--small``), the architecture and the command line from the project's own files, and the pages on the
commands and the studies written in Markdown (myst-parser)."""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))  # the gallery's scripts import their shared _common
sys.path.insert(0, str(ROOT / "docs"))  # gallery_argv, bad_input_table

# The config reference is written from the declared fields the checker uses, so it cannot drift from the program.
import mrptmd  # noqa: E402
from mrptmd.validation.api.reference import config_reference_markdown  # noqa: E402

(ROOT / "docs" / "generated").mkdir(exist_ok=True)
(ROOT / "docs" / "generated" / "config_reference.md").write_text(config_reference_markdown())
# The bad-input table likewise from the catalogue of cases the tests run (read as data: no test is imported).
from bad_input_table import bad_input_markdown  # noqa: E402

(ROOT / "docs" / "generated" / "bad_input_table.md").write_text(bad_input_markdown())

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
templates_path = ["_templates"]  # a class page without the summary tables of __init__ and the fields
autodoc_typehints = "none"  # numpydoc's Parameters sections say the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
exclude_patterns = ["_build", "generated/bad_input_table.md"]  # a part of bad_input.md, not a page
html_theme = "alabaster"
html_title = "mrptmd"
html_static_path = []
html_theme_options = {"page_width": "1180px", "sidebar_width": "240px"}


sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "gallery",
    # The notebook-style examples; the others are command-line scripts (their usage in their docstrings).
    "filename_pattern": r"(python_api|own_damper)\.py$",
    "ignore_pattern": r"(_common|derive_equations|design_device|own_record|small_ensemble)\.py$",
    "reset_argv": "gallery_argv.small_argv",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
}

# A class page documents its methods and properties in full (their Parameters, Returns and Examples), in the order of
# the source, beside the summary tables of the autosummary template.
autodoc_default_options = {"members": True}
autodoc_member_order = "bysource"

# numpydoc checks the docstrings of the Python API and of its public methods as autodoc renders them, and -W makes a
# finding fail `make docs`: so none of them can lose its summary, Parameters, Returns or Examples unnoticed.
numpydoc_validation_checks = {
    "GL06",  # a section numpydoc does not know (a misspelt title)
    "GL07",  # sections out of numpydoc's order
    "GL08",  # no docstring
    "SS01",  # no summary
    "SS06",  # a summary longer than one line
    "PR01",  # a parameter not documented
    "PR02",  # a parameter documented that the signature does not have
    "PR03",  # parameters documented out of the signature's order
    "PR04",  # a parameter without its type
    "PR07",  # a parameter without its description
    "RT01",  # no Returns section, where the function returns something
    "RT02",  # a Returns section naming its value rather than giving its type
    "RT03",  # a return value without its description
    "EX01",  # no Examples section
}
# Only the API's names and their public members (autodoc renders nothing else today; a page added later on another
# module is not held to these sections).
numpydoc_validation_exclude = {rf"^(?!mrptmd\.(?:{'|'.join(mrptmd.__all__)})(?:\.[a-z]\w*)?$)"}
