"""Shared pytest fixtures."""

import numpy as np
import pytest


@pytest.fixture
def rng():
    """A seeded random generator (tests are reproducible)."""
    return np.random.default_rng(20231092233 % 2**32)
