"""DEM-vs-solver comparisons in units of the DEM's uncertainty, on SYNTHETIC arrays."""

from __future__ import annotations

import numpy as np
import pytest
from datasets import PLANTED_Z_NOISY, PLANTED_Z_RESOLVED, uncertainty_arrays

from granflow.solver.metrics import uncertainty_comparison


def test_uncertainty_comparison_recovers_the_planted_z_scores():
    """Known answers: the planted z values give the counts, rms, bias and the fraction within
    2 SE; the relative L2 error is SE/|DEM| (0.1) times the rms z where |DEM| is constant."""
    got = uncertainty_comparison(*uncertainty_arrays())
    assert got["excluded"] == 2
    for region, planted in (("resolved", PLANTED_Z_RESOLVED), ("noise_dominated", PLANTED_Z_NOISY)):
        z = np.array(planted)
        assert got[region]["points"] == z.size
        assert got[region]["rms_z"] == pytest.approx(np.sqrt(np.mean(z**2)), rel=1e-12)
        assert got[region]["mean_z"] == pytest.approx(np.mean(z), abs=1e-12)
        assert got[region]["within_2se"] == np.mean(np.abs(z) <= 2.0)
    assert got["resolved"]["within_2se"] == 0.75
    assert got["resolved"]["rel_l2"] == pytest.approx(0.1 * np.sqrt(23.75 / 8), rel=1e-12)


def test_uncertainty_comparison_against_plain_numpy():
    """Random fields: every number equals a direct numpy computation of the same definitions."""
    rng = np.random.default_rng(8)
    dem = rng.normal(0.0, 1.0, (12, 30))
    se = rng.uniform(0.01, 0.6, dem.shape)
    sol = dem + rng.normal(0.0, 1.5, dem.shape) * se
    got = uncertainty_comparison(sol, dem, se, noise_ratio=0.3)
    noisy = se > 0.3 * np.abs(dem)
    for region, mask in (("resolved", ~noisy), ("noise_dominated", noisy)):
        z = ((sol - dem) / se)[mask]
        ref = np.linalg.norm((sol - dem)[mask]) / np.linalg.norm(dem[mask])
        assert got[region]["points"] == mask.sum()
        assert got[region]["rms_z"] == pytest.approx(np.sqrt(np.mean(z**2)))
        assert got[region]["within_2se"] == pytest.approx(np.mean(np.abs(z) <= 2))
        assert got[region]["rel_l2"] == pytest.approx(ref)


def test_uncertainty_comparison_of_an_empty_region_is_nan():
    """Every point resolved: the noise-dominated region has no point and NaN statistics."""
    dem = np.full((3, 3), 5.0)
    got = uncertainty_comparison(dem + 0.1, dem, np.full((3, 3), 0.1))
    assert got["noise_dominated"]["points"] == 0
    assert np.isnan(got["noise_dominated"]["rms_z"])
    assert got["resolved"]["within_2se"] == 1.0
