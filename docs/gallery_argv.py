"""The gallery's command line (named in conf.py by its qualified name, so that Sphinx can cache the configuration):
every example at the size the tests run it, writing into the docs' build folder."""

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def small_argv(gallery_conf, script_vars):
    out = Path(os.environ.get("MRPTMD_DOCS_OUT", ROOT / "build" / "docs_examples"))
    return ["--small", "--out", str(out / Path(script_vars["src_file"]).stem)]
