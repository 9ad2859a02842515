"""The collapse measure of Eq. 16's Theta scaling (granflow.calibrate.collapse), on synthetic
points (not DEM) with known answers."""

import numpy as np
import xarray as xr

from granflow.calibrate.collapse import collapse_scatter, log_scatter


def test_log_scatter_equals_a_plain_loop():
    rng = np.random.default_rng(1)
    n, k = 300, 7
    bins = rng.integers(-1, k, n)
    bins[bins == 3] = 4            # bin 3 empty
    bins[np.flatnonzero(bins == 5)[1:]] = 6   # bin 5 holds one point only: left out
    y = rng.normal(size=n)
    y[::17] = np.nan
    tot, cnt = 0.0, 0
    for b in range(k):
        m = (bins == b) & np.isfinite(y)
        if m.sum() >= 2:
            tot += ((y[m] - y[m].mean()) ** 2).sum()
            cnt += m.sum()
    got = log_scatter(y, bins, k, np.ones((1, n)))
    assert np.allclose(got, np.sqrt(tot / cnt), rtol=1e-12)


def test_weights_count_points_as_repeated():
    """A bootstrap weight is a repetition, also where it makes a one-point bin count (the last
    case: bin 1 holds one point drawn twice, so it counts with zero deviation)."""
    rng = np.random.default_rng(2)
    cases = [(rng.normal(size=40), rng.integers(0, 3, 40), rng.integers(0, 4, 40)),
             (np.array([0.0, 1.0, 5.0]), np.array([0, 0, 1]), np.array([1, 1, 2]))]
    for y, bins, w in cases:
        repeated = log_scatter(np.repeat(y, w), np.repeat(bins, w), 3, np.ones((1, int(w.sum()))))
        assert np.allclose(log_scatter(y, bins, 3, w[None].astype(float)), repeated, rtol=1e-12)
    assert np.allclose(log_scatter(*cases[1][:2], 3, cases[1][2][None].astype(float)),
                       np.sqrt(0.5 / 4))


def test_exact_theta_scaling_collapses_to_zero_scatter():
    """mu1 = f(I) Theta^(-1/6) exactly: mu1 Theta^(1/6) has no scatter about its bin means
    beyond the variation of f within a bin, which a narrow-bin construction makes zero."""
    rng = np.random.default_rng(3)
    I = np.repeat(10.0 ** np.linspace(-3, -0.5, 11), 30)            # 30 points at each I
    theta = 10.0 ** rng.uniform(-4, -1, I.size)
    mu1 = (0.3 + 0.5 * I) * theta ** (-1 / 6)
    runs = np.repeat([f"r{k}" for k in range(10)], 33)
    pts = xr.Dataset({"I": ("point", I), "mu1": ("point", mu1),
                      "mu1_scaled": ("point", mu1 * theta ** (1 / 6)), "run": ("point", runs)})
    edges = 10.0 ** np.linspace(-3.1, -0.4, 28)
    out = collapse_scatter(pts, "mu1", "mu1_scaled", edges, 50, rng, "c")
    assert float(out["c_scatter_scaled"]) < 1e-12
    assert float(out["c_ratio"]) < 1e-10
    # log mu1 = log f - (1/6) log Theta with log10 Theta uniform over 3 decades
    expected = np.log(10.0) * 3 / np.sqrt(12) / 6
    assert abs(float(out["c_scatter_raw"]) - expected) < 0.1 * expected
    assert int(out["c_points"]) == I.size
