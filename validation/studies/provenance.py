"""Provenance of a results folder: what produced it, from which inputs, with which packages."""

from __future__ import annotations

import hashlib
import json
import subprocess
from importlib import metadata
from pathlib import Path

import numpy as np

from mrptmd.base.paths import project_folder
from mrptmd.validation.numerics.compiled import compiler

PACKAGES = ("sympy", "casadi", "control", "numpy", "pandas", "scipy", "matplotlib")


def _git(*arguments) -> str | None:
    root = project_folder()
    if root is None:  # an installed package run outside a checkout: no commit to name
        return None
    try:
        result = subprocess.run(["git", *arguments], cwd=root, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return result.stdout.strip() if result.returncode == 0 else None


def _version(package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "not installed"


def provenance(parameter_vector: np.ndarray, records: dict, settings: dict) -> dict:
    """Project version and commit, a hash of the parameter vector, each record file's sha256, package versions."""
    return {
        "project_version": _version("mrptmd"),
        "git_commit": _git("rev-parse", "HEAD") or "unknown",
        "git_uncommitted_changes": bool(_git("status", "--porcelain", "--untracked-files=no")),
        "parameter_sha256": hashlib.sha256(np.asarray(parameter_vector, dtype=float).tobytes()).hexdigest(),
        "parameters": [float(v) for v in parameter_vector],
        "records": {
            name: {"file": record.path.name, "sha256": hashlib.sha256(record.path.read_bytes()).hexdigest()}
            for name, record in records.items()
        },
        "packages": {package: _version(package) for package in PACKAGES},
        "c_compiler": compiler() or "none (CasADi virtual machine)",
        "settings": settings,
    }


def write_provenance(path: Path, **kwargs) -> None:
    path.write_text(json.dumps(provenance(**kwargs), indent=1, sort_keys=True) + "\n")
