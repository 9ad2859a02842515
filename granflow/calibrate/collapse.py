"""How much better a Theta-scaled friction collapses onto one curve of I (Figure 4, Eq. 16).

The non-local spread of ``mu1(I)`` at low I is the Theta dependence that Eq. 16 absorbs:
``mu1 Theta^p1`` should scatter less about a curve of I than ``mu1`` does.  The scatter of a
positive quantity ``y`` is measured as the rms deviation of ``log y`` from its mean in each bin of
``log I`` (bins with at least two points, pooled), so it needs no fitted curve; its error comes
from a bootstrap over runs (:func:`granflow.calibrate.regression.run_multiplicities`), like every
other calibration error.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granflow.calibrate.regression import run_multiplicities


def log_scatter(log_y, bin_index, n_bins: int, weights) -> np.ndarray:
    """Weighted rms of ``log_y`` about its bin means, over the bins holding at least two points.

    A weight counts a point as that many repeated points (a bootstrap replicate is the data set
    with its runs repeated), so a bin of one point drawn twice counts, with zero deviation.

    Parameters
    ----------
    log_y : ndarray, shape (n,)
        NaN excludes a point.
    bin_index : ndarray of int, shape (n,)
        Bin of each point, -1 for none.
    n_bins : int
    weights : ndarray, shape (..., n)
        Point weights (bootstrap multiplicities; ones for the data).

    Returns
    -------
    ndarray, shape (...)
    """
    ok = np.isfinite(log_y) & (bin_index >= 0)
    onehot = ((bin_index[:, None] == np.arange(n_bins)[None, :]) & ok[:, None]).astype(float)
    w = np.where(ok, weights, 0.0)
    y = np.where(ok, log_y, 0.0)
    wsum = w @ onehot                                                   # (..., K)
    w = w * ((wsum >= 2) @ onehot.T)                                    # bins of >= 2 points
    with np.errstate(invalid="ignore", divide="ignore"):
        means = np.nan_to_num((w * y) @ onehot / wsum)
        return np.sqrt((w * (y - means @ onehot.T) ** 2).sum(axis=-1) / w.sum(axis=-1))


def collapse_scatter(pts: xr.Dataset, raw: str, scaled: str, edges, n_boot: int, rng,
                     name: str) -> xr.Dataset:
    """Scatter of ``raw`` and ``scaled`` about their bin means in bins of I, and their ratio.

    Parameters
    ----------
    pts : Dataset
        Calibration points with ``I``, ``run`` and the two variables (positive where defined).
    raw, scaled : str
        For example ``mu1`` and ``mu1_scaled``.
    edges : ndarray
        Bin edges in I.
    n_boot : int
        Bootstrap replicates over runs.
    name : str
        Prefix of the output variables.

    Returns
    -------
    Dataset
        ``<name>_scatter_raw``, ``<name>_scatter_scaled`` (rms of the natural log),
        ``<name>_ratio`` (scaled over raw; below 1 means the scaling collapses the data) and their
        bootstrap standard errors ``_se``, and ``<name>_points``.
    """
    I = pts["I"].values
    bin_index = np.digitize(I, edges) - 1
    bin_index = np.where((bin_index >= 0) & (bin_index < len(edges) - 1), bin_index, -1)
    _, run_index = np.unique(pts["run"].values.astype(str), return_inverse=True)
    weights = run_multiplicities(run_index, n_boot, rng)
    with np.errstate(invalid="ignore", divide="ignore"):
        both = np.isfinite(np.log(pts[raw].values)) & np.isfinite(np.log(pts[scaled].values))
        est = {k: log_scatter(np.where(both, np.log(pts[v].values), np.nan), bin_index,
                              len(edges) - 1, weights)
               for k, v in (("raw", raw), ("scaled", scaled))}
    est["ratio"] = est["scaled"] / est["raw"]
    long = {"raw": f"rms of log {raw} about its means in bins of I",
            "scaled": f"rms of log {scaled} about its means in bins of I",
            "ratio": f"scatter of {scaled} over scatter of {raw} (below 1: the Theta scaling "
                     "collapses the data)"}
    out = {}
    for k, values in est.items():
        var = f"{name}_ratio" if k == "ratio" else f"{name}_scatter_{k}"
        out[var] = ((), float(values[0]), {"long_name": long[k], "units": "1"})
        out[f"{var}_se"] = ((), float(np.nanstd(values[1:], ddof=1)),
                            {"long_name": f"bootstrap-over-runs standard error of {var}",
                             "units": "1"})
    out[f"{name}_points"] = ((), int(both.sum()), {"long_name": f"points in the {name} measure",
                                                    "units": "1"})
    return xr.Dataset(out)
