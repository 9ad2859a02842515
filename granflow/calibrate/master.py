"""Master curves f1, f2, f3 (Eqs. 16-18, 20): binned data and fits with bootstrap over runs.

Fits.  ``f(I) = sum_k c_k I^e_k`` with the exponents fixed (the paper's for f1 and f2, 1 for f3),
so the coefficients follow from weighted linear least squares.  A point's weight is one over the
number of points in its bin of log I: every bin of log I counts the same, so the densely sampled
homogeneous runs do not outweigh the creeping tails of the inhomogeneous ones.  Noise-free data on
a curve of the fitted form are recovered exactly.

Uncertainties.  Points of one run are correlated, so the spread comes from a bootstrap over runs:
each replicate draws the runs with replacement (a run drawn twice counts twice) and refits.  The
reported error is the replicates' standard deviation; with fewer than two runs it is NaN.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from xarray.groupers import BinGrouper, UniqueGrouper

from granflow.calibrate.regression import bin_balanced_weights, run_multiplicities, weighted_lstsq


def log_bins(I, per_decade: int = 5) -> np.ndarray:
    """Edges of log-spaced bins, ``per_decade`` to a decade, on whole decades covering ``I``."""
    lo, hi = np.floor(np.log10(np.min(I))), np.ceil(np.log10(np.max(I)))
    return np.logspace(lo, hi, round((hi - lo) * per_decade) + 1)


def power_sum_fit(I, y, exponents, bin_index, run_index, n_boot: int, rng):
    """Bin-balanced least-squares coefficients of ``sum_k c_k I^e_k`` and their bootstrap replicates.

    Parameters
    ----------
    I, y : array_like, shape (n,)
        Inertial number and master-curve data; NaN in y leaves a point out.
    exponents : sequence of float
        The fixed exponents e_k.
    bin_index : array_like of int, shape (n,)
        Bin of log I of each point (``-1``: outside every bin, left out).
    run_index : array_like of int, shape (n,)
        Run of each point, 0 ... n_runs - 1.
    n_boot : int
        Bootstrap replicates over runs.
    rng : numpy.random.Generator

    Returns
    -------
    coefficients : ndarray, shape (p,)
    replicates : ndarray, shape (n_boot, p)
        NaN rows for replicates whose draw cannot determine the coefficients.
    """
    I, y = np.asarray(I, dtype=float), np.asarray(y, dtype=float)
    bin_index, run_index = np.asarray(bin_index), np.asarray(run_index)
    multiplicity = np.where((bin_index >= 0) & np.isfinite(y),
                            run_multiplicities(run_index, n_boot, rng), 0.0)
    w = bin_balanced_weights(bin_index, multiplicity)
    X = I[:, None] ** np.asarray(exponents, dtype=float)
    beta, _ = weighted_lstsq(X, y, w)
    return beta[0], beta[1:]


def fit_master_curve(pts: xr.Dataset, y: xr.DataArray, exponents, edges, n_boot: int,
                     rng, name: str) -> xr.Dataset:
    """Fit ``y(I) = sum_k c_k I^e_k`` on points ``pts`` (with ``I`` and ``run``), see module docs.

    Raises
    ------
    ValueError
        If no point has a finite ``y``.

    Returns
    -------
    xarray.Dataset
        Along ``<name>_term``: ``<name>_coefficient``, ``<name>_coefficient_se``, coordinate
        ``<name>_exponent``; ``<name>_coefficient_boot`` along ``(boot, <name>_term)``; and
        ``<name>_runs``, the number of runs that entered; ``<name>_I_min``, ``<name>_I_max``, the
        range of I of the points fitted (finite ``y``, inside the bins).
    """
    if not np.isfinite(y.values).any():
        raise ValueError(f"no usable points for the {name} fit ({pts.sizes['point']} points, "
                         "none with finite data)")
    runs, run_index = np.unique(pts["run"].values.astype(str), return_inverse=True)
    bin_index = np.digitize(pts["I"].values, edges) - 1
    bin_index = np.where((bin_index >= 0) & (bin_index < len(edges) - 1), bin_index, -1)
    coef, boot = power_sum_fit(pts["I"].values, y.values, exponents, bin_index, run_index,
                               n_boot, rng)
    se = np.nanstd(boot, axis=0, ddof=1) if len(runs) > 1 else np.full_like(coef, np.nan)
    fitted = pts["I"].values[np.isfinite(y.values) & (bin_index >= 0)]
    term, one = f"{name}_term", {"units": "1"}
    return xr.Dataset(
        {f"{name}_coefficient": (term, coef, {"long_name": f"coefficients c_k of {name}(I) = "
                                              "sum_k c_k I^e_k", **one}),
         f"{name}_coefficient_se": (term, se, {"long_name": f"bootstrap-over-runs standard error "
                                               f"of the {name} coefficients", **one}),
         f"{name}_coefficient_boot": (("boot", term), boot,
                                      {"long_name": f"bootstrap replicates of the {name} "
                                       "coefficients (runs drawn with replacement)", **one}),
         f"{name}_runs": ((), len(runs), {"long_name": f"runs in the {name} fit", **one}),
         f"{name}_I_min": ((), float(fitted.min()), {"long_name": f"smallest I of the points "
                                                     f"of the {name} fit", **one}),
         f"{name}_I_max": ((), float(fitted.max()), {"long_name": f"largest I of the points "
                                                     f"of the {name} fit", **one})},
        coords={f"{name}_exponent": (term, np.asarray(exponents, dtype=float),
                                     {"long_name": f"exponents e_k of {name}", **one})},
    )


def binned(pts: xr.Dataset, variables, by: str, edges, dim: str, prefix: str = "",
           group: str = "geometry") -> xr.Dataset:
    """Mean, standard error and count of ``variables`` in bins of ``by``, per value of the
    coordinate ``group`` (the planar geometry by default) and for all.

    Returns a Dataset with dims ``(group, dim)``; ``group`` gains the label ``"all"``.  The
    bin coordinate ``dim`` holds the geometric bin centres; ``<dim>_edges`` the edges.  Variables
    are named ``<prefix><v>``, ``<prefix><v>_se`` and ``<prefix><v>_count``.
    """
    centres = np.sqrt(edges[1:] * edges[:-1])
    sub = pts[list(variables)].assign_coords({by: pts[by]})
    grouper = BinGrouper(bins=edges, labels=centres)
    per_group = sub.groupby({group: UniqueGrouper(), by: grouper})
    overall = sub.groupby({by: grouper})
    stats = []
    for groups, label in ((per_group, None), (overall, "all")):
        mean, std, count = groups.mean(), groups.std(ddof=1), groups.count()
        part = xr.merge([mean, (std / np.sqrt(count)).rename({v: f"{v}_se" for v in variables}),
                         count.rename({v: f"{v}_count" for v in variables})])
        stats.append(part if label is None else part.expand_dims({group: [label]}))
    out = xr.concat(stats, dim=group, join="outer").rename({f"{by}_bins": dim})
    for v in variables:
        out[f"{v}_count"] = out[f"{v}_count"].fillna(0).astype(int)
        long = pts[v].attrs.get("long_name", v)
        out[v].attrs = {"long_name": f"bin mean of {long}", "units": "1"}
        out[f"{v}_se"].attrs = {"long_name": f"standard error of the bin mean of {long}", "units": "1"}
        out[f"{v}_count"].attrs = {"long_name": f"points in the bin ({v})", "units": "1"}
    out[dim].attrs = {"long_name": f"geometric bin centre of {by}", "units": "1"}
    if group == "geometry":
        out["geometry"].attrs = {"long_name": "planar geometry (Figure 2), 'all' for every one"}
    out = out.rename({v: prefix + v for v in out.data_vars})
    edge_attrs = {"long_name": f"edges of the {dim} bins", "units": "1"}
    return out.assign_coords({f"{dim}_edges": (f"{dim}_edge", edges, edge_attrs)})
