"""Shared pytest fixtures."""

import importlib
import sys
from pathlib import Path

import numpy as np
import pytest

#: The figure scripts' folder: they import each other as top-level modules.
FIGDIR = Path(__file__).resolve().parent.parent / "paper_figures"


@pytest.fixture(scope="session")
def figure_module():
    """Import a module of ``paper_figures/`` by name (``figure_module("report")``)."""
    if str(FIGDIR) not in sys.path:
        sys.path.insert(0, str(FIGDIR))
    return importlib.import_module


@pytest.fixture
def rng():
    """A seeded random generator (tests are reproducible)."""
    return np.random.default_rng(20231092233 % 2**32)


@pytest.fixture
def root(tmp_path):
    """An empty catalog folder."""
    path = tmp_path / "catalog"
    path.mkdir()
    return path


@pytest.fixture
def catalog_at_root(monkeypatch, root):
    """Every ``granflow.catalog.add`` of the test goes into :func:`root`, whatever root its
    caller passes (the commands add to the project's catalog)."""
    from granflow import catalog

    add = catalog.add
    monkeypatch.setattr(catalog, "add", lambda *args, **kwargs: add(*args, **{**kwargs,
                                                                           "root": root}))
    return root


@pytest.fixture(params=["compiled", "plain"])
def kernel_path(request, monkeypatch):
    """The test on numba's compiled kernels, then on their plain-numpy path
    (:mod:`granflow.coarse.plain`, ``granflow.stats._plain_standard_error``), each forced
    (:func:`force_path`)."""
    force_path(monkeypatch, request.param)
    return request.param


def force_path(monkeypatch, path: str) -> None:
    """Send every fused sum and standard error to the ``"compiled"`` or the ``"plain"`` path,
    whatever its size and whether numba is started in this process."""
    from granflow import _lazy, stats
    from granflow.coarse import kernels

    plain = path == "plain"
    monkeypatch.setattr(kernels, "PLAIN_CANDIDATES", 2**62 if plain else -1)
    monkeypatch.setattr(stats, "PLAIN_VALUES", 2**62 if plain else -1)
    monkeypatch.setattr(_lazy, "numba_started", lambda: False)
