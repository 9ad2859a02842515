"""Pooling, the cuts, bad input and the whole calibration on synthetic runs with planted answers."""

import dataclasses
import json

import numpy as np
import pytest
import xarray as xr
from datasets import PLANTED, synthetic_run, synthetic_runs

from granflow.calibrate import (
    CalibrationSettings,
    apply_cuts,
    calibrate,
    comparison_table,
    panel_exponent,
    pool_planar,
)
from granflow.calibrate.pipeline import derived_fields
from granflow.io import write_netcdf
from granflow.rheology.parameters import PowerSum, from_calibration

#: The chutes get a different mu3 (Section 2.3.4's anomaly): the f3 fit must not see it.
CHUTE_PARAMS = dataclasses.replace(PLANTED, f3=PowerSum((-0.05, 0.01), (1.0, 0.0)))
EXACT = CalibrationSettings(p1=PLANTED.p1, p2=PLANTED.p2, n_boot=40)


@pytest.fixture(scope="module")
def runs():
    runs = synthetic_runs()
    for name, ds in runs.items():
        if "chute" in name:
            runs[name] = synthetic_run(ds.attrs["scene"], (float(np.log10(ds.I[0])),
                                       float(np.log10(ds.I[-1]))), float(ds.Theta[0] / ds.I[0]**0.8),
                                       CHUTE_PARAMS)
    return runs


@pytest.fixture(scope="module")
def cal(runs):
    return calibrate(pool_planar(runs), EXACT)


def test_pool_stacks_runs_with_geometry_and_run(runs):
    pooled = pool_planar(runs)
    assert pooled.sizes["point"] == sum(ds.sizes["z"] for ds in runs.values())
    assert set(pooled["geometry"].values) == {ds.attrs["scene"] for ds in runs.values()}
    first = next(iter(runs))
    sel = pooled.isel(point=np.flatnonzero(pooled["run"].values == first))
    np.testing.assert_array_equal(sel["z"], runs[first]["z"])
    np.testing.assert_array_equal(sel["sigma_xz"], runs[first]["sigma_xz"])


def test_pool_rejects_unusable_runs():
    ds = synthetic_run("simple_shear", (-3, -1), 1.0, n_z=10)
    with pytest.raises(ValueError, match="run 'a': geometry 'couette'"):
        pool_planar({"a": ds.assign_attrs(scene="couette")})
    with pytest.raises(ValueError, match="run 'b' has no `valid` mask"):
        pool_planar({"b": ds.drop_vars("valid")})
    with pytest.raises(ValueError, match=r"run 'c': \['sigma_xx'"):
        pool_planar({"c": ds.assign(sigma_xx=ds["sigma_xx"].expand_dims(frame=2))})
    with pytest.raises(ValueError, match=r"run 'd' lacks the fields \['Theta_yy'\]"):
        pool_planar({"d": ds.drop_vars("Theta_yy")})


def test_apply_cuts_removes_exactly_invalid_and_broken_points():
    ds = synthetic_run("concave", (-3, -1), 1.0, n_z=20)
    ds["I"][5] = np.nan
    ds["Theta"][6] = 0.0
    ds["sigma_yy"][7] = np.inf
    ds["P"][0] = -1.0  # below the wall cut: not valid, so not an error
    kept = apply_cuts(pool_planar({"r": ds}))
    want = np.flatnonzero(ds["valid"].values & ~np.isin(np.arange(20), [5, 6, 7]))
    np.testing.assert_array_equal(kept["z"], ds["z"].values[want])


def test_apply_cuts_removes_points_whose_mean_shear_is_not_resolved():
    """Cut (iii): |L_xz| below 2 standard errors leaves, at 2 and above stays, whatever the sign;
    with a looser resolution the point stays."""
    ds = synthetic_run("concave", (-3, -1), 1.0, n_z=20)
    se = ds["L_xz_se"].values
    ds["L_xz"][8] = 1.99 * se[8]
    ds["L_xz"][9] = -1.99 * se[9]
    ds["L_xz"][10] = -2.0 * se[10]
    ds["L_xz_se"][11] = np.nan
    kept = apply_cuts(pool_planar({"r": ds}))
    want = np.flatnonzero(ds["valid"].values & ~np.isin(np.arange(20), [8, 9, 11]))
    np.testing.assert_array_equal(kept["z"], ds["z"].values[want])
    loose = apply_cuts(pool_planar({"r": ds}), shear_resolution=1.5)
    np.testing.assert_array_equal(loose["z"], ds["z"].values[
        np.flatnonzero(ds["valid"].values & (np.arange(20) != 11))])


def test_calibration_counts_the_points_the_shear_resolution_cut_removed(runs):
    """``run_points_shear_unresolved`` counts, per run, exactly the valid points made unresolved."""
    name = "synthetic_concave_0"
    ds = runs[name].copy(deep=True)
    ds["L_xz_se"][10:14] = ds["L_xz"][10:14]
    cal = calibrate(pool_planar({**runs, name: ds}), dataclasses.replace(EXACT, n_boot=4))
    counts = cal["run_points_shear_unresolved"].to_series()
    assert counts[name] == 4 and (counts.drop(name) == 0).all()
    assert int(cal["run_points_used"].sel(run=name)) == int(ds["valid"].sum()) - 4


def test_negative_pressure_names_the_run():
    ds = synthetic_run("concave", (-3, -1), 1.0, n_z=20)
    ds["P"][10] = -0.3
    with pytest.raises(ValueError, match=r"non-positive pressure P at 1 valid points, in runs "
                                         r"\['bad_run'\] \(first at z = 5\.5\)"):
        apply_cuts(pool_planar({"good": synthetic_run("concave", (-3, -1), 1.0), "bad_run": ds}))


def test_no_point_passing_the_cuts_fails_clearly():
    ds = synthetic_run("simple_shear", (-3, -1), 1.0, n_z=10)
    ds["valid"][:] = False
    with pytest.raises(ValueError, match=r"no point of any run passes the cuts.*'r0': 0"):
        calibrate(pool_planar({"r0": ds, "r1": ds}))


def test_unfilled_panels_are_left_out_and_counted():
    """Data that miss a panel (log10 I up to -2.5 never reaches I* = 4.8e-3) still give the
    exponent from the filled panels; no filled panel at all leaves it undetermined (NaN)."""
    runs = {f"r{k}": synthetic_run("simple_shear", (-3.9, -2.5), 1.0 + k) for k in range(3)}
    cal = calibrate(pool_planar(runs), EXACT)
    for k in (1, 2):
        count = cal[f"p{k}_panel_count"].values
        assert count[-1] == 0 and np.all(count[:-1] >= 3)
        assert np.isnan(cal[f"p{k}_panel_intercept"].values[-1])
        # four panels: the variation of log f inside a +-10 % panel biases a little more
        assert abs(float(cal[f"p{k}_panel"]) - getattr(PLANTED, f"p{k}")) < 5e-3
    fast = {f"r{k}": synthetic_run("simple_shear", (-1.5, -0.5), 1.0 + k) for k in range(3)}
    cal = calibrate(pool_planar(fast), EXACT)
    assert np.isnan(float(cal["p2_panel"])) and np.all(cal["p2_panel_count"].values == 0)
    with pytest.raises(ValueError, match=r"mu2 panel I\* = 0\.0003 has 0 points"):
        panel_exponent(derived_fields(apply_cuts(pool_planar(fast)), EXACT), "mu2")


def test_only_chute_runs_leave_nothing_for_f3():
    runs = {f"c{k}": synthetic_run("tilted_chute", (-3.9, -1.0), 1.0 + k) for k in range(3)}
    with pytest.raises(ValueError, match=r"f3 fit leaves out \['vertical_chute', 'tilted_chute'\]"):
        calibrate(pool_planar(runs), EXACT)


def test_calibration_recovers_planted_coefficients(cal, runs):
    for k, f in ((1, PLANTED.f1), (2, PLANTED.f2), (3, PLANTED.f3)):
        np.testing.assert_allclose(cal[f"f{k}_coefficient"], f.coefficients, rtol=1e-7, atol=1e-10)
        np.testing.assert_allclose(cal[f"f{k}_exponent"], f.exponents)
    assert int(cal["f3_runs"]) == 6  # the four chute runs are left out of f3
    for k, p in ((1, PLANTED.p1), (2, PLANTED.p2)):
        assert abs(float(cal[f"p{k}_panel"]) - p) < 2e-3  # log f varies inside a +-10 % panel
        assert abs(float(cal[f"p{k}_global"]) - p) < 2e-3
    assert from_calibration(cal).f1 == PowerSum(tuple(cal["f1_coefficient"].values.tolist()),
                                                PLANTED.f1.exponents)
    assert PowerSum((0.1, -0.1), (1.0, 2.0), I_max=0.4)(np.array([0.2, 4.0])).tolist() == [
        pytest.approx(0.016), pytest.approx(0.024)]
    # Eq. 20 data: -mu3 + 0.4 (Theta_xx - Theta_yy)^(1/6) is finite wherever dTheta > 0
    assert np.isfinite(cal["f3A_coefficient"]).all()
    assert json.loads(cal.attrs["runs_used"]) == sorted(runs)


def test_binned_data_count_every_point_once(cal):
    counts = cal["binned_mu1_count"]
    assert int(counts.sel(geometry="all").sum()) == cal.attrs["points_used"]
    assert int(counts.drop_sel(geometry="all").sum()) == cal.attrs["points_used"]
    assert int(cal["run_points_used"].sum()) == cal.attrs["points_used"]
    for name in ("binned_mu2_scaled", "binned_Theta_xx_minus_yy", "binned_N1_minus_N2_corrected",
                 "ratio_binned_N1_plus_N2_over_P"):
        assert cal[name].attrs["units"] == "1" and cal[name].attrs["long_name"]
    # noise-free planted data: the binned mu2 Theta^p2 lies on f2 at the bin centres (+- bin width)
    all_ = cal.sel(geometry="all")
    good = all_["binned_mu2_scaled_count"] > 0
    np.testing.assert_allclose(all_["binned_mu2_scaled"].where(good, drop=True),
                               PLANTED.f2(all_["I_bin"].where(good, drop=True)), rtol=0.15)


def test_noisy_calibration_has_bootstrap_errors_that_cover_the_truth():
    runs = synthetic_runs(copies=3, noise=0.01, seed=3)
    cal = calibrate(pool_planar(runs), dataclasses.replace(EXACT, n_boot=100))
    se = cal["f1_coefficient_se"].values
    assert np.all(se > 0)
    I = np.array([1e-3, 1e-2, 1e-1])
    ours = (I[None, :] ** cal["f1_exponent"].values[:, None]).T @ cal["f1_coefficient"].values
    np.testing.assert_allclose(ours, PLANTED.f1(I), rtol=0.05)
    assert abs(float(cal["p2_panel"]) - PLANTED.p2) < 4 * float(cal["p2_panel_se"]) + 2e-3


def test_calibration_round_trips_through_netcdf_and_tables(cal, tmp_path):
    path = write_netcdf(cal, tmp_path / "calibration.nc")
    with xr.open_dataset(path) as back:
        params = from_calibration(back)
        assert params.name == EXACT.name
        np.testing.assert_allclose(params.f2.coefficients, PLANTED.f2.coefficients, rtol=1e-7)
        table = comparison_table(back)
    assert f"| p2, panel method | {float(cal['p2_panel']):.4g} ± " in table
    assert "| p2, panel method" in table and "0.154 ± 0.014" in table
    assert table.count("\n") == 2 + 3 * 2 + (4 + 3) + (3 + 3) + (1 + 3) + 1


def test_master_curves_record_the_range_of_I_they_were_fitted_to(cal, runs):
    """``f<k>_I_min``/``_I_max`` are the extremes of I over the points that passed the cuts
    (plain numpy over the pooled, cut points; f3 without the chute runs); the parameter
    functions hold f2 and f3 at their ``_I_max`` and extrapolate f1."""
    pts = derived_fields(apply_cuts(pool_planar(runs)), EXACT)
    I = pts["I"].values
    planar = ~np.isin(pts["geometry"].values, ["vertical_chute", "tilted_chute"])
    for k, mask in ((1, np.isfinite(pts["mu1"].values)), (3, planar)):
        assert float(cal[f"f{k}_I_max"]) == I[mask].max()
        assert float(cal[f"f{k}_I_min"]) == I[mask].min()
    params = from_calibration(cal)
    top = float(cal["f2_I_max"])
    assert params.f2(10 * top) == params.f2(top) != PLANTED.f2(10 * top)
    assert params.f3.I_max == float(cal["f3_I_max"]) and params.f1.I_max == np.inf
    old = from_calibration(cal.drop_vars([f"f{k}_I_max" for k in (1, 2, 3)]))
    assert old.f2.I_max == np.inf  # a calibration made before the range was kept
