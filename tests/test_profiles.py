"""Centre-plane profile measures (granflow.profiles) on synthetic chute fields with known answers."""

import numpy as np
import pytest
import xarray as xr

from granflow import profiles


def synthetic_chute(length=2.0, z_flow=15.0, surface=25.0, v_surface=2.0, se_rel=0.01):
    """Synthetic fields (not DEM): v_x linear in the flowing layer z_flow < z < surface, and
    exponential with decay length ``length`` below it, continuous at z_flow; phi = 0.6 inside."""
    y = np.arange(-2.0, 2.01, 0.25)
    z = np.arange(3.0, 27.01, 0.25)
    v_flow = 0.05 * v_surface
    vz = np.where(z > z_flow, v_flow + (v_surface - v_flow) * (z - z_flow) / (surface - z_flow),
                  v_flow * np.exp((z - z_flow) / length))
    vz = np.where(z <= surface, vz, np.nan)
    phi = np.where(z <= surface, 0.6, 0.0)
    shape = (y.size, z.size)
    ds = xr.Dataset({"v_x": (("y", "z"), np.broadcast_to(vz, shape)),
                     "v_x_se": (("y", "z"), np.broadcast_to(se_rel * np.nan_to_num(vz), shape)),
                     "phi": (("y", "z"), np.broadcast_to(phi, shape)),
                     "mask_wall": (("y", "z"), np.broadcast_to(z < 6.0, shape))},
                    coords={"y": y, "z": z})
    return ds, z_flow, v_flow


def test_decay_length_of_an_exponential_creeping_zone():
    ds, z_flow, _ = synthetic_chute(length=2.0)
    fit = profiles.creep_decay_length(ds, fraction=0.04)  # 0.04 v_max lies below the layer
    assert fit["length"] == pytest.approx(2.0, rel=1e-9)
    assert fit["r2"] == pytest.approx(1.0, abs=1e-12)
    # the fit leaves out the wall cut (z < 6) and stops below the flowing layer
    assert fit["z_range"][0] == 6.0 and fit["z_range"][1] < z_flow


def test_unresolved_points_leave_the_fit():
    ds, _, _ = synthetic_chute(length=2.0, se_rel=0.0)
    n_all = profiles.creep_decay_length(ds, fraction=0.04)["n_points"]
    noisy = ds.assign(v_x_se=ds["v_x_se"].where(ds["z"] > 10.0, 1.0))  # SE of 1 below z = 10
    n_noisy = profiles.creep_decay_length(noisy, fraction=0.04)["n_points"]
    assert n_noisy == n_all - int(((ds.z >= 6) & (ds.z <= 10)).sum())


def test_flowing_layer_thickness_of_a_linear_layer():
    """v_x falls linearly from v_surface at the surface to 0.05 v_surface at z_flow, so it crosses
    0.1 v_surface at z = z_flow + (0.05/0.95) (surface - z_flow)."""
    ds, z_flow, _ = synthetic_chute(surface=25.0, z_flow=15.0)
    out = profiles.flowing_layer_thickness(ds, fraction=0.1)
    z_cross = z_flow + 0.05 / 0.95 * 10.0
    assert out["surface_z"] == 25.0
    assert out["thickness"] == pytest.approx(25.0 - z_cross, abs=1e-9)


def test_a_thicker_layer_measures_thicker():
    thin = profiles.flowing_layer_thickness(synthetic_chute(z_flow=19.0)[0])["thickness"]
    thick = profiles.flowing_layer_thickness(synthetic_chute(z_flow=13.0)[0])["thickness"]
    assert thick > thin + 5.0


def test_secondary_flow_resolution_of_a_synthetic_vortex():
    """A synthetic (not DEM) transverse flow: v_y = a sin(pi y / 4) sin(pi z / 20) in the
    material, constant standard errors s: the largest speed is a at y = +-2, z = 10 (outside the
    wall cut), and its error is s (propagation of equal errors on both components)."""
    ds, _, _ = synthetic_chute()
    y, z = np.meshgrid(ds["y"], ds["z"], indexing="ij")
    a, s = 0.3, 0.02
    v_y = a * np.sin(np.pi * y / 4) * np.sin(np.pi * z / 20) * (z < 20)
    v_y[:, ds["z"].values > 25.0] = 5.0          # fast but above the free surface: ignored
    ds = ds.assign(v_y=(("y", "z"), v_y), v_z=(("y", "z"), np.zeros_like(v_y)),
                   v_y_se=(("y", "z"), np.full_like(v_y, s)),
                   v_z_se=(("y", "z"), np.full_like(v_y, s)))
    res = profiles.secondary_flow_resolution(ds)
    assert res["speed"] == pytest.approx(a)
    assert res["speed_se"] == pytest.approx(s)
    assert res["snr"] == pytest.approx(a / s)
    assert abs(res["y"]) == pytest.approx(2.0) and res["z"] == pytest.approx(10.0)
    ds["v_y_se"][:] = np.nan                     # no finite error anywhere: nothing counts
    assert profiles.secondary_flow_resolution(ds)["n_points"] == 0
    assert np.isnan(profiles.secondary_flow_resolution(ds.drop_vars("v_z_se"))["snr"])


def test_free_surface_is_the_highest_dense_point_of_each_column():
    """A bulged surface h(y) = 25 - 0.01 y^2 on a 0.25 d grid: the highest grid point below it
    in each column, as a plain numpy search finds it; NaN in an empty column."""
    y = np.arange(-10.0, 10.5, 0.5)
    z = np.arange(0.0, 30.0, 0.25)
    h = 25.0 - 0.01 * y**2
    phi = np.where(z[None, :] <= h[:, None], 0.6, 0.05)
    phi[0] = 0.0
    ds = xr.Dataset({"phi": (("y", "z"), phi)}, coords={"y": y, "z": z})
    got = profiles.free_surface(ds).values
    expected = np.array([z[z <= hj].max() for hj in h])
    expected[0] = np.nan
    np.testing.assert_array_equal(got, expected)
    assert profiles.free_surface_height(ds) == 25.0


def test_bulk_packing_and_pressure_noise_against_plain_numpy():
    """Synthetic (not DEM) columns: phi 0.58 + 0.001 z below a surface at 25, and a hydrostatic
    P = 0.6 (25 - z) with a known zig-zag of amplitude e added in the creeping zone (below the
    flowing layer): the rms about each column's line is the zig-zag's own rms after a plain
    numpy line fit, whatever the columns' slopes."""
    y = np.arange(-12.0, 12.5, 0.5)
    z = np.arange(0.0, 30.0, 0.25)
    Y, Z = np.meshgrid(y, z, indexing="ij")
    phi = np.where(Z <= 25.0, 0.58 + 0.001 * Z, 0.0)
    v_x = np.where(Z <= 25.0, np.exp((Z - 25.0) / 2.0), np.nan)   # v_x falls to 0.1 at z = 20.4
    e = 0.3
    zigzag = e * np.where(np.arange(z.size) % 2 == 0, 1.0, -1.0)[None, :] * np.ones_like(Y)
    P = 0.6 * (25.0 - Z) * (1.0 + 0.01 * Y) + zigzag
    ds = xr.Dataset({"phi": (("y", "z"), phi), "v_x": (("y", "z"), v_x),
                     "P": (("y", "z"), P)}, coords={"y": y, "z": z})
    z_min = 5.0
    assert profiles.bulk_packing(ds, z_min) == pytest.approx(
        np.mean(0.58 + 0.001 * z[(z >= z_min) & (z <= 23.0)]))
    got = profiles.creeping_pressure_noise(ds, z_min)
    z_f = profiles.flowing_layer_thickness(ds)["z_fraction"]
    assert z_f == pytest.approx(25.0 + 2.0 * np.log(0.1), abs=0.02)
    sel = (z >= z_min) & (z <= z_f)
    resid = [np.polyfit(z[sel], col[sel], 1) for col in P[np.abs(y) <= 10.0]]
    expected = np.sqrt(np.mean([(col[sel] - np.polyval(c, z[sel])) ** 2
                                for c, col in zip(resid, P[np.abs(y) <= 10.0])]))
    assert got["rms"] == pytest.approx(expected, rel=1e-10)
    assert 0.9 * e < got["rms"] <= e
    assert got["n_points"] == int((np.abs(y) <= 10.0).sum() * sel.sum())
