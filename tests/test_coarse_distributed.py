"""Coarse-graining on a dask.distributed LocalCluster of worker processes gives, bit for bit, the
fields of dask's local threads."""

import subprocess
import sys

import dask
import numpy as np
import pytest
import xarray as xr
from datasets import synthetic_chute, synthetic_trajectory

from granflow.coarse import coarse_grain_file
from granflow.coarse.scheduler import default_threads, open_scheduler, resolve

distributed = pytest.importorskip("distributed")


def test_two_trajectories_on_two_worker_processes_equal_the_threaded_result(tmp_path):
    trajectories = {"planar": synthetic_trajectory(n_particles=400, n_frames=12),
                    "chute": synthetic_chute(n_particles=600, n_frames=8)}
    paths = {}
    for name, traj in trajectories.items():
        paths[name] = tmp_path / f"{name}.traj.nc"
        traj.to_netcdf(paths[name], encoding={"z": {"chunksizes": (2, traj.sizes["particle"])}})
    options = {"planar": {}, "chute": {"mirror": True}}
    with open_scheduler("threads") as threads:
        expected = {n: xr.load_dataset(coarse_grain_file(p, tmp_path / f"{n}.threads.nc",
                                                         n_blocks=4, scheduler=threads,
                                                         frames_per_chunk=2, **options[n]))
                    for n, p in paths.items()}
    with open_scheduler("local:2") as client:
        assert len(client.scheduler_info()["workers"]) == 2
        # the Client is dask's default now: dask chooses, and a small file is computed there too
        assert not default_threads() and resolve() is None
        with distributed.get_task_stream(client) as stream:
            coarse_grain_file(paths["planar"], tmp_path / "default.nc", n_blocks=4)
        assert stream.data
        with distributed.get_task_stream(client) as stream:
            got = {n: xr.load_dataset(coarse_grain_file(p, tmp_path / f"{n}.cluster.nc",
                                                        n_blocks=4, scheduler=client,
                                                        frames_per_chunk=2, **options[n]))
                   for n, p in paths.items()}
        workers = {task["worker"] for task in stream.data}
    assert len(workers) == 2  # the kernels ran in both worker processes
    assert default_threads() and resolve() is dask.threaded.get  # the Client is closed
    with dask.config.set(scheduler="synchronous"):
        assert not default_threads() and resolve() is None
    assert not default_threads("threads") and resolve("threads") == "threads"
    for name in paths:
        a, b = expected[name], got[name]
        assert set(a.variables) == set(b.variables) and len(a.data_vars) > 20
        for var in a.variables:
            np.testing.assert_array_equal(a[var].values, b[var].values, err_msg=f"{name}: {var}")
        different = {k for k in a.attrs if a.attrs[k] != b.attrs.get(k)}
        assert different <= {"history", "date_created"}, different


def test_a_local_cluster_needs_a_positive_worker_count():
    with pytest.raises(ValueError, match="local:0"):
        with open_scheduler("local:0"):
            pass


def test_the_command_refuses_a_bad_scheduler_by_name(tmp_path):
    src, out = tmp_path / "run.traj.nc", tmp_path / "run.fields.nc"
    synthetic_trajectory(n_frames=2).to_netcdf(src)
    proc = subprocess.run([sys.executable, "-m", "granflow", "coarse-grain", str(src),
                           "--scheduler", "local:x", "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "--scheduler 'local:x'" in proc.stderr
    assert not out.exists()
