"""The last step of a time average (means, derived fields, standard errors) and the data cuts of
Section 2.2.1.

Plain arrays (numpy, or xarray objects through their operators); the dask stages that produce
the block sums are :mod:`granflow.coarse.graph`.  Memory stays bounded because the standard
errors (:mod:`granflow.stats`) start from block means (see :func:`block_length`), computed in the
same pass as the mean.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granflow.coarse.derived import flow_state_fields
from granflow.stats import standard_error

#: The wall cut of Section 2.2.1: points closer than this (in d) to a wall surface are cut.
WALL_DISTANCE = 3.0
#: The shear cut of Section 2.2.1: points whose total local shear ``gdot * averaging_time`` is
#: below this are cut.
MIN_SHEAR = 1.0


def block_length(n_frames: int, n_blocks: int) -> int:
    """Frames per first-level block so that at least ``n_blocks`` blocks fit (1 if too few)."""
    if n_frames < 1 or n_blocks < 1:
        raise ValueError(f"need frames and blocks, got n_frames={n_frames}, n_blocks={n_blocks}")
    return max(n_frames // n_blocks, 1)


def means_and_errors(samples: xr.Dataset, rho_s: float) -> tuple[xr.Dataset, dict]:
    """Time means and standard errors of the fields and of the fields derived from them.

    Parameters
    ----------
    samples : Dataset
        Each field along ``sample``: its time mean first, then its block means.
    rho_s : float
        Solid density of the derived fields (:func:`granflow.coarse.derived.flow_state_fields`).

    Returns
    -------
    means : Dataset
        The fields and the derived fields of the means.
    errors : dict
        ``<name>_se`` and ``<name>_se_resolved`` of each (:func:`granflow.stats.standard_error`
        of the block values; the derived fields' blocks are the fields derived block by block).
    """
    fields = samples.assign(flow_state_fields(samples, rho_s))
    blocks = fields.isel(sample=slice(1, None))
    errors = {}
    for n, v in blocks.data_vars.items():
        dims = [d for d in v.dims if d != "sample"]
        error, resolved = standard_error(v.values, axis=v.get_axis_num("sample"))
        errors[f"{n}_se"], errors[f"{n}_se_resolved"] = (dims, error), (dims, resolved)
    return fields.isel(sample=0, drop=True), errors


def wall_surface(side: str, z, r):
    """A wall's surface in each frame (``z``: its particles' heights, particles on the last
    axis): highest ``z + r`` of the bottom wall, lowest ``z - r`` of the top."""
    return (z + r).max(axis=-1) if side == "bottom" else (z - r).min(axis=-1)


def shear_mask(gdot, averaging_time: float, min_shear: float = MIN_SHEAR):
    """True where the total local shear ``gdot * averaging_time`` is below ``min_shear`` (or
    unknown): the first cut of Section 2.2.1."""
    return ~(gdot * averaging_time >= min_shear)


def wall_mask(z, bottom, top, distance: float = WALL_DISTANCE):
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
