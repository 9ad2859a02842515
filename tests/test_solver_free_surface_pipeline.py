"""The free-surface mode through the pipeline (SYNTHETIC chute inputs, not DEM data):
``solve_chute(..., SolverSettings(top='free_surface'))``, its self-describing Dataset on
``(y, zeta)``, the catalog schema and a round trip through the catalog, the entry names and the
command line's refusals."""

import dataclasses
import json

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from granflow import catalog
from granflow.catalog import CatalogError
from granflow.catalog.schema import check_dataset
from granflow.cli import main
from granflow.io import write_netcdf
from granflow.solver.api import build_problem, free_surface_problem, initial_state, solve_chute
from granflow.solver.problems.synthetic_chute import synthetic_chute
from granflow.solver.settings import SolverSettings
from granflow.solver.steady import solve_steady
from granflow.workflow import solver_entry_name

FREE = SolverSettings(ny=8, nz=16, gdot_reg=0.1, top="free_surface")


@pytest.fixture(scope="module")
def second_order():
    """The second-order law under a free surface on the synthetic chute (bulged phi)."""
    return solve_chute(synthetic_chute(0.6), 0.6, FREE)


def test_newtonian_pipeline_surface_stays_flat_with_the_traction_free_flat_top_flow():
    """No normal-stress differences and phi uniform in y (dH = 0): the surface found from the
    DEM-traction start is flat and the flow is the flat-top solver's under a zero traction,
    solved on the rectangle without any mapping."""
    inputs = synthetic_chute(0.6, dH=0.0)
    settings = dataclasses.replace(FREE, variant="newtonian", law_options={"eta": 5.0})
    ds = solve_chute(inputs, 0.6, settings)
    prob = build_problem(inputs, 0.6, settings)
    zero_top = dataclasses.replace(prob, traction=np.zeros_like(prob.traction))
    flat, _ = solve_steady(zero_top, initial_state(zero_top))
    g = prob.grid
    assert np.max(np.abs(ds["h"].values - g.z_max)) < 1e-10
    np.testing.assert_allclose(ds["z"].values, np.broadcast_to(g.z, g.shape), rtol=0, atol=1e-9)
    for i, k in enumerate(("v_x", "v_y", "v_z", "P")):
        scale = np.max(np.abs(flat[0 if i < 3 else 3]))
        assert np.max(np.abs(ds[k].values - flat[i])) < 1e-8 * scale, k


def test_dataset_describes_its_surface_and_mapped_heights(second_order):
    ds, g = second_order, json.loads(second_order.attrs["grid"])
    assert ds["v_x"].dims == ("y", "zeta") and ds["h"].dims == ("y",)
    assert ds["z"].dims == ("y", "zeta") and "z" in ds.coords
    assert ds.attrs["top"] == "free_surface"
    np.testing.assert_array_equal(ds["zeta"].values, (np.arange(g["nz"]) + 0.5) / g["nz"])
    # z = z_min + zeta (h - z_min) at every cell centre, the surface really curved
    z_min = float(ds["z_min"])
    expected = z_min + ds["zeta"] * (ds["h"] - z_min)
    np.testing.assert_allclose(ds["z"], expected.transpose("y", "zeta"), rtol=1e-13)
    assert float(ds["h"][0] - ds["h"][-1]) > 0.05  # N2 < 0: up at the centre
    # mass of the cross-section: the rho-weighted depth of the reference rectangle
    hy = g["y_max"] / g["ny"]
    depth = (ds["h"] - z_min) / g["nz"]
    reference = float((ds["rho"] * (g["z_max"] - z_min) / g["nz"]).sum()) * hy
    assert float((ds["rho"] * depth).sum()) * hy == pytest.approx(reference, rel=1e-12)
    assert np.allclose(-(ds.sigma_xx + ds.sigma_yy + ds.sigma_zz) / 3, ds.P, atol=1e-12)
    assert json.loads(ds.attrs["force_balance"])["relative_imbalance"] < 1e-8
    assert json.loads(ds.attrs["force_balance"])["top"] == 0.0
    assert check_dataset(ds, "solver") == []
    centre = json.loads(ds.attrs["dem_metrics"])["vortex_centre_solver"]
    assert any(np.isclose(centre[1], ds["z"].sel(y=centre[0]).values, rtol=0, atol=1e-12))
    assert "'h'" in " ".join(check_dataset(ds.drop_vars("h"), "solver"))


def test_catalog_round_trip_keeps_the_surface_and_stacks_with_flat_entries(second_order,
                                                                           root, tmp_path):
    flat = solve_chute(synthetic_chute(0.6), 0.6, dataclasses.replace(FREE, top="traction"))
    names = {}
    for top, ds in (("free_surface", second_order), ("traction", flat)):
        names[top] = solver_entry_name("second_order", 0.6, "calibration", top)
        write_netcdf(ds, tmp_path / f"{top}.nc")
        catalog.add(tmp_path / f"{top}.nc", kind="solver", name=names[top], root=root)
    assert names == {"free_surface": "solver_free_surface_second_order_t0.60",
                     "traction": "solver_second_order_t0.60"}
    back = catalog.open_entry(names["free_surface"], root, verify=True).load()
    level = catalog.open_entry(names["traction"], root).load()
    for k in ("v_x", "v_y", "v_z", "P", "h"):
        np.testing.assert_array_equal(back[k].values, second_order[k].values)
    np.testing.assert_array_equal(back["z"].values, second_order["z"].values)
    np.testing.assert_array_equal(back["zeta"].values, level["zeta"].values)
    assert float(back["angle"]) == 0.6 and back["variant"].item() == "second_order"
    assert float(back["z_min"]) == float(level["z_min"])
    both = xr.concat([back.reset_coords(["angle", "variant"], drop=True).expand_dims(top=[1]),
                      level.reset_coords(["angle", "variant"], drop=True).expand_dims(top=[0])],
                     dim="top", join="outer", data_vars="all")
    assert both["v_x"].dims == ("top", "y", "zeta")


def test_free_surface_refusals(root):
    inputs = synthetic_chute(0.6)
    with pytest.raises(ValueError, match="top must be one of"):
        build_problem(inputs, 0.6, dataclasses.replace(FREE, top="lid"))
    with pytest.raises(ValueError, match="projection"):
        build_problem(inputs, 0.6, dataclasses.replace(FREE, solver="projection"))
    with pytest.raises(ValueError, match="unknown top"):
        solver_entry_name("second_order", 0.6, "calibration", "lid")
    res = CliRunner().invoke(main, ["solve", "--angle", "0.6", "--solver", "projection",
                                    "--top", "free_surface"])
    assert res.exit_code == 2 and "--solver steady" in res.output
    prob = free_surface_problem(build_problem(inputs, 0.6, FREE))
    assert prob.free_surface and np.all(prob.traction == 0.0)
    bad = xr.Dataset({v: (("y", "zeta", "frame"), np.zeros((2, 3, 1)), {"long_name": v,
                                                                        "units": "1"})
                      for v in ("v_x", "v_y", "v_z", "P")})
    bad.to_netcdf(root.parent / "bad.nc")
    with pytest.raises(CatalogError, match="'frame'"):
        catalog.add(root.parent / "bad.nc", kind="solver", name="bad", root=root)


def test_solve_command_registers_a_free_surface_entry_the_flat_views_skip(tmp_path,
                                                                           catalog_at_root):
    """``granflow solve --top free_surface --register`` on the committed catalog's DEM fields
    (added to a scratch catalog): the entry is named for its top, records its inputs, and the
    figures' solver view reads it only when asked for that top."""
    import sys
    from pathlib import Path

    out = tmp_path / "fs.nc"
    res = CliRunner().invoke(main, ["solve", "--angle", "0.6", "--top", "free_surface",
                                    "--ny", "10", "--nz", "20", "--out", str(out), "--register"])
    assert res.exit_code == 0, res.output
    name = "solver_free_surface_second_order_t0.60"
    assert f"registered {name}" in res.output
    ds = catalog.open_entry(name, catalog_at_root, verify=True).load()
    assert ds.attrs["top"] == "free_surface" and ds.attrs["parameter_source"] == "calibration"
    assert ds.attrs["dem_entry"].startswith("inclined_chute_t0.60")
    assert float(ds["h"][0] - ds["h"][-1]) > 0.0
    figures = str(Path(__file__).resolve().parent.parent / "paper_figures")
    if figures not in sys.path:
        sys.path.insert(0, figures)
    import data

    assert data.solver_entries(catalog_at_root) == {}
    assert list(data.solver_entries(catalog_at_root, top="free_surface")) == [("second_order",
                                                                               0.6)]
