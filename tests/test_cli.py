"""The ``granflow`` command against the library calls it wraps."""

import subprocess
import sys

import numpy as np
import xarray as xr
from coarse_fixtures import synthetic_trajectory

from granflow.coarse import coarse_grain_file


def granflow(*args):
    return subprocess.run([sys.executable, "-m", "granflow", *args], capture_output=True, text=True)


def test_coarse_grain_command_equals_the_library(tmp_path):
    src = tmp_path / "run.traj.nc"
    synthetic_trajectory(n_frames=8).to_netcdf(src)
    proc = granflow("coarse-grain", str(src), "--fields", "phi,v", "--n-blocks", "4")
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "run.fields.nc"
    assert proc.stdout.strip() == str(out)
    ref = coarse_grain_file(src, tmp_path / "ref.nc", fields=("phi", "v"), n_blocks=4)
    a, b = xr.load_dataset(out), xr.load_dataset(ref)
    assert "sigma_xx" not in a
    for name in ("phi", "v_x", "phi_se"):
        np.testing.assert_array_equal(a[name].values, b[name].values)


def test_coarse_grain_command_refuses_a_missing_variable(tmp_path):
    src = tmp_path / "run.traj.nc"
    synthetic_trajectory(n_frames=2).drop_vars("stress_xz").to_netcdf(src)
    proc = granflow("coarse-grain", str(src), "--fields", "sigma", "--out", str(tmp_path / "f.nc"))
    assert proc.returncode != 0 and "stress_xz" in proc.stderr
    assert not (tmp_path / "f.nc").exists()
