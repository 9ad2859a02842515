"""How the standard error of a time average falls with averaging time and frame interval.

For one trajectory (its frames: the steady window), :func:`error_against_time` coarse-grains the
fields once per frame at a few representative grid points and then, from the per-frame values,
takes the standard error (:func:`granflow.stats.standard_error` of block means, as the time
average of :func:`granflow.coarse.time_average` does) of

* ``v_x``, ``P``, ``mu = |sigma_xz| / P`` and ``Theta = rho_s T / P``

over truncated windows (the first ``fraction`` of the frames) and over the whole window
sub-sampled to every ``stride``-th frame.  ``P``, ``mu`` and ``Theta`` of a block are those of
its block-mean stress and temperature, as the time average derives its fields.

The expected law beyond the correlation time is ``SE = A (t / t_ref)^(-1/2)`` (``t``: averaging
time, ``t_ref``: the whole window's).  ``A`` is fitted on the windows whose error is resolved,
with the exponent fixed; the free log-log slope and the largest deviation from the fixed-exponent
fit (``se_fit_residual``, a factor) say how well the law holds.  The law is called reliable
(``se_fit_ok``) where every window's error is resolved and no window is off the fit by more than
:data:`FIT_TOLERANCE`: creeping zones, whose correlation time the window does not resolve, fail.

Frame interval: if frames are independent, keeping every ``s``-th frame multiplies the error by
``sqrt(s)``; a ratio near 1 means neighbouring frames carry the same information (then fewer
frames cost less I/O at the same error).

Calibrated quantities (:func:`panel_error_against_time`): in each of the p2 panels of Fig. 5C
(``0.9 I* < I < 1.1 I*`` of the whole-window average) the panel mean of ``mu1`` and ``mu2``
(Eq. 15) over the valid points the panel holds, per block from the block-mean stresses, and its
standard error over the same truncated windows: the error a run adds to a panel's intercept.

Core-hours of a window come from the run's recorded throughput (the trajectory's
``lammps_timing`` attribute, atom-steps per CPU second; for runs recorded before it, the wall-clock
``atom_steps_per_s`` per MPI rank, which counts waiting for a shared core as work) and time step:
``t / dt * atoms / rate / 3600``.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from granflow.coarse.api import coarse_grain, coarse_grain_average
from granflow.coarse.averaging import block_length
from granflow.coarse.derived import pressure, scalar_temperature
from granflow.stats import standard_error

#: The quantities whose errors are measured.
QUANTITIES = ("v_x", "P", "mu", "Theta")
#: Per-frame fields the quantities are derived from.
_INPUTS = ("v_x", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xz", "T_yy", "T_zz")
#: Largest factor between a window's error and the fixed-exponent fit for the law to hold.
FIT_TOLERANCE = 1.5
#: Inertial numbers of the representative points: the dense regime.
I_RANGE = (1e-4, 1.0)


def run_cost(attrs: dict) -> dict:
    """Time step, atoms and throughput of a run from its trajectory attributes.

    Returns
    -------
    dict
        ``dt``, ``atoms``, ``atom_steps_per_cpu_s`` (NaN where the trajectory does not record
        them, e.g. synthetic data), ``throughput_source`` (the attribute the rate comes from,
        module docstring) and ``core_hours_per_time`` (core-hours per unit of simulated time).
    """
    material = json.loads(attrs.get("material", "{}"))
    timing = json.loads(attrs.get("lammps_timing", "{}"))
    dt = float(material.get("dt", np.nan))
    atoms = float(attrs.get("atoms", np.nan))
    if "atom_steps_per_cpu_s" in timing:
        rate, source = float(timing["atom_steps_per_cpu_s"]), "lammps_timing.atom_steps_per_cpu_s"
    elif "atom_steps_per_s" in attrs:
        rate = float(attrs["atom_steps_per_s"]) / float(attrs.get("mpi_ranks", 1))
        source = "atom_steps_per_s / mpi_ranks (wall clock)"
    else:
        rate, source = np.nan, "none recorded"
    return {"dt": dt, "atoms": atoms, "atom_steps_per_cpu_s": rate, "throughput_source": source,
            "core_hours_per_time": atoms / (dt * rate * 3600.0)}


def representative_points(full: xr.Dataset, n_points: int, i_range=I_RANGE) -> dict:
    """Up to ``n_points`` valid grid points of the whole-window average ``full`` whose inertial
    numbers are spread evenly in ``log I`` from the smallest to the largest valid one inside
    ``i_range`` (the dense flows the model describes: the chute's free surface, where P tends
    to 0, reaches I of 1e10).

    Returns
    -------
    dict
        Integer indexers along the grid dims (each an array over the points), for ``isel``.
    """
    grid_dims = full.valid.dims
    keep = (full.valid & (full.I >= i_range[0]) & (full.I <= i_range[1])).values
    flat = np.flatnonzero(keep.ravel())
    if flat.size == 0:
        raise ValueError(f"trajectory: no valid grid point with I in {list(i_range)} to measure")
    log_i = np.log(full.I.values.ravel()[flat])
    targets = np.linspace(log_i.min(), log_i.max(), min(n_points, flat.size))
    chosen = list(dict.fromkeys(int(flat[np.argmin(np.abs(log_i - t))]) for t in targets))
    index = np.unravel_index(np.array(chosen), keep.shape)
    return {d: xr.DataArray(i, dims="point") for d, i in zip(grid_dims, index)}


def _block_means(frames: dict, n_blocks: int) -> dict:
    """Per block (first axis) the means of the per-frame ``frames`` (frame, point); the frames
    after the last full block are left out, as in the time average's errors."""
    n = next(iter(frames.values())).shape[0]
    length = block_length(n, n_blocks)
    count = n // length
    return {k: v[:count * length].reshape(count, length, -1).mean(axis=1)
            for k, v in frames.items()}


def _block_values(frames: dict, rho_s: float, n_blocks: int) -> dict:
    """Per block (first axis) the quantities of the block means of the per-frame ``frames``
    (frame, point)."""
    means = _block_means(frames, n_blocks)
    P = pressure(means)
    positive = np.where(P > 0, P, np.nan)
    return {"v_x": means["v_x"], "P": P, "mu": np.abs(means["sigma_xz"]) / positive,
            "Theta": rho_s * scalar_temperature(means) / positive}


def _errors(frames: dict, rho_s: float, n_blocks: int) -> tuple[np.ndarray, np.ndarray]:
    """Standard errors and resolved flags (quantity, point) of the frames given."""
    blocks = _block_values(frames, rho_s, n_blocks)
    pairs = [standard_error(blocks[q], axis=0) for q in QUANTITIES]
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


def fit_inverse_sqrt(times, se, resolved) -> dict:
    """The law ``SE = A (t / t_ref)^(-1/2)`` fitted to the errors of each series.

    Parameters
    ----------
    times : array (window,)
        Averaging times; ``t_ref`` is the last (the whole window).
    se, resolved : arrays (..., window)
        Errors and their resolved flags.

    Returns
    -------
    dict of arrays (...)
        ``amplitude`` (``A``, the geometric mean of ``SE (t / t_ref)^(1/2)`` over the resolved
        windows; NaN with none), ``exponent`` (free least-squares slope of ``log SE`` against
        ``log t`` over the resolved windows; NaN with fewer than two), ``residual`` (largest
        factor between a window's error and the fit, over all windows) and ``ok`` (every window
        resolved and ``residual <= FIT_TOLERANCE``).
    """
    t = np.asarray(times, dtype=float)
    se = np.asarray(se, dtype=float)
    use = np.asarray(resolved, dtype=bool) & (se > 0) & np.isfinite(se)
    x = np.log(t / t[-1])
    scaled = np.where(use, np.log(np.where(se > 0, se, 1.0)) + 0.5 * x, 0.0)
    n_used = use.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        log_a = scaled.sum(axis=-1) / n_used
        x_mean = np.where(use, x, 0.0).sum(axis=-1) / n_used
        y = np.where(use, np.log(np.where(se > 0, se, 1.0)), 0.0)
        y_mean = y.sum(axis=-1) / n_used
        dx = np.where(use, x - x_mean[..., None], 0.0)
        slope = (dx * (y - y_mean[..., None])).sum(axis=-1) / (dx**2).sum(axis=-1)
        fit = log_a[..., None] - 0.5 * x
        residual = np.exp(np.abs(np.log(se) - fit).max(axis=-1))
    slope = np.where(n_used >= 2, slope, np.nan)
    ok = use.all(axis=-1) & (residual <= FIT_TOLERANCE)
    return {"amplitude": np.exp(log_a), "exponent": slope, "residual": residual, "ok": ok}


def _windows(traj: xr.Dataset, fractions) -> tuple[list[int], np.ndarray]:
    """Frames and averaging times of the truncated windows ``fractions`` of ``traj``."""
    fractions = [float(f) for f in fractions]
    if not fractions or any(not 0 < f <= 1 for f in fractions) or fractions[-1] != 1.0 \
            or any(b <= a for a, b in zip(fractions, fractions[1:])):
        raise ValueError(f"fractions: need increasing values in (0, 1] ending at 1, got "
                         f"{fractions}")
    n = traj.sizes["frame"]
    counts = [int(round(f * n)) for f in fractions]
    if min(counts) < 2:
        raise ValueError(f"fractions {fractions}: a window of {n} frames leaves fewer than two "
                         "frames")
    sim_time = np.asarray(traj.sim_time.values, dtype=float)
    return counts, np.array([sim_time[c - 1] - sim_time[0] for c in counts])


def error_against_time(traj: xr.Dataset, fractions=(0.125, 0.25, 0.5, 1.0), strides=(1, 2, 4),
                       n_points: int = 5, n_blocks: int = 32, grid=None,
                       i_range=I_RANGE) -> xr.Dataset:
    """Standard errors of ``v_x``, ``P``, ``mu`` and ``Theta`` against averaging time, core-hours
    and frame interval, at a few representative points of one trajectory (module docstring).

    Parameters
    ----------
    traj : Dataset
        Particle trajectory over its steady window, in memory or dask-backed (chunked along
        ``frame``: memory then stays bounded by a chunk).
    fractions : sequence of float
        Truncated windows: the first ``fraction`` of the frames, in (0, 1], increasing; the last
        must be 1 (the reference window of the fit).
    strides : sequence of int
        Frame intervals for the sub-sampled whole window (1 included for the ratio).
    n_points : int
        Representative points (:func:`representative_points`), with I inside ``i_range``.
    n_blocks : int
        Blocks of the standard errors, as :func:`granflow.coarse.time_average`.
    grid : PlaneGrid or LineGrid, optional
        Default the scene's (:func:`granflow.coarse.request.default_grid`).

    Returns
    -------
    Dataset
        Coordinates ``quantity``, ``point`` (with the grid coordinates, ``I`` and each quantity's
        whole-window mean), ``window`` (with ``fraction``, ``averaging_time``, ``core_hours``,
        ``n_frames``) and ``stride``; variables ``se`` and ``se_resolved`` (quantity, point,
        window), ``se_fit_amplitude``, ``se_fit_exponent``, ``se_fit_residual``, ``se_fit_ok``
        (quantity, point), ``se_stride`` and ``se_stride_resolved`` (quantity, point, stride) and
        ``stride_ratio`` (``se_stride`` over the stride-1 error); attributes the run's cost
        record (:func:`run_cost`).

    Raises
    ------
    ValueError
        For fractions outside (0, 1], not increasing or not ending at 1, a stride below 1, a
        window of fewer than two frames, or no valid point with I inside ``i_range``.
    """
    strides = [int(s) for s in strides]
    if any(s < 1 for s in strides):
        raise ValueError(f"strides: each must be a whole number >= 1, got {strides}")
    n = traj.sizes["frame"]
    counts, times = _windows(traj, fractions)
    if n // max(strides) < 2:
        raise ValueError(f"strides {strides}: a window of {n} frames leaves fewer than two "
                         "frames")
    fractions = [float(f) for f in fractions]
    full = coarse_grain_average(traj, grid, n_blocks=n_blocks)
    points = representative_points(full, n_points, i_range)
    per_frame = coarse_grain(traj, grid, fields=("v", "T", "sigma"))[list(_INPUTS)]
    values = per_frame.isel(points).compute()
    frames = {k: np.asarray(values[k].transpose("frame", "point").values, dtype=float)
              for k in _INPUTS}
    rho_s = float(json.loads(full.attrs["coarse_graining"])["rho_s"])

    se, resolved = [], []
    for c in counts:
        e, r = _errors({k: v[:c] for k, v in frames.items()}, rho_s, n_blocks)
        se.append(e)
        resolved.append(r)
    se, resolved = np.stack(se, -1), np.stack(resolved, -1)
    sub = [_errors({k: v[::s] for k, v in frames.items()}, rho_s, n_blocks) for s in strides]
    se_stride = np.stack([e for e, _ in sub], -1)
    fit = fit_inverse_sqrt(times, se, resolved)
    cost = run_cost(traj.attrs)

    whole = _block_values({k: v.mean(axis=0, keepdims=True) for k, v in frames.items()},
                          rho_s, 1)
    point_coords = {d: ("point", full[d].values[points[d].values]) for d in points}
    point_coords["I"] = ("point", full.I.isel(points).values)
    point_coords.update({f"{q}_mean": ("point", whole[q][0]) for q in QUANTITIES})
    base = se_stride[..., strides.index(1)][..., None] if 1 in strides else np.nan
    qp, qpw, qps = ("quantity", "point"), ("quantity", "point", "window"), \
        ("quantity", "point", "stride")
    return xr.Dataset(
        {"se": (qpw, se), "se_resolved": (qpw, resolved),
         "se_fit_amplitude": (qp, fit["amplitude"]), "se_fit_exponent": (qp, fit["exponent"]),
         "se_fit_residual": (qp, fit["residual"]), "se_fit_ok": (qp, fit["ok"]),
         "se_stride": (qps, se_stride), "se_stride_resolved": (qps, np.stack([r for _, r in sub],
                                                                               -1)),
         "stride_ratio": (qps, se_stride / base)},
        coords={"quantity": list(QUANTITIES), "point": np.arange(len(points[full.valid.dims[0]])),
                **point_coords, "window": np.arange(len(counts)),
                "fraction": ("window", fractions), "averaging_time": ("window", times),
                "core_hours": ("window", times * cost["core_hours_per_time"]),
                "n_frames": ("window", counts), "stride": strides},
        attrs={"scene": str(traj.attrs.get("scene", "")), "n_blocks": n_blocks,
               "fit_tolerance": FIT_TOLERANCE, **cost})


#: Time-averaged fields whose errors :func:`error_against_area` compares.
AREA_FIELDS = ("v_x", "phi", "P", "sigma_xz", "Theta", "I")


def error_against_area(small: xr.Dataset, large: xr.Dataset, area_ratio: float,
                       fields=AREA_FIELDS) -> xr.Dataset:
    """The standard errors of two runs that differ only in their box, against ``area^-1/2``.

    Parameters
    ----------
    small, large : xarray.Dataset
        Time-averaged planar fields (dims ``(z,)``, with ``valid``, ``<f>_se`` and
        ``<f>_se_resolved``) of runs with the same driving and averaging window in a box of
        area ``a`` and ``area_ratio * a``.
    area_ratio : float
        Area of ``large``'s box over ``small``'s.

    Returns
    -------
    xarray.Dataset
        Along ``field``: ``se_ratio_median`` and ``se_ratio_q25``, ``se_ratio_q75`` of
        ``SE_large / SE_small`` over the heights both runs keep (``valid``) where both errors
        are resolved (``points``; NaN with none), beside the law's ``se_ratio_expected``
        ``= area_ratio^(-1/2)``.

    Raises
    ------
    ValueError
        If the averaging windows differ by more than 1 % (the law compares equal windows).
    """
    t_small, t_large = (float(json.loads(d.attrs["time_averaging"])["averaging_time"])
                        for d in (small, large))
    if abs(t_large - t_small) > 0.01 * t_small:
        raise ValueError(f"averaging windows differ: {t_small:.4g} and {t_large:.4g}; the area "
                         "law compares equal windows")
    z = np.intersect1d(np.round(small["z"].values, 6), np.round(large["z"].values, 6))
    a, b = (d.assign_coords(z=np.round(d["z"].values, 6)).sel(z=z) for d in (small, large))
    both = (a["valid"] & b["valid"]).values.astype(bool)
    rows = {k: [] for k in ("points", "se_ratio_median", "se_ratio_q25", "se_ratio_q75")}
    for f in fields:
        use = (both & a[f"{f}_se_resolved"].values.astype(bool)
               & b[f"{f}_se_resolved"].values.astype(bool))
        ratio = b[f"{f}_se"].values[use] / a[f"{f}_se"].values[use]
        q = np.percentile(ratio, (50, 25, 75)) if use.any() else np.full(3, np.nan)
        for k, v in zip(rows, (int(use.sum()), *q)):
            rows[k].append(v)
    one = {"units": "1"}
    return xr.Dataset(
        {"points": ("field", rows["points"], {"long_name": "heights kept by both runs with "
                                              "both errors resolved", **one}),
         "se_ratio_median": ("field", rows["se_ratio_median"],
                             {"long_name": "median of SE_large / SE_small", **one}),
         "se_ratio_q25": ("field", rows["se_ratio_q25"], {"long_name": "lower quartile", **one}),
         "se_ratio_q75": ("field", rows["se_ratio_q75"], {"long_name": "upper quartile", **one}),
         "se_ratio_expected": ((), area_ratio**-0.5,
                               {"long_name": "area^-1/2 law: area_ratio^(-1/2)", **one})},
        coords={"field": ("field", list(fields), {"long_name": "time-averaged field"})})


#: Calibrated quantities of :func:`panel_error_against_time` (Eq. 15).
PANEL_QUANTITIES = ("mu1", "mu2")
#: Per-frame stresses they are derived from.
_STRESSES = ("sigma_xx", "sigma_yy", "sigma_zz", "sigma_xz")


def panel_block_errors(frames: dict, panel: np.ndarray, n_panels: int, counts,
                       n_blocks: int) -> dict:
    """Panel means of mu1 and mu2 and their standard errors over truncated windows.

    Parameters
    ----------
    frames : dict of str to ndarray (frame, point)
        Per-frame stresses ``sigma_xx, sigma_yy, sigma_zz, sigma_xz``.
    panel : ndarray (point,) of int
        Panel of each point (``0 .. n_panels - 1``; others are left out).
    counts : sequence of int
        Frames of each window (the first ``count`` frames).

    Returns
    -------
    dict
        ``se``, ``resolved`` and ``mean`` of shape (quantity, panel, window): per block the
        quantities of the block-mean stresses (:func:`granflow.rheology.inversion.
        planar_inversion`), averaged over the panel's points; the error of that series
        (:func:`granflow.stats.standard_error`); NaN for a panel without points.
    """
    from granflow.rheology.inversion import planar_inversion

    shape = (len(PANEL_QUANTITIES), n_panels, len(counts))
    se, mean = np.full(shape, np.nan), np.full(shape, np.nan)
    resolved = np.zeros(shape, dtype=bool)
    for w, c in enumerate(counts):
        means = _block_means({k: frames[k][:c] for k in _STRESSES}, n_blocks)
        mus = planar_inversion(*(means[k] for k in _STRESSES), pressure(means))
        for q, mu in enumerate(mus[:len(PANEL_QUANTITIES)]):
            for k in range(n_panels):
                if not (panel == k).any():
                    continue
                series = mu[:, panel == k].mean(axis=1)
                e, r = standard_error(series[:, None], axis=0)
                se[q, k, w], resolved[q, k, w], mean[q, k, w] = e[0], r[0], series.mean()
    return {"se": se, "resolved": resolved, "mean": mean}


def panel_error_against_time(traj: xr.Dataset, fractions=(0.125, 0.25, 0.5, 1.0),
                             n_blocks: int = 32, grid=None, I_star=None,
                             width: float = 0.1) -> xr.Dataset:
    """Standard errors of the panel means of ``mu1`` and ``mu2`` against averaging time and
    core-hours for one planar trajectory (module docstring).

    Parameters
    ----------
    traj : Dataset
        Particle trajectory of a planar run over its steady window.
    fractions : sequence of float
        Truncated windows as :func:`error_against_time` takes them.
    I_star, width : optional
        Panel centres (default the paper's, :data:`granflow.calibrate.PANEL_I_STAR`) and
        half-width; each panel holds the valid points of the whole-window average inside it.

    Returns
    -------
    Dataset
        Variables ``se``, ``se_resolved``, ``mean`` (quantity, I_star, window), ``n_points``
        (I_star), the fit of :func:`fit_inverse_sqrt` (``se_fit_*``, quantity and I_star);
        coordinates as :func:`error_against_time`'s windows.

    Raises
    ------
    ValueError
        For bad fractions, or a trajectory whose valid points lie in no panel.
    """
    from granflow.calibrate.exponents import PANEL_I_STAR, panel_index

    counts, times = _windows(traj, fractions)
    I_star = PANEL_I_STAR if I_star is None else tuple(I_star)
    full = coarse_grain_average(traj, grid, n_blocks=n_blocks)
    index = panel_index(full.I.where(full.valid), I_star, width).values.ravel()
    chosen = np.flatnonzero(index >= 0)
    if chosen.size == 0:
        raise ValueError(f"trajectory: no valid point lies in a panel around I* = {I_star}")
    at = dict(zip(full.valid.dims, np.unravel_index(chosen, full.valid.shape)))
    per_frame = coarse_grain(traj, grid, fields=("sigma",))[list(_STRESSES)]
    values = per_frame.isel({d: xr.DataArray(i, dims="point") for d, i in at.items()}).compute()
    frames = {k: np.asarray(values[k].transpose("frame", "point").values, dtype=float)
              for k in _STRESSES}
    got = panel_block_errors(frames, index[chosen], len(I_star), counts, n_blocks)
    fit = fit_inverse_sqrt(times, got["se"], got["resolved"])
    cost = run_cost(traj.attrs)
    qkw, qk = ("quantity", "I_star", "window"), ("quantity", "I_star")
    return xr.Dataset(
        {"se": (qkw, got["se"]), "se_resolved": (qkw, got["resolved"]),
         "mean": (qkw, got["mean"]),
         "n_points": ("I_star", np.bincount(index[chosen], minlength=len(I_star))),
         **{f"se_fit_{k}": (qk, fit[k]) for k in ("amplitude", "exponent", "residual", "ok")}},
        coords={"quantity": list(PANEL_QUANTITIES), "I_star": list(I_star),
                "window": np.arange(len(counts)), "fraction": ("window", list(fractions)),
                "averaging_time": ("window", times),
                "core_hours": ("window", times * cost["core_hours_per_time"]),
                "n_frames": ("window", counts)},
        attrs={"scene": str(traj.attrs.get("scene", "")), "n_blocks": n_blocks,
               "panel_width": width, **cost})
