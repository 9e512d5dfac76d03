"""Shared fixtures: the derivation is built once per test session (about 3 s)."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(scope="session")
def modules():
    from mrptmd.derivation.model import all_modules

    return all_modules()


@pytest.fixture(scope="session")
def comparisons():
    from mrptmd.derivation.comparison import comparisons as build

    return {c.equation: c for c in build()}


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)
