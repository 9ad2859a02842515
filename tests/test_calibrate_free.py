"""Master curves with free exponents (granflow.calibrate.free) on SYNTHETIC planted points."""

from __future__ import annotations

import numpy as np
import pytest
from datasets import FREE_PLANTED, free_fit_points

from granflow.calibrate.free import free_fit, free_power_fit
from granflow.calibrate.master import log_bins


def test_free_fit_recovers_planted_exponents_from_noisy_points():
    """1 % noise: the exponents of I and of Theta come back within a few bootstrap errors of
    the planted ones, started from exponents well off them, and the errors are small."""
    pts = free_fit_points(noise=0.01)
    got = free_fit(pts, "mu", (0.5, 1.5), log_bins(pts["I"].values), p=0.0, n_boot=20,
                   rng=np.random.default_rng(1), name="f")
    e, e_se = got["f_free_exponent"].values, got["f_free_exponent_se"].values
    np.testing.assert_allclose(e, FREE_PLANTED["exponents"], atol=0.03)
    assert float(got["f_free_p"]) == pytest.approx(FREE_PLANTED["p"], abs=0.01)
    assert np.all(np.abs(e - FREE_PLANTED["exponents"]) < 4 * e_se + 1e-3)
    assert 0 < float(got["f_free_p_se"]) < 0.01
    np.testing.assert_allclose(got["f_free_coefficient"], FREE_PLANTED["coefficients"],
                               rtol=0.15)
    assert float(got["f_free_rms_residual"]) > 0


def test_free_fit_is_exact_on_noise_free_points_and_without_theta():
    """No noise: exponents and coefficients to 1e-6; with Theta left out, a single power law
    (the form of f3) is recovered from a wrong start."""
    pts = free_fit_points(noise=0.0)
    got = free_power_fit(pts["I"].values, pts["mu"].values, pts["Theta"].values, (0.6, 2.0), 0.0)
    np.testing.assert_allclose(got["exponents"], FREE_PLANTED["exponents"], atol=1e-6)
    np.testing.assert_allclose(got["coefficients"], FREE_PLANTED["coefficients"], rtol=1e-6)
    assert got["p"] == pytest.approx(FREE_PLANTED["p"], abs=1e-6)
    I = np.logspace(-3, -0.5, 50)
    line = free_power_fit(I, -0.045 * I**1.0, None, (0.5,))
    assert line["exponents"][0] == pytest.approx(1.0, abs=1e-6)
    assert line["coefficients"][0] == pytest.approx(-0.045, rel=1e-6)
    assert np.isnan(line["p"])


def test_held_p_and_the_weighted_rms_are_those_of_the_fit():
    """p held at its planted value: the exponents come back exactly (noise-free); the
    bin-weighted rms of weighted_rms is the objective the free fit reports, and any other curve
    (the planted one with a changed coefficient) scores worse."""
    from granflow.calibrate.free import weighted_rms
    from granflow.rheology.parameters import PowerSum

    pts = free_fit_points(noise=0.02)
    edges = log_bins(pts["I"].values)
    got = free_fit(pts, "mu", (0.5, 1.5), edges, p=FREE_PLANTED["p"], name="f", fit_p=False)
    assert "f_free_p" not in got
    fitted = PowerSum(tuple(got["f_free_coefficient"].values), tuple(got["f_free_exponent"].values))
    rms = weighted_rms(pts, "mu", fitted, edges, FREE_PLANTED["p"])
    assert rms == pytest.approx(float(got["f_free_rms_residual"]), rel=1e-9)
    other = PowerSum((0.13, 0.35), FREE_PLANTED["exponents"])
    assert weighted_rms(pts, "mu", other, edges, FREE_PLANTED["p"]) > rms
    exact = free_fit(free_fit_points(noise=0.0), "mu", (0.5, 1.5), edges, p=FREE_PLANTED["p"],
                     name="f", fit_p=False)
    np.testing.assert_allclose(exact["f_free_exponent"], FREE_PLANTED["exponents"], atol=1e-6)
