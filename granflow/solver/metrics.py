"""DEM-vs-solver error metrics on the solver grid (plain arrays, shape (ny, nz))."""

from __future__ import annotations

import numpy as np

from granflow.solver.settings import SolverSettings


def streamfunction(rho, vz, hy: float, y_first: float | None = None, vy=None,
                   slope=None) -> np.ndarray:
    """Streamfunction of the transverse mass flux, ``d psi/dy = rho v_z``, ``psi = 0`` on the mirror
    plane y = 0, for fields at ``y_j = y_first + j hy`` (default ``hy / 2``: cell centres,
    midpoint integration from y = 0; ``y_first = 0``: grid points from the mirror plane on,
    the trapezoidal rule; between y = 0 and the first point the flux counts as constant).

    Under a free surface the cells of a row lie on a line of constant ``zeta`` whose height rises
    with ``slope = dz/dy|_zeta`` (ny, nz); along it ``d psi = rho (v_z - slope v_y) dy``, the mass
    flux through the line (the mapped coordinate flux of :mod:`.surface`), so with ``vy`` and
    ``slope`` given ``psi`` is the streamfunction at the cells' mapped heights."""
    flux = vz if slope is None else vz - slope * vy
    q = rho * flux * hy
    psi = np.cumsum(q, axis=0) - 0.5 * q
    if y_first is not None:
        psi = psi + (y_first / hy - 0.5) * q[:1]
    return psi


def vortex_centre(psi, y, z) -> tuple[float, float]:
    """``(y, z)`` of the extremum of ``|psi|`` (the centre of the dominant vortex); ``z`` the
    cells' heights (nz,), or (ny, nz) where they follow a free surface."""
    j, k = np.unravel_index(int(np.argmax(np.abs(psi))), psi.shape)
    return float(y[j]), float(np.asarray(z)[(j, k) if np.ndim(z) == 2 else k])


def vortex_measure(rho, vz, y, z) -> dict:
    """The extremum of the streamfunction of the transverse mass flux and where it is.

    Parameters
    ----------
    rho, vz : array_like, shape (ny, nz)
        Density and vertical velocity at evenly spaced ``y >= 0`` (from the mirror plane or the
        first cell centre) and heights ``z``.

    Returns
    -------
    dict
        ``psi_extremum`` (the value of largest magnitude, signed: positive for a vortex that
        rises at larger y), its centre ``y``, ``z``, and ``psi_abs_max`` (its magnitude).
    """
    y = np.asarray(y, dtype=float)
    psi = streamfunction(np.asarray(rho, dtype=float), np.asarray(vz, dtype=float),
                         float(y[1] - y[0]), float(y[0]))
    j, k = np.unravel_index(int(np.nanargmax(np.abs(psi))), psi.shape)
    return {"psi_extremum": float(psi[j, k]), "psi_abs_max": float(abs(psi[j, k])),
            "y": float(y[j]), "z": float(np.asarray(z)[k])}


def error_metrics(sol: dict, dem: dict, y, z, hy: float,
                  flow_fraction: float = SolverSettings.flow_fraction, interior=None) -> dict:
    """Errors of a solution against DEM fields sampled on the same cells.

    Parameters
    ----------
    sol, dem : dict
        ``v_x, v_y, v_z, P`` (and ``rho`` in ``dem``) arrays of shape (ny, nz).
    y, z : ndarray
        Cell-centre coordinates: ``y`` (ny,), ``z`` (nz,) or, under a free surface, (ny, nz)
        (the streamfunction of the vortex centres then integrates along the cell rows, their
        slope from ``z`` by second-order differences).
    flow_fraction : float
        The flowing zone is where DEM ``v_x > flow_fraction max(v_x)``.
    interior : ndarray of bool, shape (ny, nz), optional
        Cells beyond the wall cut (3 d from the base, Section 2.2.1), where the DEM stress is free
        of the imprint of the frozen base's particles; adds the pressure errors over these cells
        (still relative to the bottom pressure of the first cell row, the paper's reference).

    Returns
    -------
    dict
        ``vx_rel_l2_flowing`` (relative L2 error of v_x in the flowing zone),
        ``transverse_rel_l2`` (relative L2 error of (v_y, v_z)), ``pressure_max_rel_bottom`` and
        ``pressure_rms_rel_bottom`` (pressure error over the mean DEM bottom pressure; with
        ``interior`` also ``pressure_max_rel_bottom_interior`` and ``_rms_``),
        ``vortex_centre_distance`` (d) with both centres.
    """
    zone = dem["v_x"] > flow_fraction * np.max(dem["v_x"])
    dvx = (sol["v_x"] - dem["v_x"])[zone]
    dt2 = (sol["v_y"] - dem["v_y"]) ** 2 + (sol["v_z"] - dem["v_z"]) ** 2
    t2 = dem["v_y"] ** 2 + dem["v_z"] ** 2
    p_bottom = float(np.mean(dem["P"][:, 0]))
    dp = sol["P"] - dem["P"]
    slope = np.gradient(z, hy, axis=0, edge_order=2) if np.ndim(z) == 2 else None
    cs, cd = (vortex_centre(streamfunction(dem["rho"], f["v_z"], hy, vy=f["v_y"], slope=slope),
                            y, z) for f in (sol, dem))
    interior_errors = {} if interior is None or not np.any(interior) else {
        "pressure_max_rel_bottom_interior": float(np.max(np.abs(dp[interior])) / p_bottom),
        "pressure_rms_rel_bottom_interior": float(np.sqrt(np.mean(dp[interior] ** 2)) / p_bottom),
    }
    return interior_errors | {
        "vx_rel_l2_flowing": float(np.sqrt(np.sum(dvx**2) / np.sum(dem["v_x"][zone] ** 2))),
        "flowing_fraction": float(np.mean(zone)),
        "transverse_rel_l2": float(np.sqrt(np.sum(dt2) / np.sum(t2))),
        "pressure_max_rel_bottom": float(np.max(np.abs(dp)) / p_bottom),
        "pressure_rms_rel_bottom": float(np.sqrt(np.mean(dp**2)) / p_bottom),
        "bottom_pressure_dem": p_bottom,
        "vortex_centre_solver": cs,
        "vortex_centre_dem": cd,
        "vortex_centre_distance": float(np.hypot(cs[0] - cd[0], cs[1] - cd[1])),
    }


#: The DEM is noise-dominated where its standard error exceeds this fraction of its magnitude.
NOISE_RATIO = 0.3


def _region_stats(diff, ref, z) -> dict:
    """Point count, mean and rms of ``z``, fraction with ``|z| <= 2`` and relative L2 error."""
    n = int(z.size)
    if n == 0:
        return {"points": 0, "mean_z": np.nan, "rms_z": np.nan, "within_2se": np.nan,
                "rel_l2": np.nan}
    norm = np.sum(ref**2)
    return {"points": n, "mean_z": float(np.mean(z)), "rms_z": float(np.sqrt(np.mean(z**2))),
            "within_2se": float(np.mean(np.abs(z) <= 2.0)),
            "rel_l2": float(np.sqrt(np.sum(diff**2) / norm)) if norm > 0 else np.nan}


def uncertainty_comparison(sol, dem, se, noise_ratio: float = NOISE_RATIO) -> dict:
    """Solver minus DEM in units of the DEM's standard error, where the DEM resolves the field
    and where it is noise-dominated.

    Parameters
    ----------
    sol, dem, se : array_like
        Solver values, DEM values and the DEM's standard errors on the same points (any shape).
        Points where any of them is not finite, or ``se <= 0``, are left out (``excluded``).
    noise_ratio : float
        A point is noise-dominated where ``se > noise_ratio |dem|``.

    Returns
    -------
    dict
        ``resolved`` and ``noise_dominated``, each with ``points``, ``mean_z`` and ``rms_z`` of
        ``z = (sol - dem) / se``, ``within_2se`` (fraction of points with ``|z| <= 2``) and
        ``rel_l2`` (``||sol - dem|| / ||dem||`` over the region); ``excluded`` and
        ``noise_ratio``.
    """
    sol, dem, se = (np.asarray(a, dtype=float).ravel() for a in (sol, dem, se))
    usable = np.isfinite(sol) & np.isfinite(dem) & np.isfinite(se) & (se > 0)
    noisy = se > noise_ratio * np.abs(dem)
    diff = sol - dem
    out = {"excluded": int(np.sum(~usable)), "noise_ratio": float(noise_ratio)}
    for name, region in (("resolved", usable & ~noisy), ("noise_dominated", usable & noisy)):
        out[name] = _region_stats(diff[region], dem[region], diff[region] / se[region])
    return out


def gaussian_smooth(values, spacing, width: float = 1.0, truncate: float = 4.0) -> np.ndarray:
    """``values`` on a regular grid smoothed with a Gaussian of standard deviation ``width``
    along every axis, normalised over the points that exist.

    The sampled kernel is cut at ``truncate`` widths.  Near the grid's edges and next to
    non-finite values it is truncated and renormalised (the weights of the points present sum
    to one), so a constant is left unchanged everywhere and a polynomial of degree one wherever
    the whole kernel lies inside the grid; non-finite points stay NaN.

    Parameters
    ----------
    values : array_like
        Field on the grid (any number of axes).
    spacing : sequence of float
        Grid spacing along each axis, in the units of ``width``.
    width, truncate : float
        Standard deviation of the kernel and where it is cut (in standard deviations).
    """
    from scipy.ndimage import gaussian_filter

    v = np.asarray(values, dtype=float)
    present = np.isfinite(v)
    sigma = tuple(width / h for h in spacing)
    kw = {"mode": "constant", "cval": 0.0, "truncate": truncate}
    total = gaussian_filter(np.where(present, v, 0.0), sigma, **kw)
    weight = gaussian_filter(present.astype(float), sigma, **kw)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(present, total / weight, np.nan)
