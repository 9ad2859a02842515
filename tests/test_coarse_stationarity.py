"""The half-window drift check (granflow.coarse.stationarity) on synthetic data with known
answers (not DEM): noise only, and a velocity that grows linearly in time."""

import numpy as np
import pytest
import xarray as xr
from datasets import synthetic_trajectory

from granflow.coarse.stationarity import compare_halves, window_drift


def _average(rng, n, shift=0.0):
    se = rng.uniform(0.01, 0.05, n)
    return xr.Dataset({"v_x": ("z", 1.0 + shift + rng.normal(0, se)), "v_x_se": ("z", se),
                       "valid": ("z", np.ones(n, bool))})


def test_noise_alone_gives_unit_z_scores():
    """Both halves are the same mean plus noise of standard deviation se: the difference over
    sqrt(se_1^2 + se_2^2) is standard normal."""
    rng = np.random.default_rng(0)
    a = _average(rng, 5000)
    b = xr.Dataset({"v_x": ("z", 1.0 + rng.normal(0, a.v_x_se.values)), "v_x_se": a.v_x_se,
                    "valid": a.valid})
    s = compare_halves(a, b, ("v_x",))["v_x"]
    assert abs(s["rms_z"] - 1.0) < 0.03 and s["fraction_beyond_3se"] < 0.01
    assert s["points"] == 5000


def test_a_shift_of_ten_standard_errors_is_caught():
    rng = np.random.default_rng(1)
    a = _average(rng, 200)
    b = a.assign(v_x=a.v_x + 10 * np.sqrt(2) * a.v_x_se)
    s = compare_halves(a, b, ("v_x",))["v_x"]
    assert s["fraction_beyond_3se"] == 1.0 and s["rms_z"] == pytest.approx(10.0)
    assert s["relative_change"] == pytest.approx(float((b.v_x - a.v_x).max() / a.v_x.max()))


@pytest.mark.parametrize("ramp, drifting", [(0.0, False), (0.2, True)])
def test_window_drift_of_a_stored_trajectory(tmp_path, ramp, drifting):
    """v_x = (shear profile) + ramp * t: the halves differ by ramp * (half the window), and the
    ramp within each half leaves its error unresolved.  One frame per block (20 per half): from 5
    blocks, the errors (which take the ramp within a half for correlation) hide the drift."""
    traj = synthetic_trajectory(n_particles=2000, n_frames=40, seed=2, noise=0.05)
    t = traj.sim_time.values[:, None]
    traj["vx"] = (traj.vx + np.float32(ramp) * t * (traj.kind.values == 0)).astype(np.float32)
    traj.to_netcdf(tmp_path / "traj.nc")
    out = window_drift(tmp_path / "traj.nc", names=("v_x",), n_blocks=20)
    assert out["frames"] == 20
    s = out["v_x"]
    if drifting:
        assert s["fraction_beyond_3se"] > 0.9 and s["unresolved"] == s["points"]
    else:
        assert s["rms_z"] < 2.0 and s["fraction_beyond_3se"] < 0.1


def test_unresolved_points_are_counted():
    """Points where either half's error is unresolved are counted, and stay in the z-scores."""
    rng = np.random.default_rng(3)
    a = _average(rng, 400)
    b = a.assign(v_x=a.v_x + 10 * np.sqrt(2) * a.v_x_se)
    flags = xr.DataArray(np.arange(400) % 2 == 0, dims="z")
    s = compare_halves(a.assign(v_x_se_resolved=flags), b.assign(v_x_se_resolved=~flags),
                       ("v_x",))["v_x"]
    assert s["unresolved"] == 400 and s["points"] == 400 and s["rms_z"] == pytest.approx(10.0)
    assert compare_halves(a, b, ("v_x",))["v_x"]["unresolved"] == 0
