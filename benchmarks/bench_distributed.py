"""Coarse-graining several trajectories (a campaign's ingest) on dask's local threads against a
dask.distributed LocalCluster of worker processes.

Run: ``python -m benchmarks distributed`` (part of ``make bench``).  Cost: about 3 minutes on 2
cores.  Four synthetic chute trajectories (not DEM output; 20,000 particles, 48 frames each, in
the DEM writer's format) coarse-grained one after the other (all fields, 97 x 97 lines, time
average with errors), as ``analysis/ingest.py --scheduler`` does; threads and the cluster
alternate, median of 3.  The cluster's start is timed apart: a campaign pays it once.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import xarray as xr

from benchmarks.bench_coarse import _synthetic_chute_file
from granflow.coarse import coarse_grain_file
from granflow.coarse.scheduler import open_scheduler

N_FILES, N_PARTICLES, N_FRAMES = 4, 20_000, 48
REPEATS = 3


def _ingest(paths: list[Path], out: Path, scheduler) -> float:
    t0 = time.perf_counter()
    for k, path in enumerate(paths):
        coarse_grain_file(path, out / f"{k}.fields.nc", n_blocks=8, mirror=True,
                          scheduler=scheduler)
    return time.perf_counter() - t0


def _same(a: Path, b: Path) -> bool:
    x, y = xr.load_dataset(a), xr.load_dataset(b)
    return all(np.array_equal(x[v].values, y[v].values, equal_nan=True) for v in x.variables)


def run() -> str:
    rng = np.random.default_rng(7)
    workers = len(os.sched_getaffinity(0))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        paths = [_synthetic_chute_file(tmp / f"t{k}.nc", rng, N_PARTICLES, N_FRAMES)
                 for k in range(N_FILES)]
        (tmp / "threads").mkdir()
        (tmp / "cluster").mkdir()
        times = {"threads": [], "cluster": []}
        t0 = time.perf_counter()
        with open_scheduler(f"local:{workers}") as client:
            start = time.perf_counter() - t0
            _ingest(paths[:1], tmp / "cluster", client)  # the workers' first imports
            for _ in range(REPEATS):
                times["threads"].append(_ingest(paths, tmp / "threads", None))
                times["cluster"].append(_ingest(paths, tmp / "cluster", client))
        same = all(_same(tmp / "threads" / f"{k}.fields.nc", tmp / "cluster" / f"{k}.fields.nc")
                   for k in range(N_FILES))
    frames = N_FILES * N_FRAMES
    t_thr, t_clu = (statistics.median(times[k]) for k in ("threads", "cluster"))
    load = os.getloadavg()
    return "\n".join([
        "## Distributed coarse-graining (dask threads vs dask.distributed LocalCluster)",
        "",
        f"Load average at the start: {load[0]:.1f} on {os.cpu_count()} cores (shared with other "
        "jobs); the two schedulers alternate, so they see the same load.",
        "",
        f"{N_FILES} synthetic chute trajectories ({N_PARTICLES:,} particles, {N_FRAMES} frames "
        "each; all fields on the 97 x 97 lines, mirrored time average with errors), one after "
        f"the other, median of {REPEATS}:",
        "",
        "| scheduler | time (s) | frames/s |",
        "|---|---:|---:|",
        f"| dask threads ({workers} threads, the default) | {t_thr:.2f} | {frames / t_thr:.1f} |",
        f"| LocalCluster, {workers} worker processes x 1 thread | {t_clu:.2f} | "
        f"{frames / t_clu:.1f} |",
        "",
        f"Cluster start (once per campaign): {start:.1f} s.  Speed-up of the cluster: "
        f"**{t_thr / t_clu:.2f}x**.  Results bit-identical: {'yes' if same else 'NO'}.",
    ])
