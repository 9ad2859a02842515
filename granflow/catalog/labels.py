"""Read-time labels: what an entry's Dataset carries beyond its file, so that plain xarray
stacks entries (``xr.concat(chutes, dim="angle")``) without granflow.

- DEM entries (fields, snapshots): scalar coordinates ``geometry``, ``scale`` and every run
  parameter of the index; a chute's ``tan_theta`` is its ``angle``.
- Solver entries: scalar ``angle`` and ``variant``; the history's rows on an ``iteration``
  coordinate; heights on a normalised ``zeta`` (the same cell centres at every angle), with the
  domain's ``z_min``, ``z_max`` and the cells' ``z`` as data.  A free-surface solution's file is
  already on ``(y, zeta)`` (``zeta`` normalised by the local depth ``h(y) - z_min``), with
  ``z (y, zeta)``, ``z_min`` and ``z_max`` of its own: only ``z`` becomes data.

The files are not changed: the labels are built from the index and the files' own grids.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granflow.catalog.index import CatalogError, Entry

CHUTE = "inclined_chute"
ANGLE_ATTRS = {"long_name": "tangent of the chute inclination", "units": "1"}
_REDUCED = "reduced units (d = rho_s = G = 1)"
#: Long names and units of the run parameters' coordinates.
PARAM_ATTRS = {
    "V_wall": {"long_name": "top-wall velocity in x", "units": "1", "comment": _REDUCED},
    "P_wall": {"long_name": "pressure the top wall holds", "units": "1", "comment": _REDUCED},
    "G": {"long_name": "gravity magnitude", "units": "1", "comment": _REDUCED},
    "theta_deg": {"long_name": "wall inclination that sets gravity's direction",
                  "units": "degree"},
    "G_concave": {"long_name": "strength of the concave body force", "units": "1",
                  "comment": _REDUCED},
    "seed": {"long_name": "seed of the particle insertion and diameters (the realisation)"},
}


def run_labels(entry: Entry) -> dict[str, xr.Variable]:
    """Scalar coordinates of a DEM entry: geometry, scale and run parameters (chute: ``angle``)."""
    labels = {"geometry": xr.Variable((), entry.geometry, {"long_name": "flow geometry"})}
    if entry.scale:
        labels["scale"] = xr.Variable((), entry.scale, {"long_name": "granflow scene scale"})
    for key, value in entry.params.items():
        if entry.geometry == CHUTE and key == "tan_theta":
            labels["angle"] = xr.Variable((), float(value), ANGLE_ATTRS)
        else:
            attrs = PARAM_ATTRS.get(key, {"long_name": f"run parameter {key}", "units": "1"})
            labels[key] = xr.Variable((), int(value) if key == "seed" else float(value), attrs)
    return labels


def label(ds: xr.Dataset, entry: Entry) -> xr.Dataset:
    """``ds``, the file of ``entry``, with the labels of its kind (see the module docstring)."""
    if entry.kind == "solver":
        return _solver_layout(ds, entry)
    if not entry.geometry:
        return ds
    labels = run_labels(entry)
    clash = sorted(set(labels) & set(ds.variables))
    if clash:
        raise CatalogError(f"catalog entry {entry.name!r}: its file has variables {clash}, the "
                           "names of its run labels")
    return ds.assign_coords(labels)


def _solver_layout(ds: xr.Dataset, entry: Entry) -> xr.Dataset:
    if "angle_tan" not in ds.attrs:
        raise CatalogError(f"catalog entry {entry.name!r}: the solver file has no angle_tan")
    out = ds.reset_coords("z") if "zeta" in ds.dims else _normalised_heights(ds, entry)
    coords = {"angle": xr.Variable((), float(ds.attrs["angle_tan"]), ANGLE_ATTRS),
              "variant": xr.Variable((), str(ds.attrs.get("variant", "")),
                                     {"long_name": "model variant of the solver"})}
    if "iteration" in out.dims and "iteration" not in out.coords:
        coords["iteration"] = ("iteration", np.arange(out.sizes["iteration"]),
                               {"long_name": "row of the solver history (every continuation "
                                             "level's iterations in order)", "units": "1"})
    return out.assign_coords(coords)


def _normalised_heights(ds: xr.Dataset, entry: Entry) -> xr.Dataset:
    """A flat-top solution on ``(y, zeta)``, its cells' ``z`` and the domain's bounds as data."""
    z = np.asarray(ds["z"].values, dtype=float)
    nz = z.size
    hz = (z[-1] - z[0]) / (nz - 1) if nz > 1 else np.nan
    if nz > 1 and not np.allclose(np.diff(z), hz, rtol=1e-9, atol=0.0):
        raise CatalogError(f"catalog entry {entry.name!r}: its z cells are not uniform")
    z_min, z_max = z[0] - 0.5 * hz, z[-1] + 0.5 * hz
    zeta = (np.arange(nz) + 0.5) / nz  # from the cell index: bit-equal at every angle
    zeta_attrs = {"long_name": "(z - z_min) / (z_max - z_min) of cell centres", "units": "1"}
    out = ds.assign_coords(zeta=("z", zeta, zeta_attrs)).swap_dims(z="zeta").reset_coords("z")
    out["z_min"] = xr.Variable((), z_min, {"long_name": "height of the solver domain's base",
                                           "units": "1", "comment": _REDUCED})
    out["z_max"] = xr.Variable((), z_max, {"long_name": "height of the solver domain's top",
                                           "units": "1", "comment": _REDUCED})
    return out
