"""Coarse-graining benchmarks.

1. The fused numba deposit kernel against a per-field ``np.bincount`` loop
   (:mod:`granflow.coarse.reference`) on 1e5 particles, the paper's 97 x 97 chute grid, all fields.
2. End-to-end :func:`granflow.coarse.coarse_grain_file` of a stored synthetic trajectory (written
   by the DEM stage's own writer: float32, zlib, chunked by frame), and of the campaign's real
   trajectories where ``runs/`` holds them, against merely reading the same variables of the
   same frames.
3. Cost versus particles and frames (fitted exponents) and peak traced memory versus frames.

Run: ``python -m benchmarks coarse`` (about 2.5 cpu-minutes).
"""

from __future__ import annotations

import json
import os
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
import xarray as xr

from granflow.coarse import LineGrid, coarse_grain_file, kernels, reference
from granflow.coarse.fields import GROUPS, FieldPlan
from granflow.coarse.request import default_grid, required_variables
from granflow.dem.trajectory import write_trajectory
from granflow.io import default_encoding, trajectory_chunk_frames, write_netcdf

GRID = LineGrid()
PERIOD = 40.0
STRESS = ("xx", "yy", "zz", "xy", "xz", "yz")


def _median_times(*fns, repeat=5):
    """Median wall time of each function, run alternately so that all see the same load."""
    times = [[] for _ in fns]
    for _ in range(repeat):
        for fn, ts in zip(fns, times):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
    return [float(np.median(ts)) for ts in times]


def _particles(rng, n, n_frames=1):
    """Synthetic particles inside the chute grid region (every particle contributes)."""
    r = rng.uniform(0.4, 0.6, n)
    y = rng.uniform(-12, 12, (n_frames, n))
    z = rng.uniform(3, 27, (n_frames, n))
    cols = rng.normal(size=(9, n_frames, n))
    return r, y, z, cols


def _kernel(y, z, r, cols, pairs):
    return kernels.deposit_lines(y, z, r, cols, pairs, GRID.y0, GRID.dy, GRID.ny, GRID.z0,
                                 GRID.dz, GRID.nz, PERIOD)


def bench_kernel(rng) -> str:
    n = 100_000
    pairs = FieldPlan.from_request("sigma").pairs
    r, y, z, cols = _particles(rng, n)
    _kernel(y, z, r, cols, pairs)  # compile / load cache
    fused = _kernel(y, z, r, cols, pairs)[:, 0].reshape(-1, GRID.ny * GRID.nz).T

    def triples():
        return reference.line_triples(y[0], z[0], r, GRID.y0, GRID.dy, GRID.ny, GRID.z0,
                                      GRID.dz, GRID.nz, PERIOD)

    p, i, w = triples()
    t_fused, t_bin, t_triples = _median_times(
        lambda: _kernel(y, z, r, cols, pairs),
        lambda: reference.bincount_sums(p, i, w, GRID.ny * GRID.nz, r, cols[:, 0], pairs),
        triples, repeat=9)
    ref = reference.bincount_sums(p, i, w, GRID.ny * GRID.nz, r, cols[:, 0], pairs)
    err = float(np.max(np.abs(fused - ref)) / np.max(np.abs(ref)))
    return (
        "### Fused kernel vs per-field np.bincount\n\n"
        f"1e5 particles inside the paper's 97 x 97 line grid (radii 0.4-0.6 d, spacing 0.25 d, "
        f"{len(w) / n:.1f} contributions per particle), all fields ({fused.shape[1]} weighted sums: "
        "weight, diameter, 3 velocity, 6 stress, 6 second moments), one frame.\n\n"
        "| method | time (ms) | speed-up of fused |\n|---|---|---|\n"
        f"| fused numba kernel | {1e3 * t_fused:.1f} | 1 |\n"
        f"| np.bincount per field (triples given) | {1e3 * t_bin:.1f} | {t_bin / t_fused:.1f}x |\n"
        f"| np.bincount per field incl. building the triples | {1e3 * (t_bin + t_triples):.1f} | "
        f"{(t_bin + t_triples) / t_fused:.1f}x |\n\n"
        f"Goal >= 8x: {'met' if t_bin / t_fused >= 8 else 'NOT met'} (against the bincounts "
        f"alone).  Max relative difference {err:.1e} (goal 1e-12).\n"
    )


def _synthetic_chute_file(path: Path, rng, n, n_frames, frame_chunk=None) -> Path:
    """A synthetic chute trajectory file (not DEM output) in the DEM writer's format, or with
    ``frame_chunk`` frames per stored chunk."""
    r, y, z, cols = _particles(rng, n, n_frames)
    data = {"radius": ("particle", r.astype(np.float32)),
            "kind": ("particle", np.where(z[0] < 3.5, 1, 0).astype(np.int8)),
            "sim_time": ("frame", 0.5 * np.arange(n_frames)),
            "x": (("frame", "particle"), rng.uniform(0, 10, (n_frames, n)).astype(np.float32)),
            "y": (("frame", "particle"), y.astype(np.float32)),
            "z": (("frame", "particle"), z.astype(np.float32))}
    for k, a in enumerate("xyz"):
        data[f"v{a}"] = (("frame", "particle"), cols[k].astype(np.float32))
    for k, c in enumerate(STRESS):
        data[f"stress_{c}"] = (("frame", "particle"), cols[3 + k].astype(np.float32))
    box = {"xlo": 0.0, "xhi": 10.0, "ylo": -20.0, "yhi": 20.0, "zlo": 0.0, "zhi": 30.0}
    ds = xr.Dataset(data, coords={"frame": np.arange(n_frames), "particle": np.arange(1, n + 1)},
                    attrs={"scene": "inclined_chute", "box": json.dumps(box),
                           "comment": "synthetic benchmark trajectory"})
    if frame_chunk is None:
        return write_trajectory(ds, path)
    chunks = {"frame": frame_chunk, "particle": n}
    return write_netcdf(ds, path, default_encoding(ds, zlib=True, chunks=chunks))


def _read(path, names=None):
    """Load the variables the line grid's fields need (or ``names``)."""
    names = names or ["y", "z", "radius", "kind", "sim_time", "vx", "vy", "vz"] + \
        [f"stress_{c}" for c in STRESS]
    with xr.open_dataset(path) as ds:
        ds[names].load()


#: Real quick-scale DEM trajectories under ``runs/`` (gitignored; present on a machine that ran
#: the campaign), and whether the chute's mirror average is taken.  ``bench/...`` is the campaign's
#: simple shear run with 1000 frames instead of 200, made for this benchmark (not in the catalog):
#: ``granflow run simple_shear --scale quick --set V_wall=1.0 --set t_steady_max=600
#: --set frame_dt=1.5 --set n_frames=1000``.
REAL_TRAJECTORIES = (("inclined_chute_t0.60", True), ("simple_shear_V1.0", False),
                     ("bench/simple_shear_V1.0_n1000", False))


def _row(name, n, n_frames, n_blocks, path, t_read, t_cg):
    return (f"| {name} | {n:,} | {n_frames} | {n_blocks} | {path.stat().st_size / 2**20:.0f} | "
            f"{t_read:.2f} | {t_cg:.2f} | {t_cg / t_read:.1f} |")


def _layouts(path: Path, rewritten: Path):
    """The trajectory as stored and, when the DEM writer now chunks differently (a run written
    before the writer changed), the same data rewritten by :func:`write_trajectory`."""
    with xr.open_dataset(path) as ds:   # closed while timing: an open handle shares its cache
        stored = ds["z"].encoding["chunksizes"][0]
        current = min(trajectory_chunk_frames(ds.sizes["particle"]), ds.sizes["frame"])
    yield f"{stored}-frame chunks as stored", path
    if current != stored:
        with xr.open_dataset(path) as ds:
            write_trajectory(ds.load(), rewritten)
        yield f"rewritten by the current writer, {current}-frame chunks", rewritten


def _real_times(path: Path, out: Path, mirror: bool):
    """(particles, frames), and the median read and coarse-graining times."""
    with xr.open_dataset(path) as ds:
        shape = ds.sizes["particle"], ds.sizes["frame"]
        names = list(required_variables(FieldPlan.from_request(GROUPS), default_grid(ds)))
    coarse_grain_file(path, out, mirror=mirror)
    return shape, *_median_times(lambda: _read(path, names),
                                 lambda: coarse_grain_file(path, out, mirror=mirror), repeat=7)


def bench_end_to_end(rng, tmp: Path) -> str:
    n = 20_000
    rows, t_read, t_cg = [], {}, {}
    cases = ((16, 4), (64, 4), (64, 32))
    paths = {}
    for n_frames, n_blocks in cases:
        if n_frames not in paths:
            paths[n_frames] = _synthetic_chute_file(tmp / f"traj_{n_frames}.nc", rng, n, n_frames)
        path, out = paths[n_frames], tmp / "fields.nc"
        coarse_grain_file(path, out, n_blocks=n_blocks)  # warm the numba and page caches
        t_read[n_frames, n_blocks], t_cg[n_frames, n_blocks] = _median_times(
            lambda path=path: _read(path),
            lambda path=path, out=out, nb=n_blocks: coarse_grain_file(path, out, n_blocks=nb))
        rows.append(_row("synthetic chute", n, n_frames, n_blocks, path,
                         t_read[n_frames, n_blocks], t_cg[n_frames, n_blocks]))
    marginal = (t_cg[64, 4] - t_cg[16, 4]) / (t_read[64, 4] - t_read[16, 4])
    fixed = t_cg[16, 4] - marginal * t_read[16, 4]
    synthetic = [t_cg[k] / t_read[k] for k in cases]
    runs = Path(__file__).resolve().parent.parent / "runs"
    real, dem_ratios = {}, []
    for label, mirror in REAL_TRAJECTORIES:
        path = runs / f"{label}.traj.nc"
        if not path.exists():
            rows.append(f"| {label} (DEM) | not on this machine | | | | | | |")
            continue
        for k, (layout, file) in enumerate(_layouts(path, tmp / "rewritten.nc")):
            shape, *times = _real_times(file, tmp / "fields.nc", mirror)
            if k == 0:
                real[label] = times
            dem_ratios.append(times[1] / times[0])
            rows.append(_row(f"{label} (DEM{', mirrored' if mirror else ''}; {layout})",
                             *shape, 32, file, *times))
    planar = ""
    short, long = real.get("simple_shear_V1.0"), real.get("bench/simple_shear_V1.0_n1000")
    if short and long:
        slope = (long[1] - short[1]) / (long[0] - short[0])
        planar = (f"  Simple shear, 200 against 1000 frames: marginal cost coarse-grain over read "
                  f"**{slope:.1f}x**, fixed cost per file **{short[1] - slope * short[0]:.2f} s** "
                  "(open, graph, the time average's ~90 output variables written to netCDF).")
    return (
        "### End-to-end coarse-graining vs reading the frames\n\n"
        "All fields (on the 97 x 97 line grid for chutes, planes every 0.25 d for planar runs), "
        "time average with standard errors of every field and derived field, masks, written to "
        "netCDF; against loading the same variables (14 for lines, 13 for planes) of the same "
        "frames.  Files in the DEM writer's format (float32, zlib, chunked by frame), page cache "
        "warm; the synthetic chute (every particle inside the grid region: about twice the "
        "kernel work per particle of the real chute) is not DEM output, the DEM rows are "
        "granflow's own runs (a trajectory written before the writer's chunking changed is also "
        "timed as the current writer stores it).\n\n"
        "| trajectory | particles | frames | averaging blocks | file (MiB) | read (s) | "
        "coarse-grain (s) | ratio |\n|---|---|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n\n"
        f"Marginal cost per frame (synthetic, 16 -> 64 frames, 4 blocks), coarse-grain over read: "
        f"**{marginal:.1f}x**, fixed cost per file on the 97 x 97 grid **{fixed:.2f} s**."
        f"{planar}  Goal: ratio <= 2; "
        + (f"on granflow's DEM trajectories **{'met' if max(dem_ratios) <= 2 else 'NOT met'}** "
           f"(largest ratio {max(dem_ratios):.2f}). " if dem_ratios else
           "no DEM trajectory on this machine. ")
        + f"The synthetic rows (ratios {min(synthetic):.1f}-{max(synthetic):.1f}) are cost "
        "probes, not DEM output: 16 frames (a read of well under 0.1 s) and 2 frames per "
        "averaging block are dominated by the fixed cost per file, and every synthetic particle "
        "lies inside the grid region (twice the real chute's kernel work per particle).\n"
    )


def _slope(x, t):
    return float(np.polyfit(np.log(x), np.log(t), 1)[0])


def bench_scaling(rng, tmp: Path) -> str:
    pairs = FieldPlan.from_request("sigma").pairs
    # sizes timed alternately (the machine's speed drifts over seconds), medians of 7
    ns = (25_000, 50_000, 100_000, 200_000)
    inputs = [_particles(rng, n, 4) for n in ns]
    t_n = _median_times(*[lambda a=(y, z, r, cols, pairs): _kernel(*a)
                          for r, y, z, cols in inputs], repeat=7)
    frames = (8, 16, 32, 64)
    r, y, z, cols = _particles(rng, 25_000, max(frames))
    slices = [(y[:f], z[:f], r, np.ascontiguousarray(cols[:, :f]), pairs) for f in frames]
    t_f = _median_times(*[lambda a=a: _kernel(*a) for a in slices], repeat=7)
    mem_frames = (16, 64, 256, 1024)
    paths = {f: _synthetic_chute_file(tmp / f"mem_{f}.nc", rng, 10_000, f, frame_chunk=8)
             for f in mem_frames}
    peaks = {}
    for n_blocks in (32, 4):
        for f in mem_frames:
            tracemalloc.start()
            coarse_grain_file(paths[f], tmp / "mem_out.nc", n_blocks=n_blocks)
            peaks[n_blocks, f] = tracemalloc.get_traced_memory()[1] / 2**20
            tracemalloc.stop()
    return (
        "### Cost versus particles and frames\n\n"
        "Fused kernel, all fields, 97 x 97 grid.\n\n"
        "| particles (4 frames) | " + " | ".join(f"{n:,}" for n in ns) + " |\n|---|"
        + "---|" * len(ns) + "\n| time (ms) | " + " | ".join(f"{1e3 * t:.1f}" for t in t_n)
        + f" |\n\nFitted exponent in particles: **{_slope(ns, t_n):.2f}**.\n\n"
        "| frames (25,000 particles) | " + " | ".join(str(f) for f in frames) + " |\n|---|"
        + "---|" * len(frames) + "\n| time (ms) | " + " | ".join(f"{1e3 * t:.1f}" for t in t_f)
        + f" |\n\nFitted exponent in frames: **{_slope(frames, t_f):.2f}**.\n\n"
        "Peak traced memory (tracemalloc, numpy buffers included) of `coarse_grain_file`, 10,000 "
        "particles, 8 frames per stored chunk, all fields on the 97 x 97 grid:\n\n"
        "| averaging blocks | " + " | ".join(f"{f} frames" for f in mem_frames) + " |\n|---|"
        + "---|" * len(mem_frames) + "\n"
        + "".join(f"| {nb}{' (default)' if nb == 32 else ''} | "
                  + " | ".join(f"{peaks[nb, f]:.0f} MiB" for f in mem_frames) + " |\n"
                  for nb in (32, 4))
        + "\nWith the default 32 blocks the block means and their derived fields dominate (about "
        "10 MiB per block on this grid), independent of the number of frames.\n"
    )


def run() -> str:
    rng = np.random.default_rng(3)
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        parts = [bench_kernel(rng), bench_end_to_end(rng, Path(tmp)), bench_scaling(rng, Path(tmp))]
    note = (f"Load average at the start: {load:.1f} on {os.cpu_count()} cores (shared with other "
            "jobs); under load, absolute times vary by up to 2x between runs.  Compared methods run "
            "alternately, so their ratios see the same load.\n\n")
    return "## coarse: coarse-graining\n\n" + note + "\n".join(parts)
