"""The data cuts applied before calibrating, and the checks that guard the calibration.

A point of a planar run enters the calibration when (i) it passes the cuts of Section 2.2.1 (total
local shear at least 1, at least 3 d from both walls, reached by particles), which the
coarse-graining computes as ``valid`` (:func:`granflow.coarse.time_average`), (ii) the fields
the calibration reads are finite with ``I > 0`` and ``Theta > 0``, and (iii) its mean shear rate
is resolved: ``|L_xz| >= shear_resolution * SE(L_xz)``.  Cut (iii) is granflow's, not the
paper's: where the mean shear vanishes (the plug of a chute, a creeping zone) ``gdot`` and so
``I`` measure the noise of the averaged velocity's gradient, and a long window lets such points
pass the total-shear cut (i) although their shear rate is indistinguishable from zero.  A
non-positive pressure at a point that passes (i) is an error, not a cut: it means broken stress
data.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granflow.calibrate.pool import REQUIRED

#: Fewest standard errors by which a point's mean shear rate ``L_xz`` must differ from zero.
SHEAR_RESOLUTION = 2.0


def apply_cuts(pooled: xr.Dataset, shear_resolution: float = SHEAR_RESOLUTION) -> xr.Dataset:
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
    resolved = abs(pooled["L_xz"]) >= shear_resolution * pooled["L_xz_se"]
    keep = valid & finite & (pooled["I"] > 0) & (pooled["Theta"] > 0) & resolved
    if not keep.any():
        per_run = valid.groupby("run").sum()
        raise ValueError("no point of any run passes the cuts; points with `valid` per run: "
                         f"{dict(zip(per_run['run'].values.tolist(), per_run.values.tolist()))}")
    return pooled.isel(point=np.flatnonzero(keep.values))
