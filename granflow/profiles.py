"""Centre-plane profiles of the chute fields: the creeping zone's decay length and the flowing
layer's thickness (Section 3.1, Fig. 1B); and how well the secondary flow is resolved.

Free functions on one angle's time-averaged chute fields (``docs/DATA_MODEL.md`` section 2, dims
``(y, z)``), reduced units (lengths in d, speeds in sqrt(G d)).

* The free surface :func:`free_surface`: at each y the highest point with ``phi > phi_surface``
  (default 0.3); :func:`free_surface_bulge` its bulge ``h(0) - h(y_side)`` with a range from the
  blocked standard error of phi.
* The flowing layer: :func:`flowing_layer_thickness` is the depth below the free surface (on
  the centre plane) at which ``v_x`` has fallen to
  ``fraction`` (default 0.1) of its largest value, linearly interpolated between grid points.
* The creeping zone below it: ``v_x`` at ``y = 0`` decays exponentially with depth,
  ``v_x = A exp(z / l)``; :func:`creep_decay_length` fits ``log v_x`` linearly in ``z`` over the
  points below the flowing layer (``v_x < fraction max v_x``) that are resolved (``v_x`` at least
  ``min_snr`` times its standard error) and not within the wall cut's 3 d of the base
  (``mask_wall``).
* The secondary flow (Fig. 1C): :func:`secondary_flow_resolution` is the largest transverse
  speed ``|(v_y, v_z)|`` inside the material and its standard error there.
* The bulk: :func:`bulk_packing` is the centre plane's mean ``phi`` from the solver's ``z_min``
  to 2 d below the free surface; :func:`creeping_pressure_noise` the rms of ``P`` about a
  straight line in ``z`` in the creeping zone, where frozen force chains dominate the noise.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

#: Correlation length along z of the fields' noise (d): points closer than this are not
#: independent samples in the fits (the fields resolve the particle scale, not the grid's).
CORRELATION_LENGTH = 1.0
#: The flowing layer ends where v_x falls to this fraction of its largest value.
LAYER_FRACTION = 0.1


def centre_profile(ds: xr.Dataset, name: str) -> xr.DataArray:
    """``name`` on the centre plane ``y = 0`` (the grid point nearest to it), along z."""
    return ds[name].sel(y=0.0, method="nearest")


def creep_decay_length(ds: xr.Dataset, fraction: float = LAYER_FRACTION, min_snr: float = 3.0,
                       phi_surface: float = 0.3) -> dict:
    """Least-squares fit of ``log v_x(y = 0, z) = a + z / l`` in the creeping zone.

    Returns
    -------
    dict
        ``length`` (l, d), ``length_se`` (the fit's standard error, inflated by the square root
        of the grid points per :data:`CORRELATION_LENGTH` for the correlation of neighbouring
        points), ``r2``, ``n_points``, ``z_range``; NaN entries when fewer than 4 points qualify.
    """
    v = centre_profile(ds, "v_x").values
    z = ds["z"].values
    se = centre_profile(ds, "v_x_se").values if "v_x_se" in ds else np.zeros_like(v)
    layer = flowing_layer_thickness(ds, fraction, phi_surface)
    below_layer = z < (layer["z_fraction"] if np.isfinite(layer["z_fraction"]) else -np.inf)
    near_wall = (centre_profile(ds, "mask_wall").values.astype(bool) if "mask_wall" in ds
                 else np.zeros(v.shape, bool))
    sel = (np.isfinite(v) & below_layer & (v < fraction * layer["v_max"]) & (v > min_snr * se)
           & (v > 0) & ~near_wall)
    out = {"n_points": int(sel.sum()), "fraction": fraction, "min_snr": min_snr}
    if sel.sum() < 4:
        return out | {"length": np.nan, "length_se": np.nan, "r2": np.nan, "z_range": [np.nan] * 2}
    (slope, intercept), cov = np.polyfit(z[sel], np.log(v[sel]), 1, cov=True)
    dz = float(np.median(np.diff(z)))
    resid = np.log(v[sel]) - (slope * z[sel] + intercept)
    return out | {
        "length": float(1.0 / slope),
        "length_se": float(np.sqrt(cov[0, 0] * max(1.0, CORRELATION_LENGTH / dz)) / slope**2),
        "r2": float(1.0 - resid.var() / np.log(v[sel]).var()),
        "z_range": [float(z[sel].min()), float(z[sel].max())],
    }


def free_surface(ds: xr.Dataset, phi_surface: float = 0.3) -> xr.DataArray:
    """The free surface ``h(y)`` of the time-averaged fields: at each ``y``, the highest grid
    point with ``phi > phi_surface`` (NaN where there is none); resolved to the grid's spacing."""
    phi = ds["phi"].transpose("y", "z").values
    inside = np.isfinite(phi) & (phi > phi_surface)
    top = phi.shape[1] - 1 - np.argmax(inside[:, ::-1], axis=1)
    h = np.where(inside.any(axis=1), ds["z"].values[top], np.nan)
    return xr.DataArray(h, coords={"y": ds["y"]}, dims="y", name="free_surface",
                        attrs={"long_name": f"highest point with phi > {phi_surface:g}",
                               "units": "1", "comment": "reduced: length in units of d"})


def free_surface_bulge(ds: xr.Dataset, y_side: float = 10.0, phi_surface: float = 0.3,
                       n_se: float = 2.0) -> tuple[float, float, float]:
    """``(bulge, low, high)``: the bulge ``h(0) - h(y_side)`` of :func:`free_surface`, and the
    smallest and largest bulge of the contours of ``phi -+ n_se phi_se`` (``phi_se`` the standard
    error of the time average from its averaging blocks); each resolved to the grid's spacing."""
    out = []
    for shift in (0.0, -n_se, n_se):
        h = free_surface(ds.assign(phi=ds["phi"] + shift * ds["phi_se"]), phi_surface)
        out.append(float(h.sel(y=0.0, method="nearest") - h.sel(y=y_side, method="nearest")))
    return out[0], min(out[1:]), max(out[1:])


def free_surface_height(ds: xr.Dataset, phi_surface: float = 0.3) -> float:
    """:func:`free_surface` on the centre plane ``y = 0`` (the grid point nearest to it)."""
    return float(free_surface(ds, phi_surface).sel(y=0.0, method="nearest"))


def flowing_layer_thickness(ds: xr.Dataset, fraction: float = LAYER_FRACTION,
                            phi_surface: float = 0.3) -> dict:
    """Depth below the free surface at which the centre-plane ``v_x`` falls to ``fraction`` of
    its largest value.

    Returns
    -------
    dict
        ``thickness`` (d), ``surface_z``, ``z_fraction`` (the height where ``v_x`` crosses the
        threshold), ``v_max`` and ``v_max_se`` (its standard error, NaN without ``v_x_se``);
        NaN thickness when the profile never falls that low.
    """
    v = centre_profile(ds, "v_x").values
    z = ds["z"].values
    surface = free_surface_height(ds, phi_surface)
    below = np.isfinite(v) & (z <= surface)
    out = {"surface_z": surface, "fraction": fraction, "thickness": np.nan, "z_fraction": np.nan}
    if not below.any():
        return out | {"v_max": np.nan, "v_max_se": np.nan}
    v_max = float(np.max(v[below]))
    k_max = int(np.flatnonzero(below)[np.argmax(v[below])])
    out["v_max_se"] = (float(centre_profile(ds, "v_x_se")[k_max]) if "v_x_se" in ds
                       else np.nan)
    threshold = fraction * v_max
    for k in range(k_max, 0, -1):  # walk down from the fastest point to the first crossing
        if below[k - 1] and v[k - 1] <= threshold < v[k]:
            z_f = z[k - 1] + (threshold - v[k - 1]) / (v[k] - v[k - 1]) * (z[k] - z[k - 1])
            return out | {"v_max": v_max, "z_fraction": float(z_f),
                          "thickness": float(surface - z_f)}
    return out | {"v_max": v_max}


def secondary_flow_resolution(ds: xr.Dataset, phi_dense: float = 0.3,
                              half_width: float = 10.0) -> dict:
    """The largest transverse speed ``u = |(v_y, v_z)|`` over the cross-section and its standard
    error, ``se_u = sqrt((v_y se_y)^2 + (v_z se_z)^2) / u`` (first-order propagation).

    Points count where the material is (``phi > phi_dense``), beyond the wall cut
    (``mask_wall``), inside the chute walls (``|y| <= half_width``) and with finite errors (a
    point that some averaging block left empty has none).

    Returns
    -------
    dict
        ``speed``, ``speed_se``, ``snr`` (their ratio), the point ``y``, ``z``; the median
        ``snr`` over the points and their number ``n_points``.  NaN values when no point counts
        (or the fields carry no transverse velocity with standard errors).
    """
    nothing = {k: np.nan for k in ("speed", "speed_se", "snr", "y", "z", "median_snr")}
    if not {"v_y", "v_z", "v_y_se", "v_z_se", "phi", "mask_wall"} <= set(ds.variables):
        return nothing | {"n_points": 0}
    u = np.hypot(ds["v_y"], ds["v_z"])
    with np.errstate(invalid="ignore", divide="ignore"):
        se = np.sqrt((ds["v_y"] * ds["v_y_se"]) ** 2 + (ds["v_z"] * ds["v_z_se"]) ** 2) / u
    keep = ((ds["phi"] > phi_dense) & ~ds["mask_wall"].astype(bool) & np.isfinite(se)
            & (np.abs(ds["y"]) <= half_width) & (u > 0))
    n = int(keep.sum())
    if n == 0:
        return nothing | {"n_points": 0}
    at = u.where(keep).argmax(...)
    speed, speed_se = float(u.isel(at)), float(se.isel(at))
    return {"speed": speed, "speed_se": speed_se, "snr": speed / speed_se,
            "y": float(ds["y"][at["y"]]), "z": float(ds["z"][at["z"]]),
            "median_snr": float((u / se).where(keep).median()), "n_points": n}


def bulk_packing(ds: xr.Dataset, z_min: float, skin: float = 2.0,
                 phi_surface: float = 0.3) -> float:
    """Mean ``phi`` on the centre plane over ``z_min <= z <= h(0) - skin`` (NaN if empty)."""
    phi = centre_profile(ds, "phi").values
    z = ds["z"].values
    sel = np.isfinite(phi) & (z >= z_min) & (z <= free_surface_height(ds, phi_surface) - skin)
    return float(phi[sel].mean()) if sel.any() else np.nan


def creeping_pressure_noise(ds: xr.Dataset, z_min: float, fraction: float = LAYER_FRACTION,
                            phi_surface: float = 0.3, half_width: float = 10.0) -> dict:
    """Scatter of ``P`` about a straight line in ``z`` in the creeping zone.

    In every column ``|y| <= half_width`` a least-squares line ``P = a + b z`` is fitted over
    ``z_min <= z <= z_f`` (``z_f``: the bottom of the centre plane's flowing layer, see
    :func:`flowing_layer_thickness`); the residuals of all columns are pooled.

    Returns
    -------
    dict
        ``rms`` of the residuals, ``p_bottom`` (the mean ``P`` at the lowest height used),
        ``n_points``; NaN values when the flowing layer is not measured or a column has fewer
        than 3 points.
    """
    z_f = flowing_layer_thickness(ds, fraction, phi_surface)["z_fraction"]
    z = ds["z"].values
    rows = np.abs(ds["y"].values) <= half_width
    pressure = ds["P"].transpose("y", "z").values[rows]
    sel = (z >= z_min) & (z <= z_f)
    if not np.isfinite(z_f) or sel.sum() < 3 or not np.isfinite(pressure[:, sel]).all():
        return {"rms": np.nan, "p_bottom": np.nan, "n_points": 0}
    zs, ps = z[sel], pressure[:, sel]
    coef = np.polynomial.polynomial.polyfit(zs, ps.T, 1)
    resid = ps - np.polynomial.polynomial.polyval(zs, coef)
    return {"rms": float(np.sqrt(np.mean(resid**2))), "p_bottom": float(ps[:, 0].mean()),
            "n_points": int(resid.size)}
