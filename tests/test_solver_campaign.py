"""Solver entries for the catalog (what ``make figures`` computes), on SYNTHETIC chute fields."""

import json

import numpy as np
import xarray as xr
from figure_fixtures import RUN_ATTRS, _label

from granflow import catalog
from granflow.io import cf_global_attrs, write_netcdf
from granflow.solver.problems.synthetic_chute import synthetic_chute
from granflow.workflow import solve_catalog
from granflow.workflow import solver_entry_name as entry_name


def add_synthetic_chute(root, tmp, angle, scale=1.0):
    dem = synthetic_chute(angle)
    dem["v_x"] = dem["v_x"] * scale
    shape = (dem.sizes["y"], dem.sizes["z"])
    extra = {"valid": np.ones(shape, bool), "phi_se": np.zeros(shape), "v_x_se": np.zeros(shape),
             "P_se": np.zeros(shape), "I": np.full(shape, np.nan)}
    dem = dem.assign({k: (("y", "z"), v) for k, v in extra.items() if k not in dem})
    dem.attrs.update(cf_global_attrs("SYNTHETIC chute fields", "tests", "synthetic"),
                     scene="inclined_chute", scene_params=json.dumps({"tan_theta": angle}),
                     **RUN_ATTRS)
    return catalog.add(write_netcdf(_label(dem), tmp / f"dem{scale}.nc"), replace=True, root=root)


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
