"""Standard error against averaging time and frame interval (granflow.convergence), on synthetic
trajectories whose frames are independent, repeated or drifting, so the scaling is known; and
against box area (granflow.convergence.error_against_area) on synthetic averaged fields."""

import json

import numpy as np
import pytest
import xarray as xr
from datasets import independent_frames

from granflow.coarse import coarse_grain_average
from granflow.convergence import (
    I_RANGE,
    error_against_area,
    error_against_time,
    fit_inverse_sqrt,
    panel_block_errors,
    panel_error_against_time,
    run_cost,
)

N_FRAMES = 512
N_BLOCKS = 64


@pytest.fixture(scope="module")
def independent():
    traj = independent_frames()
    return traj, error_against_time(traj, n_blocks=N_BLOCKS, n_points=6)


def test_whole_window_error_is_the_time_average_error(independent):
    traj, out = independent
    full = coarse_grain_average(traj, n_blocks=N_BLOCKS)
    for q in ("v_x", "P", "Theta"):
        ref = full[f"{q}_se"].sel(z=out.z.values).values
        np.testing.assert_allclose(out.se.sel(quantity=q).isel(window=-1).values, ref,
                                   rtol=1e-10)
    assert bool(((out.I >= I_RANGE[0]) & (out.I <= I_RANGE[1])).all())
    t = float(out.averaging_time[-1])
    assert t == pytest.approx(0.5 * (N_FRAMES - 1))
    # core-hours: steps of the window times atoms over the recorded atom-steps per CPU second
    assert float(out.core_hours[-1]) == pytest.approx(t / 1e-3 * 400 / 4e6 / 3600, rel=1e-12)


def test_cost_of_a_run_without_a_timing_record_uses_the_wall_clock_rate_per_rank():
    attrs = {"material": json.dumps({"dt": 2e-3}), "atoms": 1000, "atom_steps_per_s": 6e6,
             "mpi_ranks": 2}
    cost = run_cost(attrs)
    assert cost["atom_steps_per_cpu_s"] == 3e6
    assert cost["core_hours_per_time"] == pytest.approx(1000 / 2e-3 / 3e6 / 3600, rel=1e-12)
    assert "wall clock" in cost["throughput_source"]


def test_independent_frames_error_falls_as_inverse_square_root_of_time(independent):
    _, out = independent
    assert out.sizes["point"] >= 4
    assert bool(out.se_resolved.all())
    # four windows 1/8 ... 1 of the frames: the free slope of each series scatters by ~0.1
    slope = out.se_fit_exponent.values
    assert abs(slope.mean() + 0.5) < 0.06, slope
    assert float(out.se_fit_ok.mean()) >= 0.9
    # every 2nd / 4th frame of independent frames: error up by sqrt(2) / 2; each error is
    # estimated from 64 block means (scatter ~13 %), the points' mean ratio to within 15 %
    ratio = out.stride_ratio.mean("point")
    np.testing.assert_allclose(ratio.sel(stride=2).values, np.sqrt(2), rtol=0.15)
    np.testing.assert_allclose(ratio.sel(stride=4).values, 2.0, rtol=0.15)


def test_repeated_frames_sub_sampling_keeps_the_error():
    """Each frame stored four times: keeping every 4th frame loses nothing."""
    distinct = independent_frames(N_FRAMES // 4, seed=5)
    traj = distinct.isel(frame=np.repeat(np.arange(N_FRAMES // 4), 4))
    traj = traj.assign_coords(frame=np.arange(N_FRAMES)).assign(
        sim_time=("frame", 0.5 * np.arange(N_FRAMES)))
    out = error_against_time(traj, n_blocks=N_BLOCKS // 4, n_points=6)
    ratio = out.stride_ratio.sel(stride=4).values
    assert np.all((ratio > 0.8) & (ratio < 1.25)), ratio


def test_drifting_velocity_is_flagged_where_the_pressure_is_not():
    """A random walk of the whole flow's v_x: its correlation time exceeds the window, so the
    v_x law is flagged at every point, while P (untouched) keeps it."""
    traj = independent_frames(seed=7)
    walk = np.cumsum(np.random.default_rng(1).normal(0, 0.05, N_FRAMES))
    vx = traj.vx.values + walk[:, None].astype(np.float32) * (traj.kind.values == 0)
    out = error_against_time(traj.assign(vx=(("frame", "particle"), vx)), n_blocks=N_BLOCKS,
                             n_points=6)
    assert not out.se_fit_ok.sel(quantity="v_x").any()
    assert float(out.se_fit_ok.sel(quantity="P").mean()) >= 0.8


def test_fit_recovers_a_planted_law_and_refuses_an_unresolved_window():
    t = np.array([10.0, 20.0, 40.0, 80.0])
    se = 0.3 * (t / 80.0) ** -0.5
    fit = fit_inverse_sqrt(t, se[None], np.ones((1, 4), bool))
    assert fit["amplitude"][0] == pytest.approx(0.3, rel=1e-12)
    assert fit["exponent"][0] == pytest.approx(-0.5, rel=1e-12)
    assert fit["residual"][0] == pytest.approx(1.0, rel=1e-12) and fit["ok"][0]
    flat = fit_inverse_sqrt(t, np.full((1, 4), 0.3), np.ones((1, 4), bool))
    assert flat["exponent"][0] == pytest.approx(0.0, abs=1e-12)
    assert flat["residual"][0] == pytest.approx(np.sqrt(8) ** 0.5, rel=1e-12)  # > 1.5
    assert not flat["ok"][0]
    missing = fit_inverse_sqrt(t, se[None], np.array([[False, True, True, True]]))
    assert missing["amplitude"][0] == pytest.approx(0.3) and not missing["ok"][0]


@pytest.mark.parametrize("kw, culprit", [({"fractions": (0.5, 0.25, 1.0)}, "fractions"),
                                         ({"fractions": (0.25, 0.5)}, "fractions"),
                                         ({"strides": (1, 0)}, "strides")])
def test_bad_windows_are_refused_naming_the_parameter(kw, culprit):
    with pytest.raises(ValueError, match=culprit):
        error_against_time(independent_frames(16), **kw)


def _averaged(se, resolved, window=300.0):
    """SYNTHETIC time-averaged planar fields: v_x and P with given errors on 6 heights."""
    z = np.arange(6) * 0.25
    data = {"valid": ("z", np.array([True] * 5 + [False]))}
    for f in ("v_x", "P"):
        data |= {f: ("z", np.ones(6)), f"{f}_se": ("z", np.asarray(se[f], dtype=float)),
                 f"{f}_se_resolved": ("z", np.asarray(resolved[f]))}
    return xr.Dataset(data, coords={"z": z},
                      attrs={"time_averaging": json.dumps({"averaging_time": window})})


def test_errors_against_area_compare_resolved_heights_both_runs_keep():
    small = _averaged({"v_x": [1, 2, 3, 4, 5, 6], "P": [1, 1, 1, 1, 1, 1]},
                      {"v_x": [True] * 6, "P": [True, True, False, False, False, True]})
    large = _averaged({"v_x": [0.5, 1, 1.5, 2, 2.5, 99], "P": [0.4, 0.6, 9, 9, 9, 9]},
                      {"v_x": [True] * 6, "P": [True] * 6})
    got = error_against_area(small, large, 4.0, fields=("v_x", "P"))
    assert float(got["se_ratio_expected"]) == 0.5
    # v_x: the sixth height is not valid, the other five all halve
    assert got["points"].sel(field="v_x") == 5
    assert float(got["se_ratio_median"].sel(field="v_x")) == pytest.approx(0.5)
    # P: only the first two heights are resolved in both
    assert got["points"].sel(field="P") == 2
    assert float(got["se_ratio_median"].sel(field="P")) == pytest.approx(0.5)
    assert float(got["se_ratio_q25"].sel(field="P")) == pytest.approx(0.45)


def test_errors_against_area_refuse_unequal_windows():
    a = _averaged({"v_x": [1] * 6, "P": [1] * 6}, {"v_x": [True] * 6, "P": [True] * 6})
    b = _averaged({"v_x": [1] * 6, "P": [1] * 6}, {"v_x": [True] * 6, "P": [True] * 6},
                  window=600.0)
    with pytest.raises(ValueError, match="windows differ: 300 and 600"):
        error_against_area(a, b, 3.2, fields=("v_x", "P"))


def test_panel_errors_of_ar1_stresses_match_the_known_standard_error():
    """Synthetic (not DEM) stresses: P = 1, sigma_xz = -(0.3 + x) with x an AR(1) series of
    coefficient a per point, independent between points: mu1 = 0.3 + x, mu2 = 0.  The SE of a
    panel's mean over n points is sqrt(var x (1 + a) / (1 - a) / (frames n)) (the known
    large-sample value).  One estimate from 32 block means scatters by about 20 %, so the bias
    is checked on the mean over 40 one-point panels (within 10 %), a 40-point panel within 35 %;
    an empty panel is NaN."""
    rng = np.random.default_rng(7)
    n_frames, n_points, a = 8192, 40, 0.8
    noise = rng.normal(size=(n_frames, n_points))
    x = np.empty_like(noise)
    x[0] = noise[0] / np.sqrt(1 - a**2)
    for t in range(1, n_frames):
        x[t] = a * x[t - 1] + noise[t]
    x *= 0.01
    frames = {"sigma_xx": -np.ones_like(x), "sigma_yy": -np.ones_like(x),
              "sigma_zz": -np.ones_like(x), "sigma_xz": -(0.3 + x)}
    var = 0.01**2 / (1 - a**2)
    counts = [n_frames // 4, n_frames]
    one_each = panel_block_errors(frames, np.arange(n_points), n_points + 1, counts, 32)
    for w, c in enumerate(counts):
        expected = np.sqrt(var * (1 + a) / (1 - a) / c)
        ratio = one_each["se"][0, :n_points, w] / expected
        assert ratio.mean() == pytest.approx(1.0, abs=0.1)
        assert one_each["resolved"][0, :n_points, w].all()
    pooled = panel_block_errors(frames, np.zeros(n_points, int), 2, counts, 32)
    expected = np.sqrt(var * (1 + a) / (1 - a) / (n_frames * n_points))
    assert pooled["se"][0, 0, -1] == pytest.approx(expected, rel=0.35)
    assert pooled["mean"][0, 0, -1] == pytest.approx(0.3 + x.mean(), rel=1e-12)
    np.testing.assert_array_equal(pooled["se"][1, 0], 0.0)       # mu2 = 0 exactly
    assert np.isnan(pooled["se"][:, 1]).all() and not pooled["resolved"][:, 1].any()


def test_panel_errors_of_a_trajectory_count_the_points_and_fall_with_time(independent):
    """On the synthetic independent frames, a panel around the I of valid points holds those
    whose whole-window I lies within 10 % of I* (a plain numpy count), and its errors fall
    about as t^-1/2."""
    traj, _ = independent
    full = coarse_grain_average(traj, n_blocks=N_BLOCKS)
    I = full.I.where(full.valid).values
    centre = float(np.nanmedian(I))
    out = panel_error_against_time(traj, n_blocks=N_BLOCKS, I_star=[centre])
    assert int(out.n_points[0]) == int(np.sum((I > 0.9 * centre) & (I < 1.1 * centre)))
    assert out.se_fit_exponent.sel(quantity="mu1").item() == pytest.approx(-0.5, abs=0.2)
    with pytest.raises(ValueError, match="no valid point lies in a panel"):
        panel_error_against_time(traj, n_blocks=N_BLOCKS, I_star=[1e-9])
