"""Solver outputs for the catalog: every chute angle of the catalog, every model variant.

``granflow solve`` runs one case; :func:`solve_catalog` runs the ones the catalog lacks (what
``make figures`` calls), with the steady solver on the paper's 20 x 40 grid.  Entry names are
``solver_<variant>_t<tan theta>``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from granflow.catalog import (
    CATALOG_DIR,
    CatalogError,
    add,
    chute_entries,
    chute_fields,
    load_index,
)
from granflow.catalog.naming import number_text
from granflow.io import write_netcdf
from granflow.rheology.parameters import PAPER, from_calibration

#: Variants drawn by Figs. 11-14 and the supplementary panel.
FIGURE_VARIANTS = ("second_order", "mu2_zero", "mu3_zero", "first_order")


def entry_name(variant: str, angle_tan: float) -> str:
    return f"solver_{variant}_t{number_text(angle_tan, 2)}"


def parameter_functions(source: str, root: Path = CATALOG_DIR):
    """``paper``: the paper's f1, f2, f3 (Section 2.3); ``calibration``: the catalog's
    ``calibration_quick`` entry."""
    if source == "paper":
        return PAPER
    if source == "calibration":
        import xarray as xr

        entry = load_index(root)["calibration_quick"]
        return from_calibration(xr.load_dataset(Path(root) / entry.file))
    raise ValueError(f"unknown parameter source {source!r}; choose paper or calibration")


def chute_angles(root: Path = CATALOG_DIR) -> list[float]:
    """tan(theta) of every chute run in the catalog (four decimals), in increasing order."""
    return sorted(round(float(e.params["tan_theta"]), 4) for e in load_index(root).values()
                  if e.kind == "dem_fields" and e.geometry == "inclined_chute")


def solve_case(angle_tan: float, variant: str = "second_order", solver: str = "steady",
               params: str = "paper", root: Path = CATALOG_DIR, **options):
    """Solve one angle of the catalog's chute fields; returns the labelled solver Dataset.

    Raises
    ------
    CatalogError
        If the catalog holds no chute run at ``angle_tan``; the message lists the angles it has.
    """
    from granflow.solver import solve

    angles = chute_angles(root)
    if round(float(angle_tan), 4) not in angles:
        raise CatalogError(f"the catalog at {root} has no chute run at tan(theta) = {angle_tan}; "
                           f"it has {', '.join(f'{a:g}' for a in angles) or 'none'}")
    inputs = chute_fields(root, angles=[angle_tan]).isel(angle=0).load()
    out = solve(inputs, angle_tan, solver=solver, variant=variant,
                params=parameter_functions(params, root), **options)
    dem = dem_entry(angle_tan, root)
    out.attrs.update(parameter_source=params, dem_entry=dem.name, dem_sha256=dem.sha256)
    return out


def dem_entry(angle_tan: float, root: Path = CATALOG_DIR):
    """The chute entry the solver reads at ``angle_tan`` (the one :func:`chute_fields` stacks)."""
    return next(iter(chute_entries(root, angles=[angle_tan]).values()))


def _up_to_date(name: str, angle_tan: float, root: Path) -> bool:
    """A solver entry exists and was computed from the catalog's current DEM fields."""
    import xarray as xr

    index = load_index(root)
    if name not in index:
        return False
    with xr.open_dataset(Path(root) / index[name].file) as ds:
        return ds.attrs.get("dem_sha256") == dem_entry(angle_tan, root).sha256


def register(ds, name: str, root: Path = CATALOG_DIR):
    with tempfile.TemporaryDirectory() as tmp:
        path = write_netcdf(ds, Path(tmp) / f"{name}.nc")
        return add(path, kind="solver", name=name, replace=True, root=root)


def solve_catalog(variants=FIGURE_VARIANTS, missing_only: bool = True, root: Path = CATALOG_DIR,
                  log=print) -> list[str]:
    """Solve and register every (angle, variant) the catalog lacks, or holds from DEM fields
    that have since been replaced; return the entry names."""
    done = []
    for angle in chute_angles(root):
        for variant in variants:
            name = entry_name(variant, angle)
            if missing_only and _up_to_date(name, angle, root):
                continue
            ds = solve_case(angle, variant, root=root)
            register(ds, name, root)
            log(f"[solve] {name}: {float(ds.attrs['wall_time_s']):.1f} s, "
                f"converged {ds.attrs['converged']}")
            done.append(name)
    return done
