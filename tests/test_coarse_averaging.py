"""Time averaging and its standard errors on synthetic AR(1) series, derived fields on analytic
velocity fields, and the cut masks."""

import json

import numpy as np
import pytest
import xarray as xr

from granflow.coarse import flow_state_fields, time_average
from granflow.coarse.averaging import shear_mask, wall_mask


def ar1(rng, rho, n, m):
    """``m`` independent AR(1) series of length ``n`` with unit innovations (synthetic)."""
    x = np.empty((n, m))
    x[0] = rng.normal(size=m) / np.sqrt(1 - rho**2)
    e = rng.normal(size=(n, m))
    for t in range(1, n):
        x[t] = rho * x[t - 1] + e[t]
    return x


def ar1_standard_error(rho, n):
    """Large-n standard error of the mean of AR(1): sqrt(var/n * (1 + rho)/(1 - rho))."""
    return np.sqrt(1.0 / (1 - rho**2) / n * (1 + rho) / (1 - rho))


def _per_frame(rng, n_frames=2048, nz=40, rho=0.8):
    z = np.linspace(0, 10, nz)
    noise = ar1(rng, rho, n_frames, nz) * 0.01
    ds = xr.Dataset(
        {"phi": (("frame", "z"), 0.6 + noise), "d_bar": (("frame", "z"), 1.0 + 0 * noise)},
        coords={"frame": np.arange(n_frames), "z": z, "sim_time": ("frame", 0.1 * np.arange(n_frames))},
        attrs={"coarse_graining": json.dumps({"rho_s": 1.0})})
    return ds.assign(wall_surface_bottom=("frame", np.full(n_frames, 1.0)))


def test_time_average_standard_error_matches_ar1(rng):
    ds = _per_frame(rng)
    out = time_average(ds, n_blocks=64)
    np.testing.assert_allclose(out.phi, ds.phi.mean("frame"))
    assert float(out.phi_se.mean()) == pytest.approx(0.01 * ar1_standard_error(0.8, 2048), rel=0.15)
    params = json.loads(out.attrs["time_averaging"])
    assert params["block_frames"] == 32 and params["n_frames"] == 2048
    assert params["averaging_time"] == pytest.approx(204.7)
    np.testing.assert_array_equal(out.mask_wall, out.z < 4.0)


def test_time_average_error_with_correlation_longer_than_a_block(rng):
    """Frames correlated over 128 frames (rho = exp(-1/128)), 32 blocks of 128 frames: the mean
    error is within 15 % of the exact one, most points are flagged resolved, and a drifting field
    (a random walk in every point) is flagged unresolved; the estimator is recorded."""
    n, nz, rho = 4096, 200, np.exp(-1 / 128)
    ds = _per_frame(rng, n_frames=n, nz=nz, rho=rho)
    walk = rng.normal(size=(n, nz)).cumsum(axis=0)
    out = time_average(ds.assign(d_bar=(("frame", "z"), 1.0 + 0.01 * walk)), n_blocks=32)
    k = np.arange(1, n)
    exact = 0.01 * np.sqrt(1 / (1 - rho**2) / n * (1 + 2 * np.sum((1 - k / n) * rho**k)))
    assert float(out.phi_se.mean()) == pytest.approx(exact, rel=0.15)
    assert 0.5 < float(out.phi_se_resolved.mean()) and float(out.d_bar_se_resolved.mean()) < 0.1
    assert out.phi_se_resolved.dtype == bool and out.phi_se_resolved.attrs["long_name"]
    params = json.loads(out.attrs["time_averaging"])
    assert "Wolff" in params["se_method"] and params["se_min_independent"] == 10


def _fields(v_x, v_y, v_z, coords, dims, P=2.0):
    ones = xr.DataArray(np.ones(v_x.shape), coords=coords, dims=dims)
    ds = xr.Dataset({"v_x": (dims, v_x), "v_y": (dims, v_y), "v_z": (dims, v_z)}, coords=coords)
    ds = ds.assign(d_bar=ones, **{f"sigma_{c}": -P * ones if c[0] == c[1] else 0 * ones
                                  for c in ("xx", "yy", "zz", "xy", "xz", "yz")})
    return ds.assign(**{f"T_{c}": 0.01 * ones * (c[0] == c[1]) for c in ("xx", "yy", "zz", "xy", "xz", "yz")})


def test_flow_state_fields_of_planar_shear():
    z = np.linspace(0, 5, 21)
    ds = _fields(0.3 * z + 0.1 * z**2, 0 * z, 0 * z, {"z": z}, ("z",))
    ds.v_x.attrs["long_name"] = "velocity x"
    d = flow_state_fields(ds, rho_s=1.0)
    assert d.gdot.dims == ("z",) and (d.z == z).all()
    assert not d.gdot.attrs and not d.L_xz.attrs     # metadata is the labelling layer's
    np.testing.assert_allclose(d.L_xz, 0.3 + 0.2 * z, rtol=1e-12)
    np.testing.assert_allclose(d.gdot, 0.3 + 0.2 * z, rtol=1e-12)
    np.testing.assert_allclose(d.P, 2.0)
    np.testing.assert_allclose(d.T, 0.01)
    np.testing.assert_allclose(d.Theta, 0.005)
    np.testing.assert_allclose(d.I, (0.3 + 0.2 * z) / np.sqrt(2.0), rtol=1e-12)
    assert {k for k in d if k.startswith("L_")} == {"L_xz", "L_yz", "L_zz"}


def test_flow_state_fields_of_chute_cross_section():
    y, z = np.linspace(-3, 3, 13), np.linspace(3, 9, 11)
    Y, Z = np.meshgrid(y, z, indexing="ij")
    ds = _fields(0.2 * Y + 0.5 * Z, 0.1 * Z, -0.1 * Y, {"y": y, "z": z}, ("y", "z"))
    d = flow_state_fields(ds, rho_s=1.0)
    np.testing.assert_allclose(d.L_xy, 0.2)
    np.testing.assert_allclose(d.L_yz, 0.1)
    np.testing.assert_allclose(d.L_zy, -0.1)
    # D_xy = 0.1, D_xz = 0.25, D_yz = 0: gdot = sqrt(2 * 2 * (0.1^2 + 0.25^2))
    np.testing.assert_allclose(d.gdot, np.sqrt(4 * (0.1**2 + 0.25**2)), rtol=1e-12)


def test_masks():
    gdot = np.array([0.0, 0.005, 0.02, np.nan])
    np.testing.assert_array_equal(shear_mask(gdot, 100.0), [True, True, False, True])
    z = np.arange(0.0, 12.0)
    np.testing.assert_array_equal(wall_mask(z, 1.0, 10.0), (z < 4.0) | (z > 7.0))
    np.testing.assert_array_equal(wall_mask(z, np.nan, np.nan), np.zeros(12, bool))


def test_antisymmetry_summary_against_known_distributions():
    """sigma_a drawn as N(0, se^2) gives rms z near 1 and few points beyond 3 se; a sigma_a of 10
    standard errors gives all of them (synthetic fields, not DEM)."""
    from granflow.coarse.averaging import antisymmetry_summary

    rng = np.random.default_rng(7)
    n = 20_000
    se = rng.uniform(0.01, 0.1, n)
    ds = xr.Dataset({"sigma_a_xz": ("z", rng.normal(0.0, se)), "sigma_a_xz_se": ("z", se),
                     "P": ("z", np.full(n, 2.0)), "valid": ("z", np.ones(n, bool))})
    s = antisymmetry_summary(ds)["xz"]
    assert abs(s["rms_z"] - 1.0) < 0.03 and s["fraction_beyond_3se"] < 0.01
    assert s["points"] == n and s["max_over_P"] < 0.3
    biased = antisymmetry_summary(ds.assign(sigma_a_xz=10 * ds.sigma_a_xz_se))["xz"]
    assert biased["fraction_beyond_3se"] == 1.0 and biased["rms_z"] == pytest.approx(10.0)
    assert antisymmetry_summary(ds.drop_vars(["sigma_a_xz", "sigma_a_xz_se"])) == {}


def test_antisymmetry_summary_counts_unresolved_errors():
    """Points whose error is flagged unresolved are counted and stay in the z-scores; data
    without the flags count none."""
    from granflow.coarse.averaging import antisymmetry_summary

    n = 1000
    resolved = np.arange(n) % 4 == 0
    ds = xr.Dataset({"sigma_a_xz": ("z", np.full(n, 0.01)),
                     "sigma_a_xz_se": ("z", np.full(n, 0.01)),
                     "sigma_a_xz_se_resolved": ("z", resolved),
                     "P": ("z", np.full(n, 2.0)), "valid": ("z", np.arange(n) < 800)})
    s = antisymmetry_summary(ds)["xz"]
    assert s["points"] == 800 and s["unresolved"] == 600 and s["rms_z"] == pytest.approx(1.0)
    assert antisymmetry_summary(ds.drop_vars("sigma_a_xz_se_resolved"))["xz"]["unresolved"] == 0
