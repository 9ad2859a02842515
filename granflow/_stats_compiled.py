"""The compiled kernel of :func:`granflow.stats.standard_error` (numba), imported on first use so
that a process whose series take the plain-numpy path never imports numba.  The estimator is
described in :mod:`granflow.stats`.  Cached on disk (``cache=True``) as the coarse-graining's
kernels are (:mod:`granflow.coarse._compiled`).
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: Series handled side by side by the kernel (its inner loops run over them).
_TILE = 64


@numba.njit(cache=True, nogil=True)
def _standard_error(x, s_tau, min_independent, se, resolved):
    """Per column of ``x`` (samples, series) the error and the resolved flag
    (:mod:`granflow.stats`) into ``se`` and ``resolved``.  Samples on the first axis, so that block means (block, grid...)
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
