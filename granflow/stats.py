"""Standard error of the mean of a correlated series, and whether the series resolves it.

The samples ``y_1 ... y_m`` are frames or the means of equal-length consecutive blocks of frames
(the time average keeps block means to bound its memory).  The error comes from the integrated
autocorrelation time of the samples, summed over a window chosen by Wolff's automatic rule
(U. Wolff, Comput. Phys. Commun. 156, 143 (2004), Sec. 3.3), with the bias of the sample mean
removed.  With the sample autocovariances

    C(t) = (1/m) sum_{i=1}^{m-t} (y_i - ybar) (y_{i+t} - ybar),    t = 0, 1, ...

and, for a window ``W``, ``S(W) = C(0) + 2 sum_{t=1}^{W} C(t)``, ``tau(W) = S(W) / (2 C(0))``:

* the window ``W*`` is the first ``W = 1, 2, ..., (m - 1) // 2`` at which

      g(W) = exp(-W / tau_exp(W)) - tau_exp(W) / sqrt(W m) < 0,
      tau_exp(W) = s_tau / ln((2 tau(W) + 1) / (2 tau(W) - 1)),

  the window that balances the truncated tail of an exponentially decaying autocorrelation
  (first term) against the statistical error of the sum (second); ``s_tau`` = 1.5 (Wolff's
  default).  Where the lags up to ``W`` sum to no positive correlation, ``tau(W) <= 1/2``, the
  window closes before that lag, ``W* = W - 1`` (Wolff closes it at ``W``; taking a lag that
  brings the sum down only adds noise, and with 32 independent samples it made 2.6 % of the
  errors less than half the truth);
* the variance of the mean is

      SE^2 = S(W*) / (m - (2 W* + 1) + W* (W* + 1) / m),

  which is unbiased when the autocorrelation vanishes beyond ``W*``: each ``C(t)`` estimates the
  autocovariance less the variance of the mean, ``E C(t) = (1 - t/m) (Gamma(t) - SE^2)``, and the
  denominator undoes that.  ``W* = 0`` gives the error of independent samples, ``C(0) / (m - 1)``.

The series resolves its own correlation time (``resolved``) when a window closed within
``(m - 1) // 2`` lags and it holds at least ``min_independent`` independent samples of its
slowest correlation:

    N = m / (2 max(tau_int, tau_exp(W*))) >= min_independent,   tau_int = m SE^2 / (2 s_B^2),

with ``s_B^2 = C(0) + SE^2`` the sample variance corrected for the mean.  ``tau_int`` is the
integrated autocorrelation time in samples (1/2 for independent samples: ``N`` is then about
``m``; ``tau_exp = 0`` for ``W* = 0``), and ``tau_exp`` catches a window that the rule closed
early because the autocorrelation decays too slowly for the series to measure (98 % of random
walks of 32 or 128 samples are flagged).  The flag judges each series by its own noisy estimate,
so it is a statement about the run, not a correction.  A resolved error has a statistical error
of its own, and errs high where the samples are independent: scatter 19 % and mean 1.08 of the
truth with 32 independent samples, 10 % and 1.05 with 128.  On AR(1) series of 32 block means,
as the correlation time grows from 0 to a sixteenth and a tenth of the series, the resolved
fraction falls from 0.99 to 0.29 and 0.14; where at least 90 % of the series are resolved their
errors are within 10 % of the truth on average, but where few are, the resolved ones are the low
estimates (0.57 of the truth at a sixteenth), and an unresolved error may be too large or too
small by up to 2x.  A field whose errors are resolved at far fewer than 90 % of its points does
not resolve its correlation time.

Anticorrelated samples get the error of independent samples, an upper bound: a frame-interval
average whose lags sum to about zero (lag-1 autocorrelation -0.5) has a much smaller error.  A
constant series has ``SE = 0`` and counts as resolved; a series with a NaN sample has
``SE = NaN``; two samples give the error of independent samples, not resolved.

The estimator runs as a compiled kernel (numba, :mod:`granflow._stats_compiled`, imported on
first use) or, for at most :data:`PLAIN_VALUES` values while numba is not started
(:func:`granflow._lazy.numba_started`), as the same operations in the same order in plain numpy,
with the same result to the bit: a process whose series are all small never pays numba's
start-up.
"""

from __future__ import annotations

import math

import numpy as np

from granflow import _lazy

#: Wolff's ratio of the exponential to the integrated autocorrelation time in the window rule.
S_TAU = 1.5
#: Fewest independent samples for an error to count as resolved.
MIN_INDEPENDENT = 10.0
#: Largest series (samples times series) whose errors are computed in plain numpy: there numpy's
#: time is below the CPU time that importing numba and loading the cached kernel
#: (:mod:`granflow._stats_compiled`) costs a process (about 0.5 s).
PLAIN_VALUES = 2**16


def method_attrs(s_tau: float = S_TAU, min_independent: float = MIN_INDEPENDENT) -> dict:
    """The estimator and its parameters, for an output's attributes."""
    return {"se_method": "integrated autocorrelation time of the samples, Wolff (2004) automatic "
                         "window, mean-subtraction bias removed (granflow.stats)",
            "se_s_tau": s_tau, "se_min_independent": min_independent}



def _sequential_sum(a) -> np.ndarray:
    """Sum over the first axis in the order of its entries, as the compiled kernel adds (a
    running sum; numpy's own reductions may add pairwise).  The running sum starts at the first
    entry rather than at +0.0: this differs only in the sign of an all-zero sum, which no result
    of the estimator depends on."""
    return np.add.accumulate(a, axis=0)[-1]


def _elementwise(func, a) -> np.ndarray:
    """``func`` (``math.log`` or ``math.exp``) of each value: the C library's function, as the
    compiled kernel calls it (numpy's own may round differently on some CPUs)."""
    return np.fromiter(map(func, a.tolist()), dtype=np.float64, count=a.size)


def _plain_standard_error(x, s_tau, min_independent, se, resolved) -> None:
    """The compiled kernel (:mod:`granflow._stats_compiled`) in plain numpy, all columns side by
    side: the same operations in the same order, so the same bits."""
    m, ncols = x.shape
    mean = _sequential_sum(x) / m
    dev = x - mean
    c0 = _sequential_sum(dev * dev) / m
    total, tau_exp, window = c0.copy(), np.zeros(ncols), np.zeros(ncols, dtype=np.int64)
    found = ~(c0 > 0.0)                    # constant or NaN: no window to find
    lag_w = 0
    while not found.all() and lag_w < (m - 1) // 2:
        lag_w += 1
        noise = 1.0 / math.sqrt(lag_w * m)
        cols = np.flatnonzero(~found)
        d = dev[:, cols]
        extended = total[cols] + 2.0 * _sequential_sum(d[:m - lag_w] * d[lag_w:]) / m
        tau = extended / (2.0 * c0[cols])
        stop = tau <= 0.5                  # no positive correlation up to this lag: not taken
        found[cols[stop]] = True
        cols, tau = cols[~stop], tau[~stop]
        total[cols] = extended[~stop]
        window[cols] = lag_w
        rate = _elementwise(math.log, (2.0 * tau + 1.0) / (2.0 * tau - 1.0)) / s_tau
        tau_exp[cols] = 1.0 / rate
        found[cols[_elementwise(math.exp, -lag_w * rate) < tau_exp[cols] * noise]] = True
    v = total / (m - (2 * window + 1) + window * (window + 1) / m)
    with np.errstate(invalid="ignore"):
        se[:] = np.sqrt(v)
        tau_int = m * v / (2.0 * (c0 + v))
        resolved[:] = found & (m / (2.0 * np.maximum(tau_int, tau_exp)) >= min_independent)
    constant = c0 == 0.0
    se[constant], resolved[constant] = 0.0, True
    nan = ~(c0 >= 0.0)
    se[nan], resolved[nan] = np.nan, False


def standard_error(series, axis: int = 0, s_tau: float = S_TAU,
                   min_independent: float = MIN_INDEPENDENT) -> tuple[np.ndarray, np.ndarray]:
    """Standard error of the mean of correlated samples, and whether the series resolves it.

    Parameters
    ----------
    series : array_like
        Samples (frames, or means of equal-length consecutive blocks of frames) along ``axis``;
        the other axes are independent series (grid points).
    axis : int
        The sample axis.
    s_tau : float
        Wolff's ``S_tau`` of the window rule (module docstring).
    min_independent : float
        Fewest independent samples for a resolved error.

    Returns
    -------
    se : ndarray
        The standard error for each series (module docstring); NaN where a sample is NaN or
        fewer than two samples exist.
    resolved : ndarray of bool
        Whether the series resolves its correlation time.

    Raises
    ------
    ValueError
        If ``s_tau`` or ``min_independent`` is not positive.
    """
    if not (s_tau > 0 and min_independent > 0):
        raise ValueError(f"standard_error: s_tau={s_tau} and min_independent={min_independent} "
                         f"must be positive")
    x = np.moveaxis(np.asarray(series, dtype=float), axis, 0)
    if x.shape[0] < 2:
        return np.full(x.shape[1:], np.nan), np.zeros(x.shape[1:], bool)
    columns = np.ascontiguousarray(x).reshape(x.shape[0], -1)   # a copy only if not samples-major
    se = np.empty(columns.shape[1])
    resolved = np.empty(columns.shape[1], dtype=bool)
    if columns.size <= PLAIN_VALUES and not _lazy.numba_started():
        _plain_standard_error(columns, float(s_tau), float(min_independent), se, resolved)
    else:
        from granflow._stats_compiled import _standard_error

        _standard_error(columns, float(s_tau), float(min_independent), se, resolved)
    return se.reshape(x.shape[1:]), resolved.reshape(x.shape[1:])
