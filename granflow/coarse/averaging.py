"""Time averaging with correlated-frame standard errors, and the data cuts of Section 2.2.1.

Plain arrays (numpy, or xarray objects through their operators).

Standard errors use the automated blocking method of Jonsson (2018, Phys. Rev. E 98, 043304),
a Flyvbjerg-Petersen blocking transformation with a hypothesis test that picks the block length:
the series is repeatedly halved by averaging neighbour pairs (an odd last element is dropped), and
the first level ``j`` at which the remaining levels' lag-1 autocorrelations are consistent with
zero, ``M_j = sum_{k >= j} n_k (gamma_k / s_k^2)^2 < chi2_{0.99}(levels left)``, gives the error
``sqrt(s_j^2 / n_j)``.  When no level passes (too few frames for the correlation time), the
coarsest level with at least four blocks is used: the error is then a lower bound.

Memory stays bounded because blocking starts from block means (see :func:`block_length` and
:func:`block_sums`), computed in the same pass as the mean; the method is unchanged by starting
at a coarser level as long as that first block length is not longer than needed.
"""

from __future__ import annotations

import math
from itertools import pairwise

import dask
import dask.array as da
import numba
import numpy as np
import xarray as xr
from scipy.special import gammaincinv

from granflow.coarse.kernels import accumulate_finite


def block_length(n_frames: int, n_blocks: int) -> int:
    """Frames per first-level block so that at least ``n_blocks`` blocks fit (1 if too few)."""
    if n_frames < 1 or n_blocks < 1:
        raise ValueError(f"need frames and blocks, got n_frames={n_frames}, n_blocks={n_blocks}")
    return max(n_frames // n_blocks, 1)


def nansum_count(frames) -> np.ndarray:
    """Sum over the leading (frame) axis of the finite values, and their count: shape (2, ...)."""
    frames = np.asarray(frames)
    out = np.zeros((2,) + frames.shape[1:])
    flat = out.reshape(2, -1)           # rows stay arrays (views) even for a 1-D series
    for frame in frames:
        accumulate_finite(frame, flat[0], flat[1])
    return out


def add_arrays(*arrays) -> np.ndarray:
    """Sum of arrays of one shape, in order, into a new array."""
    total = arrays[0].copy()
    for a in arrays[1:]:
        total += a
    return total


def _add_into(total: np.ndarray, a) -> np.ndarray:
    """``total += a`` in place (``total`` is a running sum no other task holds)."""
    total += a
    return total


def chained_sum(items):
    """Delayed sum, in order, of delayed arrays of one shape: a chain of additions whose first
    link makes a new array and whose others add into it, so that memory holds one running total
    and the items not yet added, however many there are (a tree of additions holds a partial sum
    per level)."""
    if len(items) == 1:
        return items[0]
    total = dask.delayed(add_arrays, pure=False)(items[0], items[1])
    into = dask.delayed(_add_into, pure=False)
    for a in items[2:]:
        total = into(total, a)
    return total


def group_sums(partials, starts, sizes, b: int, nb: int) -> list:
    """Per-block sums from per-chunk sums, each chunk lying inside one block.

    Parameters
    ----------
    partials : sequence of dask.delayed
        Per frame chunk, in frame order, an array (2, ...) of the sums of the finite values and
        their counts (:func:`nansum_count`, or the coarse-graining's fused equivalent).
    starts, sizes : sequence of int
        First frame position and length of each chunk.
    b, nb : int
        As :func:`block_sums`.

    Returns
    -------
    list of dask.delayed
        For each block (the full ones, then the partial one if any), an array (2, ...).

    Raises
    ------
    ValueError
        If a chunk straddles a block edge.
    """
    starts, sizes = np.asarray(starts), np.asarray(sizes)
    group = np.minimum(starts // b, nb)
    if np.any(np.minimum((starts + sizes - 1) // b, nb) != group):
        raise ValueError("group_sums: a frame chunk straddles a block edge")
    bounds = np.searchsorted(group, np.arange(group[-1] + 2))
    # each block's chunks added one after the other (chained_sum): memory does not grow with
    # the frames a block holds
    return [chained_sum(list(partials[lo:hi])) for lo, hi in pairwise(bounds)]


def block_sums(data, b: int, nb: int) -> list:
    """Per-block sums and counts of the finite samples of a series, lazily, in bounded memory.

    Parameters
    ----------
    data : numpy or dask array, shape (n_frames, ...)
        Per-frame values (NaN where undefined).
    b, nb : int
        Block length and number of full blocks; frames after ``nb * b`` form a last, partial
        block that enters the mean but not the standard error.

    Returns
    -------
    list of dask.delayed
        For each block (the full ones, then the partial one if any), the sum of the finite values
        and their count, shape (2, ...).  Frame chunks are split at block edges (a no-op when the
        caller chunked along them), never merged (:func:`group_sums`).
    """
    data = da.asarray(data)
    nf = data.shape[0]
    starts = np.cumsum((0,) + data.chunks[0])
    edges = np.unique(np.concatenate([starts, np.arange(0, nb * b + 1, b), [nf]]))
    data = data.rechunk((tuple(np.diff(edges)),) + data.shape[1:])
    task = dask.delayed(nansum_count, pure=False)
    return group_sums([task(chunk) for chunk in data.to_delayed().ravel()], edges[:-1],
                      np.diff(edges), b, nb)


def chi2_quantile(p, dof):
    """Quantile ``p`` of the chi-squared distribution with ``dof`` degrees of freedom.

    ``scipy.stats.chi2.ppf``'s formula (the same values, bit for bit), without the start-up cost
    of importing ``scipy.stats`` for one function.
    """
    return 2 * gammaincinv(np.asarray(dof) / 2, p)


def _level_sizes(n: int) -> list[int]:
    """Series lengths of the blocking levels: ``n``, then halved while at least four remain."""
    sizes = [n]
    while sizes[-1] // 2 >= 4:
        sizes.append(sizes[-1] // 2)
    return sizes


#: Series handled side by side by :func:`_blocking_se` (its inner loops run over them).
_TILE = 64


@numba.njit(cache=True, nogil=True)
def _blocking_se(x, q, out):
    """Per column of ``x`` (samples, series): the automated-blocking standard error into ``out``;
    ``q[j]`` is the test threshold of level ``j``.  Samples on the first axis, so that an array
    of block means (block, grid...) needs no transposed copy; the columns are taken ``_TILE`` at
    a time, with the innermost loops over them (contiguous, vectorised), each column's sums in
    the order of its samples."""
    n0, ncols = x.shape
    n_lev = q.size
    buf = np.empty((n0, _TILE))
    mean, var, gamma = np.empty(_TILE), np.empty(_TILE), np.empty(_TILE)
    s2, stat = np.empty((n_lev, _TILE)), np.empty((n_lev, _TILE))
    sizes = np.empty(n_lev, dtype=np.int64)
    for c0 in range(0, ncols, _TILE):
        w = min(_TILE, ncols - c0)
        for k in range(n0):
            for t in range(w):
                buf[k, t] = x[k, c0 + t]
        n = n0
        for j in range(n_lev):
            mean[:w] = 0.0
            for k in range(n):
                for t in range(w):
                    mean[t] += buf[k, t]
            for t in range(w):
                mean[t] /= n
                dev = buf[0, t] - mean[t]
                var[t] = dev * dev
                gamma[t] = 0.0
            for k in range(1, n):
                for t in range(w):
                    dev = buf[k, t] - mean[t]
                    var[t] += dev * dev
                    gamma[t] += dev * (buf[k - 1, t] - mean[t])
            sizes[j] = n
            for t in range(w):
                v = var[t] / n
                g = gamma[t] / n
                s2[j, t] = v
                stat[j, t] = n * (g / v) ** 2 if v > 0 else 0.0
            m = n // 2
            for k in range(m):
                for t in range(w):
                    buf[k, t] = 0.5 * (buf[2 * k, t] + buf[2 * k + 1, t])
            n = m
        for t in range(w):
            first, tail = n_lev - 1, 0.0
            for j in range(n_lev - 1, -1, -1):   # M_j = sum_{k >= j} stat_k
                tail += stat[j, t]
                if tail < q[j]:
                    first = j
            out[c0 + t] = math.sqrt(s2[first, t] / max(sizes[first] - 1, 1))


def blocking_standard_error(series, axis: int = 0, alpha: float = 0.01) -> np.ndarray:
    """Standard error of the mean of a correlated series (automated blocking, Jonsson 2018).

    Parameters
    ----------
    series : array_like
        Samples (frames, or means of equal-length consecutive blocks of frames) along ``axis``;
        other axes are independent series (grid points).
    axis : int
        The sample axis.
    alpha : float
        Significance level of the autocorrelation test.

    Returns
    -------
    ndarray
        The standard error for each independent series; NaN where a sample is NaN or fewer than
        two samples exist.
    """
    x = np.moveaxis(np.asarray(series, dtype=float), axis, 0)
    n = x.shape[0]
    sizes = _level_sizes(n)
    if n < 2:
        return np.full(x.shape[1:], np.nan)
    q = chi2_quantile(1.0 - alpha, np.arange(len(sizes), 0, -1))  # n_lev - j degrees of freedom
    columns = np.ascontiguousarray(x).reshape(n, -1)   # a copy only if not samples-major
    out = np.empty(columns.shape[1])
    _blocking_se(columns, q, out)
    return out.reshape(x.shape[1:])


def shear_mask(gdot, averaging_time: float, min_shear: float = 1.0):
    """True where the total local shear ``gdot * averaging_time`` is below ``min_shear`` (or
    unknown): the first cut of Section 2.2.1."""
    return ~(gdot * averaging_time >= min_shear)


def wall_mask(z, bottom, top, distance: float = 3.0):
    """True within ``distance`` of a wall surface at height ``bottom`` (below) or ``top`` (above):
    the second cut of Section 2.2.1.  A NaN surface means no such wall."""
    return ((z - bottom) < distance) | ((top - z) < distance)


def antisymmetry_summary(ds: xr.Dataset) -> dict:
    """How far the time-averaged contact stress is from symmetric, where ``valid``.

    For each component of the antisymmetric part ``sigma_a`` (from the particle torques): the rms
    of ``sigma_a / sigma_a_se`` (about 1 if it is zero within its error), the fraction of points
    beyond 3 standard errors, and the largest ``|sigma_a| / P``.  Empty when ``ds`` has no
    ``sigma_a``.
    """
    out = {}
    for c in ("xy", "xz", "yz"):
        name = f"sigma_a_{c}"
        if name not in ds:
            continue
        keep = ds["valid"] & (ds[f"{name}_se"] > 0)
        z = (ds[name] / ds[f"{name}_se"]).where(keep).values
        z = z[np.isfinite(z)]
        ratio = (abs(ds[name]) / ds["P"]).where(keep & (ds["P"] > 0))
        out[c] = {"points": int(z.size), "rms_z": float(np.sqrt(np.mean(z**2))) if z.size else np.nan,
                  "fraction_beyond_3se": float(np.mean(np.abs(z) > 3)) if z.size else np.nan,
                  "max_over_P": float(ratio.max()) if z.size else np.nan}
    return out
