"""``calibrate(pooled)``: the whole calibration of Section 2.3 from a pooled planar Dataset."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import xarray as xr

from granflow.calibrate.collapse import collapse_scatter
from granflow.calibrate.cuts import SHEAR_RESOLUTION, apply_cuts
from granflow.calibrate.exponents import PANEL_I_STAR, global_exponent, panel_exponent
from granflow.calibrate.master import binned, fit_master_curve, log_bins
from granflow.calibrate.pool import CHUTES
from granflow.io import cf_global_attrs, json_attr
from granflow.rheology.labelled import invert_planar, normal_stresses
from granflow.rheology.parameters import PAPER


@dataclass(frozen=True)
class CalibrationSettings:
    """Every choice of :func:`calibrate`, with the paper's values as defaults.

    Parameters
    ----------
    p1, p2 : float
        Theta exponents with which f1 and f2 are fitted (the paper uses 1/6 for both).
    f1_exponents, f2_exponents : tuple of float
        Fixed exponents of the sums of powers (the paper's, Section 2.3).
    f3_exponents : tuple of float
        ``(1.0,)``: f3 = c I, as the paper's -0.045 I.
    f3A_exponents : tuple of float
        ``(0.0, 1.0)``: the line of Eq. 20, a + b I.
    f3_excluded : tuple of str
        Geometries left out of the f3 fit (the chutes, Section 2.3.4).
    eq20_weight, fig9e_weight, theta_power : float
        0.4 of Eq. 20, 1.6 of Figure 9E, and their common power 1/6 of ``Theta_xx - Theta_yy``.
    shear_resolution : float
        Fewest standard errors of ``L_xz`` by which a point's mean shear rate must differ from
        zero (cut (iii) of :mod:`granflow.calibrate.cuts`).
    I_star, panel_half_width : tuple of float, float
        The panels of Figure 5C.
    global_degree : int
        Degree of the polynomial for log f in the global exponent fit.
    bins_per_decade : int
        Bins of log I (and of ``|sigma_xz/sigma_zz|``) for the binned data and the fit weights.
    n_boot, seed : int
        Bootstrap replicates over runs and the seed of their generator.
    name : str
        Label of the calibrated parameter functions.
    """

    p1: float = 1.0 / 6.0
    p2: float = 1.0 / 6.0
    f1_exponents: tuple = PAPER.f1.exponents
    f2_exponents: tuple = PAPER.f2.exponents
    f3_exponents: tuple = (1.0,)
    f3A_exponents: tuple = (0.0, 1.0)
    f3_excluded: tuple = CHUTES
    eq20_weight: float = 0.4
    fig9e_weight: float = 1.6
    theta_power: float = 1.0 / 6.0
    shear_resolution: float = SHEAR_RESOLUTION
    I_star: tuple = PANEL_I_STAR
    panel_half_width: float = 0.1
    global_degree: int = 3
    bins_per_decade: int = 5
    n_boot: int = 200
    seed: int = 0
    name: str = "granflow_calibrated"


def derived_fields(pts: xr.Dataset, s: CalibrationSettings) -> xr.Dataset:
    """Add mu1..3 (Eq. 15), the master-curve data of Eqs. 16-18 and 20, the normal stress
    differences over P, the stress ratios and the Fig. 9E combination to the points.

    Where ``Theta_xx <= Theta_yy`` the power ``(Theta_xx - Theta_yy)^(1/6)`` of Eq. 20 and Fig. 9E
    is not real; those points are NaN in ``f3A_data`` and ``N1_minus_N2_corrected`` and drop out
    of the f3A fit and of those bins.
    """
    pts = pts.assign(invert_planar(pts).data_vars).assign(normal_stresses(pts).data_vars)
    dtheta = pts["Theta_xx"] - pts["Theta_yy"]
    aniso = dtheta.where(dtheta > 0) ** s.theta_power
    aniso_text = f"(Theta_xx - Theta_yy)^{s.theta_power:.4g}"
    one = {"units": "1"}
    new = {
        "mu1_scaled": (pts["mu1"] * pts["Theta"] ** s.p1, f"mu1 Theta^{s.p1:.4g} (Eq. 16)"),
        "mu2_scaled": (pts["mu2"] * pts["Theta"] ** s.p2, f"mu2 Theta^{s.p2:.4g} (Eq. 17)"),
        "Theta_xx_minus_yy": (dtheta, "Theta_xx - Theta_yy (Figure 7A)"),
        "f3A_data": (-pts["mu3"] + s.eq20_weight * aniso,
                     f"-mu3 + {s.eq20_weight:g} {aniso_text} (Eq. 20)"),
        "stress_ratio": (abs(pts["sigma_xz"] / pts["sigma_zz"]), "|sigma_xz / sigma_zz|"),
        "N1_minus_N2_corrected": ((pts["N1_minus_N2"] / pts["P"]) - s.fig9e_weight * aniso,
                                  f"(N1 - N2)/P - {s.fig9e_weight:g} {aniso_text} (Figure 9E)"),
    }
    for n in ("N1", "N2", "N1_plus_N2", "N1_minus_N2"):
        new[f"{n}_over_P"] = (pts[n] / pts["P"], f"{pts[n].attrs['long_name']}, over P")
    return pts.assign({n: v.assign_attrs(long_name=long, **one) for n, (v, long) in new.items()})


#: Quantities binned against I (Figures 3-9).
BINNED_VS_I = ("mu1", "mu2", "mu3", "mu1_scaled", "mu2_scaled", "Theta_xx_minus_yy", "f3A_data",
               "N1_over_P", "N2_over_P", "N1_plus_N2_over_P", "N1_minus_N2_over_P",
               "N1_minus_N2_corrected", "sigma_xx_over_sigma_zz", "sigma_yy_over_sigma_zz",
               "stress_ratio")
#: Quantities binned against |sigma_xz / sigma_zz| (Figures 8B, 8D, 9B, 9D).
BINNED_VS_RATIO = ("N1_over_P", "N2_over_P", "N1_plus_N2_over_P", "N1_minus_N2_over_P")


def _runs(pooled: xr.Dataset, pts: xr.Dataset) -> xr.Dataset:
    names = np.unique(pooled["run"].values.astype(str))
    total = pooled["valid"].groupby("run").count().reindex(run=names)
    used = pts["I"].groupby("run").count().reindex(run=names, fill_value=0)
    any_shear = apply_cuts(pooled, shear_resolution=0.0)
    unresolved = any_shear["I"].groupby("run").count().reindex(run=names, fill_value=0) - used
    geometry = pooled["geometry"].groupby("run").first().reindex(run=names)
    return xr.Dataset({
        "run_geometry": geometry.astype(str).assign_attrs(long_name="geometry of the run"),
        "run_points": total.assign_attrs(long_name="profile points of the run", units="1"),
        "run_points_used": used.assign_attrs(long_name="points that passed the cuts", units="1"),
        "run_points_shear_unresolved": unresolved.assign_attrs(
            long_name="points that passed every cut but the shear-resolution cut", units="1"),
    }).assign_coords(run=("run", names.astype(object), {"long_name": "catalog name of the run"}))


def calibrate(pooled: xr.Dataset, settings: CalibrationSettings = CalibrationSettings()) -> xr.Dataset:
    """Calibrate mu1, mu2, mu3 of Eq. 5 from pooled planar shear data (Section 2.3).

    Parameters
    ----------
    pooled : xarray.Dataset
        Output of :func:`granflow.calibrate.pool_planar` (docs/DATA_MODEL.md section 3).
    settings : CalibrationSettings

    Returns
    -------
    xarray.Dataset
        ``p1``, ``p2`` (the exponents f1, f2 were fitted with); panel (``p1_panel``, ``_se``,
        ``_boot_se``, ``_intercept``, ``_count`` along ``I_star``) and global (``p1_global``,
        ``_se``, ``_boot_se``) estimates;
        coefficients, standard errors and bootstrap replicates of f1, f2, f3 (Eqs. 16-18) and f3A
        (Eq. 20); binned data against I (``binned_<name>`` along ``geometry``, ``I_bin``) and
        against ``|sigma_xz/sigma_zz|`` (``ratio_binned_<name>`` along ``geometry``,
        ``ratio_bin``); how much the Theta scaling of Eq. 16 collapses mu1
        (``mu1_collapse_*``, :func:`granflow.calibrate.collapse.collapse_scatter`); and the runs
        that entered (``run_*`` along ``run``).
        :func:`granflow.rheology.parameters.from_calibration` turns it into ``ParameterFunctions``.
    """
    s = settings
    pts = derived_fields(apply_cuts(pooled, s.shear_resolution), s)
    rng = np.random.default_rng(s.seed)
    edges = log_bins(pts["I"].values, s.bins_per_decade)
    parts = [_runs(pooled, pts)]
    for k, p in ((1, s.p1), (2, s.p2)):
        mu = f"mu{k}"
        parts += [panel_exponent(pts, mu, s.I_star, s.panel_half_width, name=f"p{k}_panel",
                                 n_boot=s.n_boot, rng=rng, require_all=False),
                  global_exponent(pts, mu, s.global_degree, name=f"p{k}_global",
                                  n_boot=s.n_boot, rng=rng),
                  xr.Dataset({f"p{k}": ((), p, {"long_name": f"Theta exponent used with f{k}",
                                                "units": "1"})})]
    fits = {"f1": (pts, pts["mu1_scaled"], s.f1_exponents),
            "f2": (pts, pts["mu2_scaled"], s.f2_exponents)}
    kept = pts.isel(point=np.flatnonzero(~pts["geometry"].isin(list(s.f3_excluded)).values))
    if not kept.sizes["point"]:
        raise ValueError(f"the f3 fit leaves out {list(s.f3_excluded)} and no run of another "
                         "geometry passed the cuts")
    fits["f3"] = (kept, kept["mu3"], s.f3_exponents)
    fits["f3A"] = (pts, pts["f3A_data"], s.f3A_exponents)
    for name, (sub, y, exps) in fits.items():
        parts.append(fit_master_curve(sub, y, exps, edges, s.n_boot, rng, name))
    parts.append(binned(pts, BINNED_VS_I, "I", edges, "I_bin", "binned_"))
    ratio_edges = log_bins(pts["stress_ratio"].values, s.bins_per_decade)
    parts.append(binned(pts, BINNED_VS_RATIO, "stress_ratio", ratio_edges, "ratio_bin",
                        "ratio_binned_"))
    parts.append(collapse_scatter(pts, "mu1", "mu1_scaled", edges, s.n_boot, rng, "mu1_collapse"))
    cal = xr.merge(parts, compat="no_conflicts", join="outer")
    settings_json = json_attr(asdict(s))
    return cal.assign_attrs(
        cf_global_attrs("granflow calibration of the second-order model",
                        "granflow.calibrate.calibrate on pooled planar DEM fields",
                        "granflow.calibrate.calibrate"),
        calibration_name=s.name, settings=settings_json, runs_used=json_attr(
            [str(r) for r in cal["run"].values[cal["run_points_used"].values > 0]]),
        points_used=int(pts.sizes["point"]),
    )
