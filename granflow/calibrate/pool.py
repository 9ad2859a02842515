"""Pool planar field Datasets into one Dataset of points (docs/DATA_MODEL.md section 3)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import xarray as xr

from granflow.io import json_attr
from granflow.scenes.planar import GEOMETRIES

#: Chute geometries, left out of the f3 fit (Section 2.3.4).
CHUTES = ("vertical_chute", "tilted_chute")
#: Fields the calibration reads from every run.
REQUIRED = ("sigma_xx", "sigma_yy", "sigma_zz", "sigma_xz", "P", "I", "Theta",
            "Theta_xx", "Theta_yy", "L_xz", "L_xz_se")


def _geometry(name: str, ds: xr.Dataset, geometry: Mapping[str, str] | None) -> str:
    geo = (geometry or {}).get(name) or ds.attrs.get("geometry") or ds.attrs.get("scene")
    if geo not in GEOMETRIES:
        raise ValueError(f"run {name!r}: geometry {geo!r} is not one of {tuple(GEOMETRIES)} "
                         "(give it in the run's `geometry` or `scene` attribute or in `geometry=`)")
    return geo


def _valid(name: str, ds: xr.Dataset) -> xr.DataArray:
    if "valid" not in ds:
        raise ValueError(f"run {name!r} has no `valid` mask: time-average it with "
                         "granflow.coarse.time_average, which applies the cuts of Section 2.2.1")
    return ds["valid"].astype(bool)


def _points(name: str, ds: xr.Dataset, geometry: Mapping[str, str] | None) -> xr.Dataset:
    missing = [v for v in REQUIRED if v not in ds]
    if missing:
        raise ValueError(f"run {name!r} lacks the fields {missing}")
    wrong = [v for v in REQUIRED if ds[v].dims != ("z",)]
    if wrong:
        raise ValueError(f"run {name!r}: {wrong} are not time-averaged planar profiles of dims "
                         f"('z',) (found {ds[wrong[0]].dims})")
    sub = ds[list(REQUIRED)].assign(valid=_valid(name, ds))
    n = sub.sizes["z"]
    geo = _geometry(name, ds, geometry)
    return (sub.drop_indexes("z").rename_dims(z="point")
            .assign_coords(run=("point", np.full(n, name, dtype=object)),
                           geometry=("point", np.full(n, geo, dtype=object))))


def pool_planar(runs: Mapping[str, xr.Dataset],
                geometry: Mapping[str, str] | None = None) -> xr.Dataset:
    """Stack the planar runs' profiles into one Dataset along ``point``.

    Parameters
    ----------
    runs : mapping of str to xarray.Dataset
        Run name (catalog entry) to its time-averaged coarse-grained fields, dims ``(z,)``
        (docs/DATA_MODEL.md section 2).  Each needs the fields :data:`REQUIRED` and ``valid``
        (True where a point passes the cuts of Section 2.2.1).
    geometry : mapping of str to str, optional
        Geometry of each run; otherwise the run's ``geometry`` or ``scene`` attribute.

    Returns
    -------
    xarray.Dataset
        dim ``point`` with coordinates ``run``, ``geometry`` and ``z``, the fields :data:`REQUIRED`
        and ``valid``.
    """
    if not runs:
        raise ValueError("no runs to pool")
    pooled = xr.concat([_points(name, ds, geometry) for name, ds in runs.items()], dim="point",
                       coords="different", compat="equals", join="outer",
                       combine_attrs="drop")
    return pooled.assign_coords(point=np.arange(pooled.sizes["point"])).assign_attrs(
        title="granflow pooled planar shear data", runs=json_attr(list(runs)))
