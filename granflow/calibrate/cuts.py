"""The data cuts of Section 2.2.1 and the checks that guard the calibration.

A point of a planar run enters the calibration when (i) its total local shear, shear rate times
averaging time, is at least 1, (ii) it lies at least 3 d from both walls, and (iii) the fields the
calibration reads are finite with ``I > 0`` and ``Theta > 0``.  (i) and (ii) are the masks
``mask_shear`` and ``mask_wall`` of a field Dataset, combined into ``valid``; (iii) is applied by
:func:`apply_cuts`.  A non-positive pressure at a point that passes (i) and (ii) is an error, not a
cut: it means broken stress data.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granflow.calibrate.pool import REQUIRED


def section_masks(total_strain, wall_distance, min_strain: float = 1.0, wall_gap: float = 3.0):
    """Masks of Section 2.2.1, True where a point passes.

    Parameters
    ----------
    total_strain : array_like
        Shear rate times averaging time.
    wall_distance : array_like
        Distance to the nearer wall, in d.
    min_strain, wall_gap : float
        Thresholds (1 and 3 d in the paper).

    Returns
    -------
    mask_shear, mask_wall : ndarray of bool
    """
    return (np.asarray(total_strain) >= min_strain), (np.asarray(wall_distance) >= wall_gap)


def add_cut_masks(ds: xr.Dataset, averaging_time: float, z_bottom: float, z_top: float,
                  min_strain: float = 1.0, wall_gap: float = 3.0) -> xr.Dataset:
    """Add ``mask_shear``, ``mask_wall`` and ``valid`` to planar fields with ``gdot`` and ``z``.

    ``z_bottom`` and ``z_top`` are the wall positions the distance is measured from.
    """
    distance = np.minimum(ds["z"] - z_bottom, z_top - ds["z"])
    shear, wall = xr.apply_ufunc(section_masks, ds["gdot"] * averaging_time, distance,
                                 kwargs={"min_strain": min_strain, "wall_gap": wall_gap},
                                 output_core_dims=[[], []])
    cut = {"averaging_time": averaging_time, "min_strain": min_strain, "wall_gap": wall_gap,
           "z_bottom": z_bottom, "z_top": z_top}
    return ds.assign(
        mask_shear=shear.assign_attrs(long_name=f"total shear gdot * t_avg >= {min_strain}",
                                      units="1", **cut),
        mask_wall=wall.assign_attrs(long_name=f"at least {wall_gap} d from both walls", units="1"),
        valid=(shear & wall).assign_attrs(long_name="point passes the cuts of Section 2.2.1",
                                          units="1"),
    )


def apply_cuts(pooled: xr.Dataset) -> xr.Dataset:
    """Keep the points of a pooled Dataset that pass every cut (module docstring).

    Raises
    ------
    ValueError
        If a point with ``valid`` has ``P <= 0`` (naming its run and z), or if no point passes.
    """
    valid = pooled["valid"].astype(bool)
    bad_p = valid & ~(pooled["P"] > 0) & np.isfinite(pooled["P"])
    if bad_p.any():
        where = pooled[["run", "z"]].where(bad_p, drop=True)
        runs = sorted(set(where["run"].values.tolist()))
        raise ValueError(f"non-positive pressure P at {int(bad_p.sum())} valid points, in runs "
                         f"{runs} (first at z = {float(where['z'][0]):g}): check the stress data")
    finite = np.isfinite(pooled[list(REQUIRED)].to_array("field")).all("field")
    keep = valid & finite & (pooled["I"] > 0) & (pooled["Theta"] > 0)
    if not keep.any():
        per_run = valid.groupby("run").sum()
        raise ValueError("no point of any run passes the cuts; points with `valid` per run: "
                         f"{dict(zip(per_run['run'].values.tolist(), per_run.values.tolist()))}")
    return pooled.isel(point=np.flatnonzero(keep.values))
