"""Regression kernels: panel regression (calibrated errors over many seeds), weighted least
squares, the bin-balanced power-sum fit and the global exponent fit."""

import numpy as np
import pytest
import xarray as xr

from granflow.calibrate.exponents import PANEL_I_STAR, global_exponent, panel_exponent
from granflow.calibrate.master import power_sum_fit
from granflow.calibrate.regression import panel_regression, weighted_lstsq


def test_panel_regression_recovers_planted_exponent_with_calibrated_errors(rng):
    """4000 seeds at once: the estimate is unbiased and ~68 % of seeds lie within one reported
    standard error (binomial spread of that share: 0.7 %)."""
    seeds, K, per_panel, p = 4000, 5, 25, 0.154
    panel = np.repeat(np.arange(K), per_panel)
    intercept = np.log([0.02, 0.03, 0.04, 0.05, 0.07])
    x = rng.normal(np.log(0.01), 0.6, (seeds, K * per_panel))
    y = intercept[panel] - p * x + rng.normal(0.0, 0.25, x.shape)
    res = panel_regression(x, y, panel, K)
    est, se = -res["slope"], res["slope_se"]
    inside = np.mean(np.abs(est - p) < se)
    assert 0.65 < inside < 0.715, inside
    assert abs(est.mean() - p) < 4 * est.std() / np.sqrt(seeds)
    assert abs(se.mean() / est.std() - 1) < 0.05
    np.testing.assert_allclose(res["intercept"].mean(0), intercept, atol=0.01)
    assert np.all(res["dof"] == K * per_panel - K - 1)


def test_panel_regression_ignores_points_outside_panels(rng):
    panel = np.array([0, 0, 0, 1, 1, 1, -1, -1])
    x = rng.standard_normal(8)
    y = np.array([1, 1, 1, 2, 2, 2, 0, 0]) + 0.5 * x
    y[-2:] = 100.0
    res = panel_regression(x, y, panel, 2)
    np.testing.assert_allclose([res["slope"], *res["intercept"]], [0.5, 1, 2], atol=1e-12)


def test_panel_with_fewer_than_three_points_names_the_panel():
    I = np.r_[np.full(10, 3e-4), np.full(10, 6e-4), np.full(10, 1.2e-3), np.full(10, 2.4e-3),
              np.full(2, 4.8e-3)]
    theta = np.linspace(0.001, 0.01, I.size)
    pts = xr.Dataset({"I": ("point", I), "Theta": ("point", theta), "mu2": ("point", theta**-0.15)})
    with pytest.raises(ValueError, match=r"mu2 panel I\* = 0\.0048 has 2 points, fewer than the 3"):
        panel_exponent(pts, "mu2")
    pts["mu2"][-1] = -0.01  # a non-positive mu2 has no logarithm and does not count
    with pytest.raises(ValueError, match="has 1 points"):
        panel_exponent(pts, "mu2")


def test_panel_exponent_on_labelled_points(rng):
    n = 400
    I = rng.choice(PANEL_I_STAR, n) * rng.uniform(0.91, 1.09, n)
    theta = 10 ** rng.uniform(-3.5, -1.5, n)
    pts = xr.Dataset({"I": ("point", I), "Theta": ("point", theta),
                      "mu1": ("point", 0.5 * I**0.3 * theta**-0.17)})
    out = panel_exponent(pts, "mu1")
    np.testing.assert_allclose(out["p"], 0.17, atol=0.01)  # I varies +-10 % inside a panel
    assert int(out["p_count"].sum()) == n and out["p"].attrs["units"] == "1"


def test_weighted_lstsq_matches_ordinary_least_squares(rng):
    X = np.column_stack([np.ones(50), rng.standard_normal(50), rng.standard_normal(50)])
    y = X @ [1.0, -2.0, 0.5] + 0.1 * rng.standard_normal(50)
    w = np.ones(50)
    w[:5] = 0
    beta, cov = weighted_lstsq(X, y, w)
    ref, ssr, *_ = np.linalg.lstsq(X[5:], y[5:], rcond=None)
    np.testing.assert_allclose(beta, ref, rtol=1e-10)
    np.testing.assert_allclose(cov, ssr[0] / (45 - 3) * np.linalg.inv(X[5:].T @ X[5:]), rtol=1e-9)
    # a replicate that cannot determine the coefficients is NaN, not a min-norm guess
    ws = np.stack([w, np.r_[np.ones(2), np.zeros(48)]])
    beta, _ = weighted_lstsq(X, y, ws)
    assert np.isfinite(beta[0]).all() and np.isnan(beta[1]).all()


def test_power_sum_fit_recovers_planted_coefficients(rng):
    exps, coef = (0.21, 0.4, 0.8, 1.6), np.array([0.141, 0.132, 0.29, -0.05])
    I = 10 ** rng.uniform(-4, 0, 300)
    y = (I[:, None] ** np.array(exps)) @ coef
    bins = np.clip(((np.log10(I) + 4) * 5).astype(int), 0, 19)
    got, boot = power_sum_fit(I, y, exps, bins, rng.integers(0, 6, 300), 50, rng)
    np.testing.assert_allclose(got, coef, rtol=1e-8)
    assert boot.shape == (50, 4)
    np.testing.assert_allclose(np.nanmean(boot, 0), coef, rtol=1e-6)


def test_global_exponent_recovers_planted(rng):
    n = 3000
    I = 10 ** rng.uniform(-4, -0.5, n)
    theta = 10 ** rng.uniform(-3, -1, n) * I**0.5
    mu = (0.1 * I**0.29 + 0.2 * I**1.2) * theta**-0.15 * np.exp(0.02 * rng.standard_normal(n))
    pts = xr.Dataset({"I": ("point", I), "Theta": ("point", theta), "mu2": ("point", mu)})
    out = global_exponent(pts, "mu2", degree=4)
    assert abs(float(out["p"]) - 0.15) < 4 * float(out["p_se"]) + 2e-3
    assert int(out["p_n_points"]) == n


def test_frequency_weights_equal_repeated_points(rng):
    panel = np.repeat(np.arange(3), 8)
    x, y = rng.standard_normal(24), rng.standard_normal(24)
    w = rng.integers(0, 3, 24)
    w[[0, 1, 2, 8, 9, 10, 16, 17, 18]] = 1
    got = panel_regression(x, y, panel, 3, weights=w)
    rep = panel_regression(np.repeat(x, w), np.repeat(y, w), np.repeat(panel, w), 3)
    for key in ("slope", "slope_se", "intercept", "intercept_se", "count", "dof"):
        np.testing.assert_allclose(got[key], rep[key], rtol=1e-12)
    w2 = np.stack([np.ones(24), np.r_[np.ones(16), np.zeros(8)]])
    res = panel_regression(x, y, panel, 3, weights=w2, strict=False)
    assert np.isfinite(res["slope"][0]) and np.isnan(res["slope"][1])


def test_run_bootstrap_sees_errors_shared_within_a_run(rng):
    """A random factor per run (as a run-level calibration error would be) makes the points of a
    run correlated: the OLS error misses it, the bootstrap over runs does not."""
    n_runs, per_run = 40, 30
    run = np.repeat(np.arange(n_runs), per_run)
    I = rng.choice(PANEL_I_STAR, run.size) * rng.uniform(0.92, 1.08, run.size)
    theta = 10 ** (rng.uniform(-3, -1, n_runs)[run] + rng.normal(0, 0.05, run.size))
    mu2 = 0.1 * I**0.3 * theta**-0.15 * np.exp(rng.normal(0, 0.1, n_runs)[run]
                                                + rng.normal(0, 0.01, run.size))
    pts = xr.Dataset({"I": ("point", I), "Theta": ("point", theta), "mu2": ("point", mu2)},
                     coords={"run": ("point", [f"r{k:02d}" for k in run])})
    out = panel_exponent(pts, "mu2", n_boot=200, rng=rng)
    assert float(out["p_boot_se"]) > 3 * float(out["p_se"])
    assert int(out["p_boot_n"]) == 200
    assert abs(float(out["p"]) - 0.15) < 4 * float(out["p_boot_se"])
    glob = global_exponent(pts, "mu2", degree=2, n_boot=100, rng=rng)
    assert float(glob["p_boot_se"]) > 3 * float(glob["p_se"])
