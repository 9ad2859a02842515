"""Seed-to-seed scatter of two realisations of one run, in units of their standard errors.

Two runs that differ only in their seed are independent realisations of the same flow: where
each field's standard error is right, the differences over the combined error,

    z = (a - b) / sqrt(SE_a^2 + SE_b^2),

have mean 0 and root mean square 1.  An rms above 1 says the errors are too small (or the
realisations differ by more than noise: a slow mode, a different wall); below 1, too large.
Neighbouring points of a profile are correlated through the coarse-graining kernel and the
flow, so the rms of ``n`` points scatters by more than ``1/sqrt(2 n)``.
"""

from __future__ import annotations

import numpy as np
import xarray as xr


def difference_zscores(a: xr.Dataset, b: xr.Dataset, name: str,
                       where: str | None = "valid") -> xr.DataArray:
    """``(a[name] - b[name]) / sqrt(a[name_se]^2 + b[name_se]^2)`` on the coordinates both
    datasets have (an inner join: their grids may end at different heights), NaN where either
    mask ``where`` is false (``None``: no mask) or the combined error is not positive.

    Raises
    ------
    KeyError
        If a dataset lacks ``name``, ``name_se`` or the mask, naming it.
    """
    needed = [name, f"{name}_se", *([where] if where else [])]
    for label, ds in (("first", a), ("second", b)):
        for var in needed:
            if var not in ds:
                raise KeyError(f"difference_zscores: the {label} dataset has no {var!r}")
    a, b = xr.align(a[needed], b[needed], join="inner")
    se = np.sqrt(a[f"{name}_se"] ** 2 + b[f"{name}_se"] ** 2)
    keep = se > 0
    if where:
        keep = keep & a[where].astype(bool) & b[where].astype(bool)
    z = ((a[name] - b[name]) / se).where(keep)
    return z.rename(f"{name}_zscore").assign_attrs(
        long_name=f"difference of {name} between the realisations over its combined standard "
                  "error", units="1")


def seed_scatter(a: xr.Dataset, b: xr.Dataset, names, where: str | None = "valid") -> xr.Dataset:
    """Per field of ``names``: the rms of :func:`difference_zscores`, the number of points it
    covers and the fraction within 2 (0.954 for honest Gaussian errors), on a ``field``
    dimension."""
    names = list(names)
    rms, within = np.full(len(names), np.nan), np.full(len(names), np.nan)
    n = np.zeros(len(names), np.int32)
    for k, name in enumerate(names):
        z = difference_zscores(a, b, name, where).values.ravel()
        z = z[np.isfinite(z)]
        n[k] = z.size
        if z.size:
            rms[k], within[k] = np.sqrt(np.mean(z**2)), np.mean(np.abs(z) <= 2.0)
    return xr.Dataset(
        {"rms_z": ("field", rms, {"long_name": "rms of the z-scores"}),
         "n_points": ("field", n, {"long_name": "points compared"}),
         "within_2": ("field", within,
                      {"long_name": "fraction of points with |z| <= 2"})},
        coords={"field": names})
