"""The standard error of correlated means (granflow.stats) on synthetic AR(1) series, whose
error is known exactly, and against a plain-numpy statement of the same estimator; its
plain-numpy path against the compiled kernel, to the bit."""

import numpy as np
import pytest
from scipy.signal import lfilter

from granflow import _lazy, stats
from granflow.stats import standard_error

N_FRAMES = 4096
#: Correlation times (frames) of the accuracy checks: 0 to n/16, up to twice the first block.
TAUS = (0.0, 16.0, 64.0, 128.0, 256.0)
TOLERANCE = (0.85, 1.15)


def ar1(rng, tau, n, m):
    """``m`` independent stationary AR(1) series of ``n`` frames, unit innovations,
    ``rho = exp(-1 / tau)`` (synthetic)."""
    rho = np.exp(-1.0 / tau) if tau > 0 else 0.0
    e = rng.normal(size=(n, m))
    e[0] /= np.sqrt(1.0 - rho**2)          # the first frame from the stationary distribution
    return lfilter([1.0], [1.0, -rho], e, axis=0)


def ar1_standard_error(tau, n):
    """Exact standard error of the mean of ``n`` frames of :func:`ar1`:
    ``SE^2 = sigma^2 / n * (1 + 2 sum_{k=1}^{n-1} (1 - k/n) rho^k)``, ``sigma^2 = 1/(1 - rho^2)``
    (tends to ``sigma^2 / n * (1 + rho) / (1 - rho)``)."""
    rho = np.exp(-1.0 / tau) if tau > 0 else 0.0
    k = np.arange(1, n)
    return np.sqrt(1.0 / (1.0 - rho**2) / n * (1.0 + 2.0 * np.sum((1.0 - k / n) * rho**k)))


def block_means(x, n_blocks):
    return x.reshape(n_blocks, x.shape[0] // n_blocks, -1).mean(axis=1)


@pytest.fixture(scope="module")
def series():
    """Per correlation time, 1500 series of N_FRAMES frames (seeded)."""
    rng = np.random.default_rng(151)
    return {tau: ar1(rng, tau, N_FRAMES, 1500) for tau in TAUS + (N_FRAMES / 10,)}


@pytest.mark.parametrize("n_blocks", [32, 128])
@pytest.mark.parametrize("tau", TAUS)
def test_mean_error_matches_ar1_with_blocks_shorter_than_the_correlation(series, n_blocks, tau):
    """Over many series, the mean estimated error is within 15 % of the exact one, for
    correlation times up to twice (32 blocks of 128 frames) or eight times (128 blocks of 32) the
    first block; where at least 90 % of the series are resolved, so are the resolved ones."""
    se, resolved = standard_error(block_means(series[tau], n_blocks), axis=0)
    ratio = se / ar1_standard_error(tau, N_FRAMES)
    assert TOLERANCE[0] <= ratio.mean() <= TOLERANCE[1], ratio.mean()
    if resolved.mean() >= 0.9:
        assert TOLERANCE[0] <= ratio[resolved].mean() <= TOLERANCE[1], ratio[resolved].mean()


@pytest.mark.parametrize("n_blocks", [32, 128])
def test_resolved_where_the_run_is_long_enough(series, n_blocks):
    """Independent frames and a correlation time of 16 frames (a 256th of the run): nearly all
    resolved."""
    for tau in (0.0, 16.0):
        _, resolved = standard_error(block_means(series[tau], n_blocks), axis=0)
        assert resolved.mean() >= 0.95, (tau, resolved.mean())


@pytest.mark.parametrize("n_blocks", [32, 128])
def test_unresolved_where_the_correlation_spans_the_window(series, rng, n_blocks):
    """A correlation time of a tenth of the run (5 independent samples), and a random walk (no
    finite correlation time): flagged."""
    _, resolved = standard_error(block_means(series[N_FRAMES / 10], n_blocks), axis=0)
    assert resolved.mean() <= 0.25, resolved.mean()
    walk = rng.normal(size=(N_FRAMES, 1500)).cumsum(axis=0)
    _, resolved = standard_error(block_means(walk, n_blocks), axis=0)
    assert resolved.mean() <= 0.05, resolved.mean()


@pytest.mark.parametrize("tau", [0.0, 64.0, 128.0])
def test_seed_to_seed_z_scores(rng, tau):
    """Two independent runs of 32 blocks: their mean difference over the combined error has rms
    in [0.8, 1.25] (the criterion for real seeds), first blocks up to as long as the
    correlation time."""
    a, b = (block_means(ar1(rng, tau, N_FRAMES, 1500), 32) for _ in range(2))
    z = (a.mean(axis=0) - b.mean(axis=0)) / np.hypot(standard_error(a)[0], standard_error(b)[0])
    assert 0.8 <= np.sqrt(np.mean(z**2)) <= 1.25, np.sqrt(np.mean(z**2))


def reference(x, s_tau=1.5, min_independent=10.0):
    """The estimator of granflow.stats in plain numpy, window by window over axis 0."""
    m = x.shape[0]
    dev = x - x.mean(axis=0)
    c0 = (dev**2).sum(axis=0) / m
    total, window, tau_exp = c0.copy(), np.zeros(x.shape[1], int), np.zeros(x.shape[1])
    open_ = c0 > 0
    found = np.zeros(x.shape[1], bool)
    for w in range(1, (m - 1) // 2 + 1):
        extended = total + 2 * (dev[:-w] * dev[w:]).sum(axis=0) / m
        with np.errstate(invalid="ignore", divide="ignore"):
            tau = extended / (2 * c0)
            t_e = np.where(tau > 0.5, s_tau / np.log((2 * tau + 1) / (2 * tau - 1)), 0.0)
            g = np.exp(-w / t_e) - t_e / np.sqrt(w * m)
        taken = open_ & (tau > 0.5)
        total = np.where(taken, extended, total)
        window = np.where(taken, w, window)
        tau_exp = np.where(taken, t_e, tau_exp)
        stop = open_ & ((tau <= 0.5) | (g < 0))
        found |= stop
        open_ &= ~stop
    v = total / (m - (2 * window + 1) + window * (window + 1) / m)
    with np.errstate(invalid="ignore", divide="ignore"):
        se = np.sqrt(v)
        n_ind = m / (2 * np.maximum(m * v / (2 * (c0 + v)), tau_exp))
    resolved = found & (n_ind >= min_independent)
    se = np.where(c0 == 0, 0.0, se)
    resolved = np.where(c0 == 0, True, resolved)
    return np.where(np.isnan(c0), np.nan, se), resolved & ~np.isnan(c0)


def mixed_series(rng, m):
    """Independent, correlated and drifting columns, a constant one, one with a NaN sample, one
    of negative zeros and one alternating; more columns than one tile of the kernel."""
    x = rng.normal(size=(m, 150)).cumsum(axis=0) * 0.3 + rng.normal(size=(m, 150))
    x[:, 50:100] = ar1(rng, 3.0, m, 50)
    x[:, 0] = 1.5
    x[m // 2, 1] = np.nan
    x[:, 2] = -0.0
    x[:, 3] = np.resize([1.0, -1.0], m)
    return x


@pytest.mark.parametrize("m", [2, 3, 4, 5, 7, 8, 31, 32, 33, 100, 1024])
def test_kernel_matches_numpy_reference(rng, m, kernel_path):
    """The mixed series (:func:`mixed_series`), with the samples on the last axis, compiled and
    on the plain-numpy path."""
    x = mixed_series(rng, m)
    ref_se, ref_resolved = reference(x)
    se, resolved = standard_error(x.T, axis=1)
    np.testing.assert_allclose(se, ref_se, rtol=1e-12, equal_nan=True)
    np.testing.assert_array_equal(resolved, ref_resolved)
    assert se[0] == 0.0 and resolved[0] and np.isnan(se[1]) and not resolved[1]


@pytest.mark.parametrize("m", [2, 3, 5, 32, 33, 100, 1024])
def test_plain_path_is_bit_identical_to_the_compiled_kernel(rng, monkeypatch, m):
    """Small series take the plain-numpy path (at most ``PLAIN_VALUES`` values while numba is
    not started), larger ones the compiled kernel; both give the same bits on the mixed series
    and on AR(1) series long enough for wide windows."""
    x = np.concatenate([mixed_series(rng, m), ar1(rng, 30.0, m, 40)], axis=1)
    monkeypatch.setattr(_lazy, "numba_started", lambda: False)
    monkeypatch.setattr(stats, "PLAIN_VALUES", -1)
    compiled = standard_error(x)
    monkeypatch.setattr(stats, "PLAIN_VALUES", x.size)
    calls, plain_error = [], stats._plain_standard_error
    monkeypatch.setattr(stats, "_plain_standard_error",
                        lambda *args: calls.append(1) or plain_error(*args))
    plain = standard_error(x)
    assert calls
    np.testing.assert_array_equal(plain[0], compiled[0])
    np.testing.assert_array_equal(plain[1], compiled[1])
    assert 0 < compiled[1].sum() < x.shape[1] or m < 32


def test_short_series_and_bad_parameters():
    se, resolved = standard_error(np.array([1.0]))
    assert np.isnan(se) and not resolved
    se, resolved = standard_error(np.array([1.0, 2.0]))     # no window: independent samples
    assert se == pytest.approx(0.5) and not resolved
    alternating = np.array([1.0, -1.0] * 8)        # anticorrelated: window 0, independent
    se, resolved = standard_error(alternating)
    assert se == pytest.approx(alternating.std(ddof=1) / 4) and resolved
    with pytest.raises(ValueError, match="min_independent"):
        standard_error(np.ones(8), min_independent=0)


def test_wall_pressure_summary_of_correlated_frames(rng):
    """The top-wall pressure of 20,000 correlated frames (tau = 20): mean, the exact error within
    10 % and resolved; a drifting pressure is flagged (1 / 0: netCDF attributes)."""
    import xarray as xr

    from granflow.dem.measure import wall_pressure_summary

    n, tau = 20_000, 20.0
    p = 2.0 + 0.1 * ar1(rng, tau, n, 1)[:, 0]
    out = wall_pressure_summary(xr.Dataset({"wall_pressure": ("frame", p)}))
    assert out["wall_pressure_mean"] == pytest.approx(p.mean())
    assert out["wall_pressure_se"] == pytest.approx(0.1 * ar1_standard_error(tau, n), rel=0.1)
    assert out["wall_pressure_se_resolved"] == 1
    drift = xr.Dataset({"wall_pressure": ("frame", 2.0 + 0.01 * rng.normal(size=n).cumsum())})
    assert wall_pressure_summary(drift)["wall_pressure_se_resolved"] == 0
    assert wall_pressure_summary(xr.Dataset()) == {}
