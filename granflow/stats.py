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
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: Wolff's ratio of the exponential to the integrated autocorrelation time in the window rule.
S_TAU = 1.5
#: Fewest independent samples for an error to count as resolved.
MIN_INDEPENDENT = 10.0
#: Series handled side by side by the kernel (its inner loops run over them).
_TILE = 64


def method_attrs(s_tau: float = S_TAU, min_independent: float = MIN_INDEPENDENT) -> dict:
    """The estimator and its parameters, for an output's attributes."""
    return {"se_method": "integrated autocorrelation time of the samples, Wolff (2004) automatic "
                         "window, mean-subtraction bias removed (granflow.stats)",
            "se_s_tau": s_tau, "se_min_independent": min_independent}


@numba.njit(cache=True, nogil=True)
def _standard_error(x, s_tau, min_independent, se, resolved):
    """Per column of ``x`` (samples, series) the error and the resolved flag (module docstring)
    into ``se`` and ``resolved``.  Samples on the first axis, so that block means (block, grid...)
    need no transposed copy; the columns are taken ``_TILE`` at a time with the innermost loops
    over them (contiguous, vectorised), each column's sums in the order of its samples."""
    m, ncols = x.shape
    max_lag = (m - 1) // 2
    dev = np.empty((m, _TILE))
    mean, c0, total, lag = (np.empty(_TILE), np.empty(_TILE), np.empty(_TILE),
                            np.empty(_TILE))
    tau_exp = np.empty(_TILE)
    window = np.empty(_TILE, dtype=np.int64)
    found = np.empty(_TILE, dtype=np.bool_)
    for first in range(0, ncols, _TILE):
        w = min(_TILE, ncols - first)
        mean[:w] = 0.0
        for k in range(m):
            for t in range(w):
                mean[t] += x[k, first + t]
        c0[:w] = 0.0
        for t in range(w):
            mean[t] /= m
        for k in range(m):
            for t in range(w):
                d = x[k, first + t] - mean[t]
                dev[k, t] = d
                c0[t] += d * d
        n_open = 0
        for t in range(w):
            c0[t] /= m
            total[t] = c0[t]
            tau_exp[t] = 0.0
            window[t] = 0
            found[t] = not c0[t] > 0.0     # constant or NaN: no window to find
            if not found[t]:
                n_open += 1
        lag_w = 0
        while n_open > 0 and lag_w < max_lag:
            lag_w += 1
            noise = 1.0 / math.sqrt(lag_w * m)
            lag[:w] = 0.0
            for k in range(m - lag_w):
                for t in range(w):
                    lag[t] += dev[k, t] * dev[k + lag_w, t]
            for t in range(w):
                if found[t]:
                    continue
                extended = total[t] + 2.0 * lag[t] / m
                tau = extended / (2.0 * c0[t])
                if tau <= 0.5:             # no positive correlation up to this lag: not taken
                    found[t] = True
                    n_open -= 1
                    continue
                total[t] = extended
                window[t] = lag_w
                rate = math.log((2.0 * tau + 1.0) / (2.0 * tau - 1.0)) / s_tau
                tau_exp[t] = 1.0 / rate
                if math.exp(-lag_w * rate) < tau_exp[t] * noise:
                    found[t] = True
                    n_open -= 1
        for t in range(w):
            c = c0[t]
            if not c >= 0.0:               # a NaN sample
                se[first + t] = np.nan
                resolved[first + t] = False
                continue
            if c == 0.0:
                se[first + t] = 0.0
                resolved[first + t] = True
                continue
            lw = window[t]
            v = total[t] / (m - (2 * lw + 1) + lw * (lw + 1) / m)   # > 0: S(W*) >= C(0)
            se[first + t] = math.sqrt(v)
            tau_int = m * v / (2.0 * (c + v))
            resolved[first + t] = (found[t]
                                   and m / (2.0 * max(tau_int, tau_exp[t])) >= min_independent)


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
    _standard_error(columns, float(s_tau), float(min_independent), se, resolved)
    return se.reshape(x.shape[1:]), resolved.reshape(x.shape[1:])
