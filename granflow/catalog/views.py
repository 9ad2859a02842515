"""Labelled views of the catalog: the whole tree, pooled planar runs, the chute on (angle, y, z)."""

from __future__ import annotations

import builtins
from pathlib import Path

import xarray as xr

from granflow.catalog.index import CATALOG_DIR, CatalogError, load_index

CHUTE = "inclined_chute"


def _open(root: Path, entry) -> xr.Dataset:
    return xr.open_dataset(root / entry.file, chunks={})


def open(root: Path = CATALOG_DIR) -> xr.DataTree:  # noqa: A001 - the catalog's verb
    """The whole catalog as a DataTree ``/<kind>/<name>``, every variable dask-backed."""
    root = Path(root)
    tree = {f"{e.kind}/{name}": _open(root, e) for name, e in load_index(root).items()}
    return xr.DataTree.from_dict(tree)


def planar_fields(root: Path = CATALOG_DIR, scale: str | None = None) -> dict[str, xr.Dataset]:
    """Time-averaged planar DEM fields by entry name (lazy), optionally of one scale."""
    root = Path(root)
    return {name: _open(root, e) for name, e in load_index(root).items()
            if e.kind == "dem_fields" and e.geometry != CHUTE and (scale is None or e.scale == scale)}


def pooled_planar(root: Path = CATALOG_DIR, scale: str | None = None) -> xr.Dataset:
    """Every planar run pooled along ``point`` with ``geometry`` and ``run`` coordinates
    (:func:`granflow.calibrate.pool_planar`)."""
    from granflow.calibrate import pool_planar

    runs = planar_fields(root, scale)
    if not runs:
        raise CatalogError(f"the catalog at {root} has no planar DEM fields")
    return pool_planar({k: v.load() for k, v in runs.items()})


def chute_fields(root: Path = CATALOG_DIR, angles=None) -> xr.Dataset:
    """Chute fields stacked on ``angle`` (tan theta), dims ``(angle, y, z)``."""
    root = Path(root)
    found = {}
    for e in load_index(root).values():
        if e.kind == "dem_fields" and e.geometry == CHUTE:
            found[round(float(e.params["tan_theta"]), 4)] = _open(root, e)
    wanted = sorted(found) if angles is None else [round(float(a), 4) for a in angles]
    missing = [a for a in wanted if a not in found]
    if missing or not wanted:
        raise CatalogError(f"no chute fields for tan(theta) = {missing or 'any'} in {root}")
    ds = xr.concat([found[a] for a in wanted], dim="angle", combine_attrs="drop_conflicts")
    ds.coords["angle"] = ("angle", builtins.list(wanted),
                          {"long_name": "tangent of the chute inclination", "units": "1"})
    return ds
