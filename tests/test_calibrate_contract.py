"""The calibration reads what granflow.coarse writes (docs/DATA_MODEL.md sections 2 and 3)."""

import numpy as np
import xarray as xr
from datasets import synthetic_trajectory

from granflow.calibrate import apply_cuts, pool_planar
from granflow.coarse import coarse_grain_file


def test_pool_reads_coarse_grained_planar_fields(tmp_path):
    traj = tmp_path / "traj.nc"
    synthetic_trajectory(n_particles=200, n_frames=12, seed=5).to_netcdf(traj)
    with xr.open_dataset(coarse_grain_file(traj, tmp_path / "fields.nc", n_blocks=4)) as fields:
        pooled = pool_planar({"synthetic_coarse": fields})
        np.testing.assert_array_equal(pooled["valid"], fields["valid"])
        assert set(pooled["geometry"].values) == {"simple_shear"}
        kept = apply_cuts(pooled)
        assert 0 < kept.sizes["point"] <= int(fields["valid"].sum())
