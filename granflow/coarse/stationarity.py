"""Was the flow steady over the averaging window?  The two halves of the window compared.

The steady-state detector of the DEM run (:mod:`granflow.dem.steady`) judges global quantities
before sampling starts; a slow creeping zone or a slowly accelerating plug can still drift
during the window.  :func:`window_drift` time-averages the first and the second half of the
frames separately and compares them field by field where both halves pass the cuts:

* ``z = (f_2 - f_1) / sqrt(se_1^2 + se_2^2)``: its rms is about 1 and few points lie beyond 3 when
  the difference is noise (standard errors of each half, :mod:`granflow.stats`);
  ``unresolved`` counts the points where either half does not resolve its error's correlation
  time (a drift within the halves, or halves too short), whose ``z`` is unreliable (they stay
  in: leaving them out would let a drifting window pass on its resolved points alone);
* ``relative_change``: the largest ``|f_2 - f_1|`` over the largest ``|f|``, the size of a drift
  that is resolved but small.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granflow.coarse.api import coarse_grain, time_average
from granflow.coarse.averaging import resolved_error
from granflow.coarse.files import open_trajectory

#: Fields compared by default (the fields the calibration and the solver comparison rest on).
DRIFT_FIELDS = ("v_x", "P")


def compare_halves(first: xr.Dataset, second: xr.Dataset, names=DRIFT_FIELDS) -> dict:
    """The drift measures of ``names`` between two time averages (module docstring)."""
    keep = first["valid"] & second["valid"]
    out = {}
    for name in names:
        resolved = resolved_error(first, name) & resolved_error(second, name)
        diff = (second[name] - first[name]).where(keep)
        z = (diff / np.sqrt(first[f"{name}_se"] ** 2 + second[f"{name}_se"] ** 2)).values
        z = z[np.isfinite(z)]
        scale = float(np.abs(first[name].where(keep)).max())
        out[name] = {
            "points": int(z.size),
            "unresolved": int((keep & ~resolved).sum()),
            "rms_z": float(np.sqrt(np.mean(z**2))) if z.size else np.nan,
            "fraction_beyond_3se": float(np.mean(np.abs(z) > 3)) if z.size else np.nan,
            "relative_change": float(np.abs(diff).max()) / scale if z.size and scale > 0
            else np.nan,
        }
    return out


def window_drift(trajectory_path, names=DRIFT_FIELDS, mirror: bool = False,
                 n_blocks: int = 32) -> dict:
    """Compare the time averages of the first and second half of a stored trajectory's frames.

    Parameters
    ----------
    trajectory_path : path
        A trajectory netCDF holding the columns ``names`` need (``v_x`` needs velocities, ``P``
        the stress).
    names : sequence of str
        Fields to compare.
    mirror, n_blocks
        As :func:`granflow.coarse.time_average` (blocks per half: with 16, a fifth of the
        points whose frames are independent would count as unresolved).

    Returns
    -------
    dict
        ``{name: {points, unresolved, rms_z, fraction_beyond_3se, relative_change}}`` plus
        ``frames`` (per half).
    """
    fields = "sigma" if any(n not in ("phi", "v_x", "v_y", "v_z") for n in names) else "phi,v"
    with open_trajectory(trajectory_path, fields=fields) as traj:
        half = traj.sizes["frame"] // 2
        first, second = (time_average(coarse_grain(traj.isel(frame=s), fields=fields),
                                      n_blocks=n_blocks, mirror=mirror).load()
                         for s in (slice(0, half), slice(half, 2 * half)))
    return {"frames": half, **compare_halves(first, second, names)}
