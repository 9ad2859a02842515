"""Master curves with their power-law exponents and Theta exponent fitted free (Eqs. 16-18).

The calibration proper (:mod:`.master`) fixes the exponents of the sums of powers at the paper's
and fits f1, f2 at the paper's p = 1/6, so that its agreement with the paper's curves is in part
built in.  Here every exponent is free:

    mu = Theta^(-p) sum_k c_k I^(e_k)

(``p = 0`` and no Theta for f3).  For given exponents the coefficients follow from weighted
linear least squares; the exponents minimise the remaining weighted squared residual of mu
(variable projection, :func:`scipy.optimize.least_squares` within bounds, started from the fixed
fit's exponents).  Points are weighted as in the fixed fit, one over the number of points in their
bin of log I, and the errors come from a bootstrap over runs, each replicate started from the fit
to all data.  Sums of several powers trade their terms off, so a single exponent can be poorly
determined while the curve is not: compare curves, with the bootstrap's spread.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy.optimize import least_squares

from granflow.calibrate.regression import bin_balanced_weights, run_multiplicities, weighted_lstsq

#: Bounds of the free exponents of I and of Theta.
EXPONENT_BOUNDS = (0.01, 4.0)
THETA_EXPONENT_BOUNDS = (-1.0, 1.0)


def _design(I, theta, exponents, p):
    X = I[:, None] ** np.asarray(exponents)[None, :]
    return X if theta is None else X * theta[:, None] ** (-p)


def free_power_fit(I, mu, theta, exponents, p: float = 0.0, weights=None,
                   fit_p: bool = True) -> dict:
    """Fit ``mu = Theta^(-p) sum_k c_k I^(e_k)`` with the ``e_k`` (and ``p``) free.

    Parameters
    ----------
    I, mu : array_like, shape (n,)
        Inertial number and data; a NaN leaves a point out.
    theta : array_like, shape (n,), or None
        Theta of each point; ``None`` fits ``mu = sum_k c_k I^(e_k)`` (no p).
    exponents, p : sequence of float, float
        Starting exponents (their number fixes the number of terms) and starting p.
    weights : array_like, shape (n,), optional
        Non-negative point weights (1 by default).
    fit_p : bool
        Fit p too (with ``theta``); otherwise p stays at ``p``.

    Returns
    -------
    dict
        ``coefficients``, ``exponents`` (sorted increasing), ``p`` (NaN without Theta),
        ``rms_residual`` (weighted rms of mu - model) and ``success`` of the optimiser.
    """
    I, mu = np.asarray(I, dtype=float), np.asarray(mu, dtype=float)
    th = None if theta is None else np.asarray(theta, dtype=float)
    w = np.ones_like(mu) if weights is None else np.asarray(weights, dtype=float)
    use = np.isfinite(I) & (I > 0) & np.isfinite(mu) & (w > 0)
    if th is not None:
        use &= np.isfinite(th) & (th > 0)
    I, mu, w = I[use], mu[use], w[use]
    th = None if th is None else th[use]
    sw = np.sqrt(w)
    m = len(exponents)
    fit_p = fit_p and th is not None

    def split(x):
        return x[:m], (x[m] if fit_p else p)

    def coefficients(x):
        e, q = split(x)
        return weighted_lstsq(_design(I, th, e, q), mu, w)[0]

    def residual(x):
        e, q = split(x)
        return sw * (mu - _design(I, th, e, q) @ np.nan_to_num(coefficients(x)))

    lo, hi = [EXPONENT_BOUNDS[0]] * m, [EXPONENT_BOUNDS[1]] * m
    x0 = list(exponents)
    if fit_p:
        lo, hi, x0 = lo + [THETA_EXPONENT_BOUNDS[0]], hi + [THETA_EXPONENT_BOUNDS[1]], x0 + [p]
    x0 = np.clip(np.asarray(x0, dtype=float), lo, hi)
    res = least_squares(residual, x0, bounds=(lo, hi), ftol=1e-12, xtol=1e-12, gtol=1e-12)
    e, q = split(res.x)
    c = coefficients(res.x)
    order = np.argsort(e)
    return {"coefficients": c[order], "exponents": np.asarray(e)[order],
            "p": float(q) if th is not None else np.nan,
            "rms_residual": float(np.sqrt(np.sum(res.fun**2) / np.sum(w))),
            "success": bool(res.success)}


def _weights(I, mu, edges, multiplicity) -> np.ndarray:
    """Bin-balanced weights over the bins ``edges`` of I, zero outside them and for NaN data."""
    bins = np.digitize(I, edges) - 1
    bins = np.where((bins >= 0) & (bins < len(edges) - 1), bins, -1)
    valid = (bins >= 0) & np.isfinite(mu)
    return bin_balanced_weights(bins, np.where(valid, multiplicity, 0.0))


def weighted_rms(pts: xr.Dataset, y: str, f, edges, p: float | None = None) -> float:
    """Bin-weighted rms residual of ``pts[y]`` about ``Theta^(-p) f(I)`` (no Theta without
    ``p``), with the weights of :func:`free_fit`: what it minimises, for any curve ``f``."""
    I, mu = pts["I"].values, pts[y].values
    w = _weights(I, mu, edges, np.ones_like(mu))
    model = f(I) * (pts["Theta"].values ** -p if p is not None else 1.0)
    r2 = np.where(w > 0, (mu - model) ** 2, 0.0)
    return float(np.sqrt(np.sum(w * r2) / np.sum(w)))


def free_fit(pts: xr.Dataset, y: str, exponents, edges, p: float | None = None,
             n_boot: int = 0, rng=None, name: str = "f", fit_p: bool = True) -> xr.Dataset:
    """:func:`free_power_fit` of ``pts[y]`` against ``pts["I"]`` (and ``pts["Theta"]`` when
    ``p`` is given: fitted with ``fit_p``, else held), bin-balanced over the bins ``edges`` of
    I, with a bootstrap over the runs (``pts["run"]``).

    Returns
    -------
    xarray.Dataset
        Along ``<name>_free_term``: ``<name>_free_coefficient`` and ``<name>_free_exponent`` with
        ``_se`` (bootstrap standard deviations, NaN with fewer than two runs or replicates) and
        ``_boot`` (the replicates, along ``(boot, <name>_free_term)``); ``<name>_free_p`` and
        ``_se`` when ``p`` is fitted; ``<name>_free_rms_residual``.
    """
    I, mu = pts["I"].values, pts[y].values
    theta = pts["Theta"].values if p is not None else None
    runs, run_index = np.unique(pts["run"].values.astype(str), return_inverse=True)
    w = _weights(I, mu, edges, run_multiplicities(
        run_index, n_boot, rng if rng is not None else np.random.default_rng(0)))
    fit_p = fit_p and p is not None
    best = free_power_fit(I, mu, theta, exponents, p or 0.0, w[0], fit_p)
    start = best["p"] if fit_p else (p or 0.0)
    boot = [free_power_fit(I, mu, theta, best["exponents"], start, wb, fit_p) for wb in w[1:]]

    def replicates(key):
        shape = (len(boot), np.size(best[key]))
        return np.array([b[key] for b in boot], dtype=float).reshape(shape)

    def spread(key):
        return (np.nanstd(replicates(key), axis=0, ddof=1) if len(boot) > 1 and len(runs) > 1
                else np.full(np.size(best[key]), np.nan))

    term, one = f"{name}_free_term", {"units": "1"}
    out = {
        f"{name}_free_coefficient": (term, best["coefficients"], {
            "long_name": f"coefficients c_k of {name}(I) = sum_k c_k I^e_k, exponents free",
            **one}),
        f"{name}_free_coefficient_se": (term, spread("coefficients"), {
            "long_name": f"bootstrap-over-runs standard error of the free {name} coefficients",
            **one}),
        f"{name}_free_exponent": (term, best["exponents"], {
            "long_name": f"exponents e_k of {name}, fitted free", **one}),
        f"{name}_free_exponent_se": (term, spread("exponents"), {
            "long_name": f"bootstrap-over-runs standard error of the free {name} exponents",
            **one}),
        f"{name}_free_coefficient_boot": (("boot", term), replicates("coefficients"), {
            "long_name": f"bootstrap replicates of the free {name} coefficients (runs drawn "
            "with replacement)", **one}),
        f"{name}_free_exponent_boot": (("boot", term), replicates("exponents"), {
            "long_name": f"bootstrap replicates of the free {name} exponents", **one}),
        f"{name}_free_rms_residual": ((), best["rms_residual"], {
            "long_name": f"bin-weighted rms residual of {y} about the free {name} fit", **one}),
    }
    if fit_p:
        out[f"{name}_free_p"] = ((), best["p"], {
            "long_name": f"Theta exponent of {y}, fitted together with {name}", **one})
        out[f"{name}_free_p_se"] = ((), float(spread("p")[0]), {
            "long_name": f"bootstrap-over-runs standard error of the free Theta exponent of {y}",
            **one})
    return xr.Dataset(out)
