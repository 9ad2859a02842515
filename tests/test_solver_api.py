"""The labelled layer: inputs from a chute Dataset, output Dataset, DEM metrics, angles."""

import dataclasses
import json

import numpy as np
import pytest
import xarray as xr

from granflow.io import write_netcdf
from granflow.solver.api import build_problem, chute_bounds, solve_angles, solve_chute
from granflow.solver.problems.synthetic_chute import synthetic_chute
from granflow.solver.settings import SolverSettings

#: A 10 x 20 grid and a regularisation at which the synthetic chute converges in seconds.
SETTINGS = SolverSettings(ny=10, nz=20, gdot_reg=1e-2)


@pytest.fixture(scope="module")
def inputs():
    return synthetic_chute(0.6)


@pytest.fixture(scope="module")
def result(inputs):
    return solve_chute(inputs, 0.6, SETTINGS)


def test_domain_as_in_the_paper(inputs):
    z_min, z_max = chute_bounds(inputs)
    assert z_min == pytest.approx(5.49)
    assert z_max == pytest.approx(24.25)
    with pytest.raises(ValueError, match="lowest mobile"):
        chute_bounds(inputs.drop_attrs())


def test_output_dataset(result, tmp_path):
    ds = result
    for name in ("v_x", "v_y", "v_z", "P", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xy",
                 "sigma_xz", "sigma_yz", "I", "gdot", "mu1", "mu2", "mu3", "rho", "Theta"):
        assert ds[name].dims == ("y", "z"), name
        assert ds[name].attrs["units"] != "d" and ds[name].attrs["long_name"]
        assert np.all(np.isfinite(ds[name]))
    assert ds.attrs["variant"] == "second_order" and ds.attrs["solver"] == "steady"
    assert ds.attrs["converged"] == 1 and ds.attrs["gdot_reg"] == 1e-2
    assert json.loads(ds.attrs["grid"])["ny"] == 10
    assert np.all(np.diff(ds["history_gdot_reg"].values) <= 0)  # continuation goes down
    assert json.loads(ds.attrs["force_balance"])["relative_imbalance"] < 1e-8
    # pressure is minus a third of the trace of the stress
    trace = ds.sigma_xx + ds.sigma_yy + ds.sigma_zz
    assert np.allclose(-trace / 3, ds.P, atol=1e-12)
    metrics = json.loads(ds.attrs["dem_metrics"])
    assert set(metrics) >= {"vx_rel_l2_flowing", "transverse_rel_l2", "pressure_max_rel_bottom",
                            "vortex_centre_distance"}
    write_netcdf(ds, tmp_path / "sol.nc")
    back = xr.open_dataset(tmp_path / "sol.nc")
    assert np.allclose(back.v_x, ds.v_x)


def test_metrics_vanish_against_itself(result, inputs):
    """A 'DEM' made of the solution itself on another grid gives (nearly) zero errors."""
    from scipy.interpolate import RegularGridInterpolator

    y = np.linspace(0.0, 10.0, 41)
    z = np.linspace(5.0, 25.0, 81)
    pts = np.stack(np.meshgrid(y, z, indexing="ij"), axis=-1)
    fake = {k: (("y", "z"), RegularGridInterpolator((result.y.values, result.z.values),
                                                     result[k].values, bounds_error=False,
                                                     fill_value=None)(pts))
            for k in ("v_x", "v_y", "v_z", "P")}
    dem = inputs.interp(y=y, z=z).drop_vars(list(fake)).assign(fake)
    dem.attrs = inputs.attrs
    ds = solve_chute(dem, 0.6, dataclasses.replace(SETTINGS, z_min=5.49, z_max=24.25))
    m = json.loads(ds.attrs["dem_metrics"])
    assert m["vx_rel_l2_flowing"] < 0.05
    assert m["pressure_max_rel_bottom"] < 0.02
    assert m["vortex_centre_distance"] < 1.5


def test_inputs_on_any_grid(inputs, result):
    """Inputs on a coarser half-chute grid give the same solution to interpolation accuracy."""
    coarse = inputs.sel(y=slice(0, None)).isel(y=slice(None, None, 2))
    ds = solve_chute(coarse, 0.6, SETTINGS)
    assert float(abs(ds.v_x - result.v_x).max() / result.v_x.max()) < 0.02


def test_variants_and_angles(inputs):
    first = build_problem(inputs, 0.6, SolverSettings(variant="first_order", ny=10, nz=20))
    assert first.law.variant == "first_order"
    with pytest.raises(ValueError, match="unknown variant"):
        build_problem(inputs, 0.6, SolverSettings(variant="third_order"))
    both = solve_angles({0.55: synthetic_chute(0.55), 0.6: inputs},
                        SolverSettings(ny=6, nz=12, gdot_reg=0.1))
    assert both.sizes["angle"] == 2 and both.v_x.dims == ("angle", "y", "z")
    assert both.height.dims == ("angle", "z") or both.height.dims == ("z",)
    assert float(both.v_x.sel(angle=0.6).max()) > float(both.v_x.sel(angle=0.55).max())


def test_interior_pressure_error_leaves_out_the_wall_cut():
    """Against plain numpy: the interior pressure errors use only the cells outside the cut."""
    from granflow.solver.metrics import error_metrics

    rng = np.random.default_rng(4)
    ny, nz = 6, 10
    dem = {k: rng.uniform(0.1, 1.0, (ny, nz)) for k in ("v_x", "v_y", "v_z", "rho")}
    dem["P"] = np.linspace(10.0, 1.0, nz)[None, :] * np.ones((ny, 1))
    sol = {k: v.copy() for k, v in dem.items()}
    sol["P"] = dem["P"] + np.where(np.arange(nz) < 3, 5.0, 0.1)[None, :]   # big error near base
    interior = np.arange(nz)[None, :] * np.ones((ny, 1), bool) >= 3
    m = error_metrics(sol, dem, np.arange(ny) + 0.5, np.arange(nz) + 0.5, 1.0, interior=interior)
    assert m["pressure_max_rel_bottom"] == pytest.approx(5.0 / 10.0)
    assert m["pressure_max_rel_bottom_interior"] == pytest.approx(0.1 / 10.0)
    assert m["pressure_rms_rel_bottom_interior"] == pytest.approx(0.1 / 10.0)
    assert "pressure_max_rel_bottom_interior" not in error_metrics(
        sol, dem, np.arange(ny) + 0.5, np.arange(nz) + 0.5, 1.0)


def test_dem_metrics_interior_follows_the_inputs_wall_mask(inputs):
    """With the coarse-graining's mask_wall in the inputs, the interior pressure errors cover
    exactly the solver cells whose centres lie beyond it (here: z > 8 d); without a mask there
    are none, and a mask that cuts nothing gives the full-domain errors."""
    from granflow.solver.api import _sampler

    def metrics(ds_in):
        return json.loads(solve_chute(ds_in, 0.6, SETTINGS).attrs["dem_metrics"])

    step = (inputs["z"] < 8.0).broadcast_like(inputs["phi"])
    m = metrics(inputs.assign(mask_wall=step))
    ds = solve_chute(inputs, 0.6, SETTINGS)
    Y, Z = np.meshgrid(ds.y.values, ds.z.values, indexing="ij")
    dp = np.abs(ds["P"].values - _sampler(inputs, "P", True)(Y, Z))
    p_bottom = m["bottom_pressure_dem"]
    assert m["pressure_max_rel_bottom_interior"] == pytest.approx(dp[Z > 8.0].max() / p_bottom,
                                                                  rel=1e-9)
    assert "pressure_max_rel_bottom_interior" not in json.loads(ds.attrs["dem_metrics"])
    none_cut = metrics(inputs.assign(mask_wall=xr.zeros_like(step)))
    assert none_cut["pressure_max_rel_bottom_interior"] == pytest.approx(
        none_cut["pressure_max_rel_bottom"], rel=1e-12)


@pytest.mark.parametrize("kwargs, culprit", [
    ({"angle_tan": 0.0}, "angle_tan"),                     # once: ZeroDivisionError after solving
    ({"angle_tan": -0.6}, "angle_tan"),                    # once: a "converged" uphill flow
    ({"angle_tan": 0.5}, r"inputs are for tan\(theta\) = 0.6"),
    ({"gdot_reg": float("nan")}, "gdot_reg"),              # once: cannot convert float NaN
    ({"gdot_reg": -1e-3}, "gdot_reg"),
    ({"y_max": 15.0}, "y_max = 15.0"),                     # once: SciPy's out-of-bounds error
    ({"z_max": 40.0}, "z_max = 40.0"),
    ({"ny": 10.5}, "ny must be a whole number"),           # once: a TypeError
    ({"variant": "newtonian", "law_options": {"eta": -1.0}}, "eta"),
])
def test_bad_solver_requests_are_refused_by_name(inputs, kwargs, culprit):
    request = {"angle_tan": 0.6, "ny": 10, "nz": 20, **kwargs}
    angle_tan = request.pop("angle_tan")
    with pytest.raises(ValueError, match=culprit):
        build_problem(inputs, angle_tan, SolverSettings(**request))


def test_the_inputs_angle_comes_from_the_catalog_coordinate_or_the_run(inputs):
    from granflow.solver.api import inputs_angle

    assert inputs_angle(inputs) == 0.6
    run = inputs.drop_attrs().assign_attrs(scene_params=json.dumps({"tan_theta": 0.55}))
    assert inputs_angle(run) == 0.55
    assert inputs_angle(run.assign_coords(angle=0.5)) == 0.5
    assert inputs_angle(inputs.drop_attrs()) is None
    # inputs that do not say which angle they are for are solved at the angle asked for
    assert build_problem(inputs.drop_attrs().assign_attrs(z_lowest_mobile=3.49), 0.5,
                         SolverSettings(ny=4, nz=6)).gravity[0] == pytest.approx(0.5 / np.hypot(1.0, 0.5))
