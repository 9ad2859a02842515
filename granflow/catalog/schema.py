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

#: The dims of each kind's required variables (one of these layouts, the same for all of them)
#: and every dim a file of the kind may have (``None``: any).
DIMS = {
    "dem_fields": ((("z",), ("y", "z")), ("y", "z")),
    "dem_snapshot": ((("particle",),), ("particle",)),
    "calibration": (((),), None),
    "solver": ((("y", "z"), ("y", "zeta")), ("y", "z", "zeta", "iteration")),
}
#: What a solver file under a free surface (on ``(y, zeta)``, :mod:`granflow.solver.api`) holds
#: beyond the fields, by dims: the surface, the cells' heights and the reference rectangle.
FREE_SURFACE = {"h": ("y",), "z": ("y", "zeta"), "z_min": (), "z_max": ()}


def check_dataset(ds: xr.Dataset, kind: str) -> list[str]:
    """Problems of ``ds`` as a catalog file of ``kind`` (empty list: none).

    Checks the kind's required variables and their dims (:data:`DIMS`: a per-frame or
    per-particle file is not time-averaged fields, a trajectory is not a snapshot; a solver
    file on ``(y, zeta)`` also holds :data:`FREE_SURFACE`), ``long_name``
    and ``units`` on every variable, and the CF global attributes.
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
    problems += _dim_problems(ds, kind)
    if kind == "solver" and "zeta" in ds.dims:
        problems += [f"a free-surface solver file needs {v!r} on {dims}" for v, dims in
                     FREE_SURFACE.items() if v not in ds.variables or ds[v].dims != dims]
    if "time" in ds.variables:
        problems.append("a variable is named 'time' (CF tools then expect a calendar)")
    return problems


def _dim_problems(ds: xr.Dataset, kind: str) -> list[str]:
    layouts, allowed = DIMS[kind]
    problems = []
    found = {v: ds[v].dims for v in REQUIRED[kind] if v in ds.variables}
    wrong = {v: d for v, d in found.items() if d not in layouts}
    if wrong:
        problems.append(f"variables {sorted(wrong)} have dims {sorted(set(wrong.values()))}; "
                        f"a {kind} file's have one of {list(layouts)}")
    elif len(set(found.values())) > 1:
        problems.append(f"variables {sorted(found)} differ in dims {sorted(set(found.values()))}")
    if allowed is not None:
        extra = [f"{d!r} ({n})" for d, n in ds.sizes.items() if d not in allowed]
        if extra:
            problems.append(f"dims {', '.join(extra)} are not {kind} dims {allowed}")
    return problems
