"""The generated room's fixtures."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def modules():
    """The derivation (about 4 s): every generated module's expressions."""
    from mrptmd.derivation.model import all_modules

    return all_modules()
