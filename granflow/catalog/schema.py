"""What every catalog file must hold, by kind, and the CF attributes they share."""

from __future__ import annotations

import xarray as xr

GLOBAL_ATTRS = ("Conventions", "title", "history", "source", "references")

REQUIRED = {
    "dem_fields": ("phi", "v_x", "v_y", "v_z", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xz",
                   "P", "Theta", "I", "valid", "phi_se", "v_x_se", "P_se"),
    "dem_snapshot": ("x", "y", "z", "radius", "kind"),
    "calibration": ("p1", "p2"),
    "solver": ("v_x", "v_y", "v_z", "P"),
}


def check_dataset(ds: xr.Dataset, kind: str) -> list[str]:
    """Problems of ``ds`` as a catalog file of ``kind`` (empty list: none).

    Checks the kind's required variables, ``long_name`` and ``units`` on every variable,
    the CF global attributes, and, for DEM fields, dims ``(z)`` or ``(y, z)``.
    """
    problems = [f"missing variable {v!r}" for v in REQUIRED[kind] if v not in ds.variables]
    for name, var in ds.variables.items():
        if name in ds.dims and name not in ds.coords:
            continue
        # every variable is named; numbers also need units (labels and flags are strings)
        needed = ("long_name", "units") if var.dtype.kind in "fiuc" else ("long_name",)
        for att in needed:
            if att not in var.attrs:
                problems.append(f"variable {name!r} has no {att}")
        if var.attrs.get("units") == "d":
            problems.append(f"variable {name!r} has units 'd' (UDUNITS reads day)")
    problems += [f"missing global attribute {a!r}" for a in GLOBAL_ATTRS if a not in ds.attrs]
    if kind == "dem_fields" and "phi" in ds:
        if ds["phi"].dims not in (("z",), ("y", "z")):
            problems.append(f"phi has dims {ds['phi'].dims}, expected (z) or (y, z)")
    if "time" in ds.variables:
        problems.append("a variable is named 'time' (CF tools then expect a calendar)")
    return problems
