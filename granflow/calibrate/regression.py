"""Regression kernels on plain arrays, vectorised over any leading (replicate or seed) axes.

Excluded points are NaN in ``x`` or ``y`` (or weight zero); every function works on arrays of shape
``(..., n)`` for n points and returns arrays with the leading shape ``(...)``.
"""

from __future__ import annotations

import numpy as np


def run_multiplicities(run_index, n_boot: int, rng) -> np.ndarray:
    """Point weights of a bootstrap over runs, shape ``(n_boot + 1, n)``.

    Row 0 is the data itself (all ones); each further row draws the runs with replacement, and a
    point's weight is how often its run was drawn.  ``run_index`` numbers the runs 0 ... R - 1.
    """
    run_index = np.asarray(run_index)
    n_runs = run_index.max() + 1
    draws = rng.multinomial(n_runs, np.full(n_runs, 1.0 / n_runs), size=n_boot)
    return np.vstack([np.ones(n_runs), draws])[:, run_index]


def bin_balanced_weights(bin_index, multiplicity) -> np.ndarray:
    """Point weights under which every bin counts the same: a point's multiplicity over the
    summed multiplicity of its bin.

    ``bin_index`` (shape (n,)) numbers the bins 0 ... B - 1; ``multiplicity`` (shape (..., n),
    e.g. from :func:`run_multiplicities`) must be zero for the points of no bin (``-1``) and for
    any other point to be left out, whose weights are then zero too.
    """
    bin_index = np.asarray(bin_index)
    onehot = (bin_index[:, None] == np.arange(bin_index.max() + 1)).astype(float)
    per_bin = multiplicity @ onehot
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.nan_to_num(multiplicity / (per_bin @ onehot.T))


def panel_regression(x, y, panel, n_panels: int, weights=None, min_points: int = 3, names=None,
                     strict: bool = True):
    """Least squares with one shared slope and one intercept per panel.

    ``y_i = a_{k(i)} + b x_i + e_i`` with independent errors of equal variance (the paper's
    "multivariate linear regression" of Figure 5C, with ``x = log Theta``, ``y = log mu2`` and
    ``b = -p2``).  The slope is the pooled within-panel estimate ``S_xy / S_xx``.

    Parameters
    ----------
    x, y : array_like, shape (..., n)
        Regressor and response; NaN excludes a point.
    panel : array_like of int, shape (n,)
        Panel of each point, ``-1`` for none.
    n_panels : int
        Number of panels K.
    weights : array_like, shape (..., n), optional
        Frequency weights (a point of weight 2 counts as two), e.g. from
        :func:`run_multiplicities`; 1 by default.
    min_points : int
        Fewest points a panel may hold (three: two for its intercept and slope, one for error).
    names : sequence of str, optional
        Panel names for error messages.
    strict : bool
        Raise on a short panel; otherwise return NaN for the affected replicates.

    Returns
    -------
    dict
        ``slope``, ``slope_se`` (shape ``(...)``), ``intercept``, ``intercept_se``, ``count``
        (shape ``(..., K)``) and ``dof`` (residual degrees of freedom ``N - K - 1``).

    Raises
    ------
    ValueError
        If a panel holds fewer than ``min_points`` points.
    """
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    panel = np.asarray(panel)
    onehot = (panel[:, None] == np.arange(n_panels)).astype(float)
    w = np.where(np.isfinite(x) & np.isfinite(y) & (panel >= 0),
                 1.0 if weights is None else np.asarray(weights, dtype=float), 0.0)
    xw, yw = np.where(w > 0, x, 0.0), np.where(w > 0, y, 0.0)
    count = w @ onehot
    short = np.nonzero((count < min_points).any(axis=tuple(range(count.ndim - 1))))[0]
    if short.size and strict:
        k = int(short[0])
        label = names[k] if names is not None else f"panel {k}"
        raise ValueError(f"{label} has {int(count[..., k].min())} points, fewer than the "
                         f"{min_points} a panel regression needs")
    with np.errstate(divide="ignore", invalid="ignore"):  # empty panels of dropped replicates
        xbar, ybar = (xw * w @ onehot) / count, (yw * w @ onehot) / count
        dx = np.where(w > 0, xw - np.nan_to_num(xbar) @ onehot.T, 0.0)
        dy = np.where(w > 0, yw - np.nan_to_num(ybar) @ onehot.T, 0.0)
        sxx = (w * dx * dx).sum(-1)
        slope = np.where((count >= min_points).all(-1), (w * dx * dy).sum(-1) / sxx, np.nan)
        dof = w.sum(-1) - n_panels - 1
        s2 = (w * (dy - slope[..., None] * dx) ** 2).sum(-1) / dof
        return {
            "slope": slope,
            "slope_se": np.sqrt(s2 / sxx),
            "intercept": ybar - slope[..., None] * xbar,
            "intercept_se": np.sqrt(s2[..., None] * (1.0 / count + xbar**2 / sxx[..., None])),
            "count": count,
            "dof": dof,
        }


def weighted_lstsq(X, y, w):
    """Weighted least squares ``min sum_i w_i (y_i - X_i . beta)^2``, batched.

    Parameters
    ----------
    X : array_like, shape (..., n, p)
        Design matrix (broadcast against the leading axes of ``y`` and ``w``).
    y, w : array_like, shape (..., n)
        Response and non-negative weights; a point with ``w = 0`` or a NaN is left out.

    Returns
    -------
    beta : ndarray, shape (..., p)
        NaN for a replicate whose weighted design has rank below p.
    cov : ndarray, shape (..., p, p)
        ``s^2 (X^T W X)^-1`` with ``s^2 = sum w r^2 / (n_used - p)``: the ordinary least-squares
        covariance when the weights are 0 or 1.
    """
    X, y, w = (np.asarray(a, dtype=float) for a in (X, y, w))
    use = (w > 0) & np.isfinite(y) & np.isfinite(X).all(-1)
    w = np.where(use, w, 0.0)
    Xz, yz = np.where(use[..., None], X, 0.0), np.where(use, y, 0.0)
    A = np.einsum("...ni,...n,...nj->...ij", Xz, w, Xz)
    b = np.einsum("...ni,...n,...n->...i", Xz, w, yz)
    p = A.shape[-1]
    full = np.linalg.matrix_rank(A) == p
    Ainv = np.linalg.pinv(A)
    beta = np.where(full[..., None], np.einsum("...ij,...j->...i", Ainv, b), np.nan)
    r = yz - np.einsum("...ni,...i->...n", Xz, np.nan_to_num(beta))
    with np.errstate(divide="ignore", invalid="ignore"):
        s2 = (w * r**2).sum(-1) / (use.sum(-1) - p)
    cov = np.where(full[..., None, None], s2[..., None, None] * Ainv, np.nan)
    return beta, cov
