"""Time averaging in blocks, and the data cuts of Section 2.2.1.

Plain arrays (numpy, or xarray objects through their operators).

Memory stays bounded because the standard errors (:mod:`granflow.stats`) start from block means
(see :func:`block_length` and :func:`block_sums`), computed in the same pass as the mean.
"""

from __future__ import annotations

from itertools import pairwise

import dask
import dask.array as da
import numpy as np
import xarray as xr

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


def shear_mask(gdot, averaging_time: float, min_shear: float = 1.0):
    """True where the total local shear ``gdot * averaging_time`` is below ``min_shear`` (or
    unknown): the first cut of Section 2.2.1."""
    return ~(gdot * averaging_time >= min_shear)


def wall_mask(z, bottom, top, distance: float = 3.0):
    """True within ``distance`` of a wall surface at height ``bottom`` (below) or ``top`` (above):
    the second cut of Section 2.2.1.  A NaN surface means no such wall."""
    return ((z - bottom) < distance) | ((top - z) < distance)


def resolved_error(ds: xr.Dataset, name: str) -> xr.DataArray:
    """Where the standard error of ``name`` is resolved (``<name>_se_resolved``; everywhere for
    data made before the flag existed)."""
    flag = f"{name}_se_resolved"
    return ds[flag] if flag in ds else xr.ones_like(ds["valid"], dtype=bool)


def antisymmetry_summary(ds: xr.Dataset) -> dict:
    """How far the time-averaged contact stress is from symmetric, where ``valid``.

    For each component of the antisymmetric part ``sigma_a`` (from the particle torques): the rms
    of ``sigma_a / sigma_a_se`` (about 1 if it is zero within its error), the fraction of points
    beyond 3 standard errors, the largest ``|sigma_a| / P``, and the points whose error does not
    resolve its correlation time (``unresolved``; their z-scores are unreliable).  Empty when
    ``ds`` has no ``sigma_a``.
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
        unresolved = int((keep & ~resolved_error(ds, name)).sum())
        out[c] = {"points": int(z.size), "unresolved": unresolved,
                  "rms_z": float(np.sqrt(np.mean(z**2))) if z.size else np.nan,
                  "fraction_beyond_3se": float(np.mean(np.abs(z) > 3)) if z.size else np.nan,
                  "max_over_P": float(ratio.max()) if z.size else np.nan}
    return out
