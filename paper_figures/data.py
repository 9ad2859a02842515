"""The catalog readers of the figure scripts: planar points, the calibration, chute fields,
snapshots and solver outputs, each read through :mod:`granflow.catalog` (which checks every
file against its index entry).

When a geometry, an angle or a whole kind of entry is missing, the readers return what exists
and the figures say what is missing, in the figure and on stderr; the calibration alone is
never made here (:func:`calibration`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import paths
import xarray as xr

from granflow import catalog
from granflow.scenes.planar import GEOMETRIES
from granflow.workflow import pool_catalog_planar

#: Chute inclinations of Section 3 (tan theta); which of them the catalog holds is read from it.
PAPER_ANGLES = (0.47, 0.50, 0.55, 0.60)


def entries(root: Path, kind: str) -> dict:
    """The index entries of ``kind`` by name, sorted."""
    return {n: e for n, e in sorted(catalog.load_index(root).items()) if e.kind == kind}


def open_file(root: Path, name: str) -> xr.Dataset:
    """Entry ``name``'s file as stored, loaded (its size checked against the index)."""
    return catalog.open_entry(name, root, labelled=False).load()


def planar_points(root: Path, cal=None):
    """Points of every planar run that pass the cuts, with the derived quantities of Figs. 3-9
    (:func:`granflow.calibrate.pipeline.derived_fields`), or ``None`` when the catalog has no
    planar fields.  The Theta exponents p1, p2 are the calibration's when ``cal`` is given (the
    paper's 1/6 otherwise)."""
    from granflow.calibrate import apply_cuts
    from granflow.calibrate.pipeline import CalibrationSettings, derived_fields

    if not catalog.planar_fields(root):
        return None
    settings = CalibrationSettings()
    if cal is not None and "p1" in cal and "p2" in cal:
        settings = CalibrationSettings(p1=float(cal["p1"]), p2=float(cal["p2"]))
    pooled = pool_catalog_planar(root)
    try:
        return derived_fields(apply_cuts(pooled, settings.shear_resolution), settings).load()
    except ValueError as exc:  # no point passes the cuts
        paths.log("planar", str(exc))
        return None


def calibration(root: Path, name: str = ""):
    """``(cal, origin)``: the catalog's calibration entry (the first by name), or ``(None,
    reason)`` when the catalog has neither a calibration nor planar fields.

    Raises
    ------
    paths.MissingData
        When the catalog has planar fields but no calibration: the figures do not calibrate on
        their own, the message names the command that does.
    """
    cals = entries(root, "calibration")
    if not cals:
        if catalog.planar_fields(root):
            raise paths.MissingData(
                f"the catalog at {root} has planar DEM fields but no calibration entry: make one "
                "with `granflow calibrate --register`")
        return None, "no calibration entry and no planar fields in the catalog"
    entry_name = min(cals)
    cal = open_file(root, entry_name)
    origin = f"catalog entry {entry_name}"
    try:
        used = set(json.loads(cal.attrs.get("runs_used", "[]")))
    except ValueError:
        used = set()
    planar = set(catalog.planar_fields(root))
    if used and used != planar:
        origin += (f" (fitted on {len(used)} runs, {len(used & planar)} of the catalog's "
                   f"{len(planar)} planar runs: stale?)")
        if name:
            paths.log(name, f"calibration {entry_name} was not fitted on the catalog's planar runs")
    return cal, origin


def calibrated_points(root, name: str):
    """The calibration and the planar points derived with its exponents.

    Parameters
    ----------
    root : path
        Catalog folder.
    name : str
        Figure name, for the messages on stderr.

    Returns
    -------
    pts : xarray.Dataset or None
        See :func:`planar_points`.
    cal : xarray.Dataset or None
        See :func:`calibration`.
    origin : str
        Where the calibration comes from (or why there is none).
    """
    cal, origin = calibration(root, name)
    return planar_points(root, cal), cal, origin


def calibration_settings(cal) -> dict:
    """The calibration's settings (its ``settings`` attribute), ``{}`` without a calibration."""
    raw = cal.attrs.get("settings") if cal is not None else None
    return json.loads(raw) if raw else {}


def curve(cal, k: str):
    """Our master curve ``f_k`` from a calibration Dataset (``None`` if it lacks it)."""
    from granflow.rheology.parameters import PowerSum

    if cal is None or f"{k}_coefficient" not in cal:
        return None
    return PowerSum(tuple(float(c) for c in np.asarray(cal[f"{k}_coefficient"])),
                    tuple(float(e) for e in np.asarray(cal[f"{k}_exponent"])))


def missing_geometries(pts) -> list[str]:
    """The planar geometries without points in ``pts`` (all of them when ``pts`` is None)."""
    have = set() if pts is None else set(np.unique(pts["geometry"].values.astype(str)))
    return [g for g in GEOMETRIES if g not in have]


def i_grid(pts, n: int = 200) -> np.ndarray:
    """``n`` inertial numbers spaced logarithmically over the positive I range of ``pts``."""
    I = pts["I"].values
    I = I[np.isfinite(I) & (I > 0)]
    return np.logspace(np.log10(I.min()), np.log10(I.max()), n)


def chute(root: Path):
    """Chute fields on (angle, y, z), or ``None``; and the paper angles the catalog lacks."""
    try:
        ds = catalog.chute_fields(root)
    except catalog.CatalogError:
        return None, list(PAPER_ANGLES)
    have = [round(float(a), 2) for a in ds["angle"].values]
    return ds, [a for a in PAPER_ANGLES if a not in have]


def dem_angle(dem, angle: float):
    """DEM chute fields at ``angle`` on (y, z), or ``None`` if the catalog lacks that angle."""
    if dem is None:
        return None
    have = [round(float(a), 2) for a in dem["angle"].values]
    if round(angle, 2) not in have:
        return None
    return dem.isel(angle=have.index(round(angle, 2))).load().transpose("y", "z")


def snapshots(root: Path) -> dict[str, tuple]:
    """Snapshot entries not excluded, by name: ``(entry, Dataset)``."""
    return {n: (e, open_file(root, n)) for n, e in entries(root, "dem_snapshot").items()
            if not e.excluded}


def chute_snapshots(root: Path) -> dict[float, xr.Dataset]:
    """The chute snapshot of each angle (tan theta, 2 decimals) of the one realisation per angle
    that the chute views read (:func:`granflow.catalog.chute_entries`); ``{}`` if none."""
    if not any(e.geometry == "inclined_chute" and not e.excluded
               for e in entries(root, "dem_snapshot").values()):
        return {}
    return {round(a, 2): open_file(root, e.name)
            for a, e in catalog.chute_entries(root, kind="dem_snapshot").items()}


def scene_params(ds) -> dict:
    """The run parameters of a DEM file (its ``scene_params`` attribute), ``{}`` if unreadable."""
    raw = ds.attrs.get("scene_params", "{}")
    try:
        return json.loads(raw) if isinstance(raw, str) else dict(raw)
    except ValueError:
        return {}


def particle_slice(ds, axis: str, at: float | None = None):
    """Particles cut by the plane ``axis = at`` (the box middle by default): positions, the
    radius of their cross-section, kinds and velocities, as arrays."""
    box = json.loads(ds.attrs.get("box", "{}")) if isinstance(ds.attrs.get("box"), str) else {}
    c = ds[axis].values.astype(float)
    if at is None:
        lo, hi = box.get(f"{axis}lo", np.nanmin(c)), box.get(f"{axis}hi", np.nanmax(c))
        at = 0.5 * (lo + hi)
    r = ds["radius"].values.astype(float)
    cut = np.abs(c - at) < r
    rc = np.sqrt(np.clip(r[cut] ** 2 - (c[cut] - at) ** 2, 0.0, None))
    out = {k: ds[k].values[cut].astype(float) for k in ("x", "y", "z", "vx", "vy", "vz")
           if k in ds}
    out.update(r=rc, kind=ds["kind"].values[cut].astype(int), at=at)
    return out


def solver_entries(root: Path, source: str = "calibration", top: str = "traction",
                   theta: str = "dem") -> dict[tuple[str, float], xr.Dataset]:
    """Solver outputs with the parameters of ``source`` (``calibration``: the catalog's own, the
    result; ``paper``: the reference; the entry's ``parameter_source``) under the top boundary
    ``top`` (``traction``: the flat top under the DEM traction; ``free_surface``; the file's
    ``top``, ``traction`` where it has none), with Theta and phi from ``theta`` (``dem`` or
    ``closure``, issue #18; the file's ``theta_source``, ``dem`` where it has none) by
    ``(variant, tan theta)``.

    Raises
    ------
    granflow.catalog.CatalogError
        When two entries hold one ``(variant, tan theta)``, naming both.
    """
    out, names = {}, {}
    for name, e in entries(root, "solver").items():
        ds = open_file(root, name)
        if (ds.attrs.get("parameter_source") != source
                or ds.attrs.get("top", "traction") != top
                or ds.attrs.get("theta_source", "dem") != theta):
            continue
        key = (str(ds.attrs.get("variant", "second_order")),
               round(float(ds.attrs.get("angle_tan", e.params.get("tan_theta", np.nan))), 2))
        if key in out:
            raise catalog.CatalogError(
                f"catalog entries {names[key]!r} and {name!r} in {root} are both the "
                f"{key[0]} solver at tan(theta) = {key[1]:.2f} with the {source} parameters "
                f"under the {top} top; "
                "remove one")
        out[key], names[key] = ds, name
    return out


def solver_inputs(root: Path):
    """``(solutions, dem)`` for the solver figures.

    Raises
    ------
    paths.Skip
        When the catalog has no solver entry (the figure is then skipped: no file, exit 0).
    """
    sols = solver_entries(root)
    if not sols:
        raise paths.Skip("the catalog has no solver entry yet")
    dem, _ = chute(root)
    return sols, dem


def dem_on_solver_domain(dem: xr.Dataset, sol: xr.Dataset) -> xr.Dataset:
    """DEM chute fields cut to the solver's domain (y >= 0 up to the solver's edges)."""
    y0, y1 = float(sol["y"].min()), float(sol["y"].max())
    z0, z1 = float(sol["z"].min()), float(sol["z"].max())
    h = 0.5 * float(np.diff(sol["y"].values[:2])[0]) if sol.sizes["y"] > 1 else 0.0
    k = 0.5 * float(np.diff(sol["z"].values[:2])[0]) if sol.sizes["z"] > 1 else 0.0
    return dem.sel(y=slice(y0 - h, y1 + h), z=slice(z0 - k, z1 + k))


def dem_for_solver(dem, angle: float, sol):
    """DEM chute fields at ``angle`` on the solver's domain (:func:`dem_on_solver_domain`),
    or on y >= 0 without a solver entry (``sol`` is ``None``); ``None`` when the catalog has no
    DEM fields at that angle."""
    d = dem_angle(dem, angle)
    if d is None:
        return None
    return dem_on_solver_domain(d, sol) if sol is not None else d.sel(y=slice(0, None))


def metrics(sol) -> dict:
    """The DEM-vs-solver metrics a solver entry carries (``dem_metrics``), ``{}`` if none."""
    raw = sol.attrs.get("dem_metrics", "{}")
    try:
        return json.loads(raw) if isinstance(raw, str) else {}
    except ValueError:
        return {}


def dem_on_cells(d, sol, names) -> dict:
    """DEM fields ``names`` of ``d`` (one angle, on (y, z)) at the cell centres of the solver
    entry ``sol``, sampled as the solver samples its inputs
    (:func:`granflow.solver.api.sample_inputs`, with the entry's ``symmetrise`` setting); NaN
    where a DEM value next to the centre is not finite."""
    from granflow.solver.api import sample_inputs

    settings = json.loads(sol.attrs.get("settings", "{}"))
    Y, Z = np.meshgrid(sol["y"].values, sol["z"].values, indexing="ij")
    return sample_inputs(d, names, Y, Z, settings.get("symmetrise", True), finite=False)


def _time_averaging(root: Path, name: str) -> dict:
    """The DEM entry ``name``'s ``time_averaging`` record (its attributes only: lazy)."""
    with catalog.open_entry(name, root, labelled=False) as ds:
        return json.loads(ds.attrs.get("time_averaging", "{}"))


def se_method(root: Path, name: str) -> str:
    """How the DEM entry ``name`` computed its standard errors (its ``time_averaging``)."""
    averaging = _time_averaging(root, name)
    return averaging.get("se_method") or averaging.get("standard_error") or "not stated"


def autocorrelation_errors(root: Path, name: str) -> bool:
    """Whether the DEM entry ``name`` has the autocorrelation-time errors (:mod:`granflow.stats`),
    not the blocking errors of older files."""
    return "se_method" in _time_averaging(root, name)


#: Standard deviation (d) of the Gaussian the DEM fields are smoothed with for the comparisons.
SMOOTHING_WIDTH = 1.0


def grid_spacing(d) -> tuple[float, float]:
    """``(dy, dz)`` of the regular grid of ``d``.

    Raises
    ------
    ValueError
        If ``y`` or ``z`` is not evenly spaced (naming the coordinate).
    """
    out = []
    for c in ("y", "z"):
        steps = np.diff(d[c].values)
        if steps.size == 0 or not np.allclose(steps, steps[0], rtol=1e-6):
            raise ValueError(f"coordinate {c!r} is not evenly spaced: no Gaussian smoothing")
        out.append(float(steps[0]))
    return out[0], out[1]


def smoothed(d, names, width: float = SMOOTHING_WIDTH):
    """``d`` with the fields ``names`` smoothed over (y, z) on its own grid by a Gaussian of
    standard deviation ``width`` (:func:`granflow.solver.metrics.gaussian_smooth`)."""
    from granflow.solver.metrics import gaussian_smooth

    spacing = grid_spacing(d)
    return d.assign({n: (("y", "z"), gaussian_smooth(d[n].transpose("y", "z").values, spacing,
                                                      width)) for n in names})
