"""Global checks of a trajectory: the largest pressure and the stiffness number reached."""

from __future__ import annotations

import math

import numpy as np


def bottom_pressure(ds, slab: float = 2.0) -> float | None:
    """Mean pressure ``-tr(sigma)/3`` of the mobile particles within ``slab`` of the bottom.

    The bottom is the top of the frozen wall or base (kind 1).  Contact stress only (the
    kinetic part is small in dense flow); ``None`` if the trajectory has no stress.  Lazy
    over dask-backed frames (a trajectory about to be written).
    """
    if "stress_xx" not in ds:
        return None
    kind, z = ds["kind"], ds["z"]
    z_base = float(z.where(kind == 1).max())
    volume = 4.0 / 3.0 * np.pi * ds["radius"] ** 3
    trace = (ds["stress_xx"] + ds["stress_yy"] + ds["stress_zz"]) / 3.0
    sel = (kind == 0) & (z > z_base) & (z < z_base + slab)
    area = float(ds.attrs["Lx"]) * float(ds.attrs["Ly"])
    per_frame = -(trace * volume).where(sel, 0.0).sum("particle") / (area * slab)
    return float(per_frame.mean())


def stiffness_number_reached(ds, scene) -> float:
    """``k_n / (P_max d)`` with ``P_max`` the largest of the bottom-slab pressure and the
    measured top-wall pressure (the scene's estimate when neither was extracted); ``inf`` where
    no particle is pressed (a packing still falling, as in a run cut short in its first
    steps)."""
    bottom = bottom_pressure(ds)
    candidates = [] if bottom is None else [bottom]
    if "wall_pressure" in ds:
        candidates.append(float(ds["wall_pressure"].mean()))
    p_max = max(candidates) if candidates else scene.p_max_estimate()
    if not p_max > 0.0:
        return math.inf
    return float(scene.resolved_material.k_n / (p_max * scene.material.d_mean))


def wall_pressure_summary(ds) -> dict:
    """Mean top-wall pressure of a planar trajectory, its standard error over the frames
    (:func:`granflow.stats.standard_error`) and whether the frames resolve its correlation time
    (``wall_pressure_se_resolved``, 1 or 0: netCDF attributes hold no booleans); empty for scenes
    without a top wall.  Where the frame-interval averages are anticorrelated (lag 1 near -0.5),
    the error is that of independent frames, an upper bound."""
    if "wall_pressure" not in ds:
        return {}
    from granflow.stats import standard_error

    p = np.asarray(ds["wall_pressure"].values, dtype=float)
    se, resolved = standard_error(p)
    return {"wall_pressure_mean": float(p.mean()), "wall_pressure_se": float(se),
            "wall_pressure_se_resolved": int(resolved)}


def lowest_mobile_height(ds, layer: float = 1.0) -> dict:
    """Mean height of the lowest mobile particles of a chute trajectory: those whose centre lies
    less than ``layer`` d above the highest frozen base particle, over all frames.  The solver
    puts its no-slip bottom 2 d above it (Section 3.2); empty for scenes without a frozen base."""
    kind = ds["kind"].values
    if not (kind == 1).any() or (kind == 2).any():
        return {}
    z = np.asarray(ds["z"].values, dtype=float)
    z_base = z[:, kind == 1].max()
    mobile = z[:, kind == 0]
    lowest = mobile[mobile < z_base + layer]
    return {"z_lowest_mobile": float(lowest.mean()), "z_base_top": float(z_base)}
