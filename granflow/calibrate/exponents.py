"""Theta exponents p1, p2 of Eqs. 16-17: the paper's panel method and a global fit.

Panel method (Section 2.3.3, Figure 5C): in each panel ``0.9 I* < I < 1.1 I*`` the data follow
``log mu = log f(I*) - p log Theta``; one slope is shared by all panels, each has its intercept.
Global fit (ours): all points at once, ``log mu = g(log I) - p log Theta`` with g a polynomial of
low degree standing in for ``log f``; it uses every point rather than the panels' few, at the price
of a model for f.  Both report ordinary least-squares standard errors, which assume independent
points: neighbouring points of one profile are correlated, so these errors are lower bounds (the
paper says as much of its own +- 0.014).  With ``n_boot > 0`` both also report ``<name>_boot_se``,
the spread over a bootstrap over runs, which carries the correlation within a run.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granflow.calibrate.regression import panel_regression, run_multiplicities, weighted_lstsq

#: Panel centres I* of Figure 5C.
PANEL_I_STAR = (3e-4, 6e-4, 1.2e-3, 2.4e-3, 4.8e-3)


def panel_index(I: xr.DataArray, I_star=PANEL_I_STAR, width: float = 0.1) -> xr.DataArray:
    """Panel of each point, ``-1`` outside every panel ``(1 - width) I* < I < (1 + width) I*``."""
    centre = xr.DataArray(np.asarray(I_star, dtype=float), dims="I_star")
    inside = (I > (1.0 - width) * centre) & (I < (1.0 + width) * centre)
    if (inside.sum("I_star") > 1).any():
        raise ValueError(f"panels of half-width {width} around I* = {I_star} overlap")
    return inside.argmax("I_star").where(inside.any("I_star"), -1)


def _log_positive(mu: xr.DataArray) -> xr.DataArray:
    return np.log(mu.where(mu > 0))


def _bootstrap(pts: xr.Dataset, n_boot: int, rng) -> np.ndarray:
    run_index = np.unique(pts["run"].values.astype(str), return_inverse=True)[1]
    return run_multiplicities(run_index, n_boot, rng)[1:]


def _boot_vars(name: str, mu: str, estimates) -> dict:
    one = {"units": "1"}
    finite = np.asarray(estimates)[np.isfinite(estimates)]
    return {
        f"{name}_boot_se": ((), finite.std(ddof=1) if finite.size > 1 else np.nan,
                            {"long_name": f"bootstrap-over-runs standard error of the {mu} "
                             "exponent", **one}),
        f"{name}_boot_n": ((), int(np.isfinite(estimates).sum()),
                           {"long_name": "bootstrap replicates that determined the exponent",
                            **one}),
    }


def panel_exponent(pts: xr.Dataset, mu: str, I_star=PANEL_I_STAR, width: float = 0.1,
                   name: str = "p", n_boot: int = 0, rng=None, require_all: bool = True
                   ) -> xr.Dataset:
    """Panel estimate of the exponent p of ``mu = f(I) Theta^(-p)``.

    With ``require_all`` every panel must hold three usable points.  Without, only the panels
    that do enter the regression (a campaign fills the panels "as far as the run lengths
    allow"), ``<name>_count`` says which, and with none the exponent is NaN.

    Parameters
    ----------
    pts : xarray.Dataset
        Points along ``point`` with ``I``, ``Theta`` and the coefficient named ``mu``.
    mu : str
        ``"mu1"`` or ``"mu2"``.  Points with ``mu <= 0`` have no logarithm and are left out.
    I_star, width : sequence of float, float
        Panel centres and relative half-width (0.1 in the paper).
    name : str
        Name of the estimate and prefix of the other variables.
    n_boot, rng : int, numpy.random.Generator
        Bootstrap replicates over runs (``pts`` then needs ``run``); replicates that leave a
        filled panel with fewer than three points are dropped.
    require_all : bool
        Refuse data that leave any panel with fewer than three points.

    Returns
    -------
    xarray.Dataset
        ``<name>``, ``<name>_se``, ``<name>_dof`` and, along ``I_star``, ``<name>_intercept``
        (``log f(I*)``, NaN for an unfilled panel), ``<name>_intercept_se`` and
        ``<name>_count``.

    Raises
    ------
    ValueError
        With ``require_all``, if a panel holds fewer than three usable points (naming its I*).
    """
    n_star = len(I_star)
    panel = panel_index(pts["I"], I_star, width).values
    x, y = np.log(pts["Theta"]).values, _log_positive(pts[mu]).values
    usable = np.isfinite(x) & np.isfinite(y) & (panel >= 0)
    count = np.bincount(panel[usable], minlength=n_star)
    filled = np.flatnonzero(count >= 3)
    if require_all and filled.size < n_star:
        k = int(np.flatnonzero(count < 3)[0])
        raise ValueError(f"{mu} panel I* = {I_star[k]:g} has {count[k]} points, fewer than the "
                         "3 a panel regression needs")
    nan = np.full(n_star, np.nan)
    slope = slope_se = dof = np.nan
    intercept, intercept_se = nan.copy(), nan.copy()
    boot = {}
    if filled.size:
        remap = np.full(n_star, -1)
        remap[filled] = np.arange(filled.size)
        sub = np.where(panel >= 0, remap[np.maximum(panel, 0)], -1)
        res = panel_regression(x, y, sub, filled.size,
                               names=[f"{mu} panel I* = {I_star[k]:g}" for k in filled])
        slope, slope_se, dof = res["slope"], res["slope_se"], res["dof"]
        intercept[filled], intercept_se[filled] = res["intercept"], res["intercept_se"]
        if n_boot:
            boot = _boot_vars(name, mu, -panel_regression(
                x, y, sub, filled.size, weights=_bootstrap(pts, n_boot, rng), strict=False)["slope"])
    elif n_boot:
        boot = _boot_vars(name, mu, np.full(n_boot, np.nan))  # no filled panel: no estimate
    one = {"units": "1"}
    return xr.Dataset(
        {name: ((), -slope, {"long_name": f"Theta exponent of {mu}, panel method", **one}),
         f"{name}_se": ((), slope_se,
                        {"long_name": f"standard error of the {mu} exponent (panels)", **one}),
         f"{name}_dof": ((), dof, {"long_name": "residual degrees of freedom", **one}),
         f"{name}_intercept": ("I_star", intercept,
                               {"long_name": f"panel intercept log(f(I*)) of log {mu}", **one}),
         f"{name}_intercept_se": ("I_star", intercept_se,
                                  {"long_name": "standard error of the panel intercept", **one}),
         f"{name}_count": ("I_star", count.astype(int),
                           {"long_name": f"usable points in the panel ({mu}); a panel enters "
                            "the regression with 3 or more", **one}), **boot},
        coords={"I_star": ("I_star", np.asarray(I_star, dtype=float),
                           {"long_name": "panel centre inertial number", **one})},
    )


def global_exponent(pts: xr.Dataset, mu: str, degree: int = 3, name: str = "p",
                    n_boot: int = 0, rng=None) -> xr.Dataset:
    """Global estimate of p: ``log mu = sum_m c_m u^m - p log Theta`` over every point.

    ``u`` is ``log I`` centred and scaled to unit standard deviation; ``degree`` is the degree of the
    polynomial standing in for ``log f(I)``.  Returns ``<name>``, ``<name>_se`` and
    ``<name>_n_points``, and with ``n_boot`` replicates over runs ``<name>_boot_se``.
    """
    lnI = np.log(pts["I"].values)
    u = (lnI - lnI.mean()) / lnI.std()
    X = np.column_stack([u**m for m in range(degree + 1)] + [np.log(pts["Theta"].values)])
    y = _log_positive(pts[mu]).values
    beta, cov = weighted_lstsq(X, y, np.ones_like(y))
    one = {"units": "1"}
    boot = {} if not n_boot else _boot_vars(
        name, mu, -weighted_lstsq(X, y, _bootstrap(pts, n_boot, rng))[0][:, -1])
    return xr.Dataset({
        name: ((), -beta[-1], {"long_name": f"Theta exponent of {mu}, global fit", **one}),
        f"{name}_se": ((), np.sqrt(cov[-1, -1]),
                       {"long_name": f"standard error of the {mu} exponent (global fit)", **one}),
        f"{name}_n_points": ((), int(np.isfinite(y).sum()),
                             {"long_name": f"points in the global fit ({mu})", **one}),
        **boot,
    })
