"""The derivation room's fixtures."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def comparisons():
    from mrptmd.derivation.comparison import comparisons as build

    return {c.equation: c for c in build()}
