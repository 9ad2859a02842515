"""Solver entries for the catalog (what ``make figures`` computes), on SYNTHETIC chute fields."""


import xarray as xr
from datasets import solver_chute_entry

from granflow import catalog
from granflow.io import write_netcdf
from granflow.workflow import solve_catalog
from granflow.workflow import solver_entry_name as entry_name


def add_synthetic_chute(root, tmp, angle, scale=1.0):
    path = write_netcdf(solver_chute_entry(angle, scale), tmp / f"dem{scale}.nc")
    return catalog.add(path, replace=True, root=root)


def test_missing_solver_entries_are_computed_once_and_redone_when_dem_changes(root, tmp_path):
    add_synthetic_chute(root, tmp_path, 0.60)
    variants = ("second_order", "first_order")
    done = solve_catalog(variants, root=root, log=lambda *_: None)
    assert done == [entry_name(v, 0.60) for v in variants]
    assert catalog.verify(root) == []
    dem = catalog.load_index(root)["inclined_chute_t0.60"]
    for v in variants:
        ds = xr.load_dataset(root / catalog.load_index(root)[entry_name(v, 0.60)].file)
        assert ds.attrs["variant"] == v and ds.attrs["dem_sha256"] == dem.sha256
        assert ds.attrs["converged"] == 1
    assert solve_catalog(variants, root=root, log=lambda *_: None) == []  # nothing to do
    add_synthetic_chute(root, tmp_path, 0.60, scale=1.01)  # new DEM fields for that angle
    assert solve_catalog(variants, root=root, log=lambda *_: None) == done
