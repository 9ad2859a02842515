"""Coarse-graining from file to file: open a stored trajectory lazily with only the variables a
request reads, and write the fields atomically with the trajectory's attributes and provenance."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from granflow.coarse.api import coarse_grain, coarse_grain_average
from granflow.coarse.averaging import MIN_SHEAR, WALL_DISTANCE
from granflow.coarse.fields import GROUPS, FieldPlan
from granflow.coarse.grids import CoarseGrid
from granflow.coarse.request import default_grid, required_variables
from granflow.coarse.scheduler import default_threads
from granflow.io import (
    cf_global_attrs,
    check_writable,
    chunk_cache,
    default_encoding,
    trajectory_chunk_frames,
    write_netcdf,
)

#: Largest time average computed eagerly (:func:`coarse_grain_file`), in bytes of the values it
#: reads: below it, dask's graph, scheduler and chunked reads cost more than overlapping the
#: reads with the kernels saves.
EAGER_BYTES = 2**25


def _open_needed(path, fields, grid: CoarseGrid | None,
                 frames_per_chunk: int | None) -> tuple[xr.Dataset, int]:
    """The trajectory with only the variables ``fields`` need (the others dropped before
    anything is read), unread but for ``radius``, ``kind`` and ``sim_time``, and its frames
    per chunk (:func:`open_trajectory`)."""
    # one open: nothing is read until the variables are loaded; the netCDF4 engine, so that a
    # file of another format fails with an OSError that names it; a chunk cache of one chunk,
    # so that memory does not grow with the frames read
    with chunk_cache():
        lazy = xr.open_dataset(path, engine="netcdf4")
    try:
        if frames_per_chunk is None:
            stored = (lazy["z"].encoding.get("chunksizes") or (1,))[0] if "z" in lazy else 1
            target = trajectory_chunk_frames(lazy.sizes.get("particle", 1))
            frames_per_chunk = stored * max(1, round(target / stored))
        grid = default_grid(xr.Dataset(attrs=lazy.attrs)) if grid is None else grid
        keep = set(required_variables(FieldPlan.from_request(fields), grid)) | {"frame",
                                                                                "particle"}
        traj = lazy.drop_vars(sorted(set(lazy.variables) - keep))
        # the small one-dimensional variables in memory at once (rather than one dask
        # computation for each later use)
        for n in ("radius", "kind", "sim_time"):
            if n in traj.variables:
                traj.variables[n].load()
    except Exception:
        lazy.close()
        raise
    traj.set_close(lazy.close)
    return traj, frames_per_chunk


def window_chunks(n_frames: int, frames_per_chunk: int, frames: slice | None = None) -> tuple:
    """Frames per chunk of the window ``frames`` of ``n_frames`` frames chunked every
    ``frames_per_chunk``: each chunk's frames in the window stay one chunk, as when dask slices
    the chunked frames."""
    chunk = np.arange(n_frames) // frames_per_chunk
    if frames is not None:
        chunk = chunk[frames]
    edges = np.flatnonzero(np.diff(chunk)) + 1
    return tuple(int(c) for c in np.diff(np.concatenate([[0], edges, [chunk.size]])))


def _chunk_frames(traj: xr.Dataset, chunks: tuple) -> xr.Dataset:
    """``traj`` chunked along frames, the small variables left in memory."""
    small = {n: traj.variables[n].data for n in ("radius", "kind", "sim_time")
             if n in traj.variables}
    out = traj.chunk({"frame": chunks, "particle": -1})
    for n, values in small.items():
        out.variables[n].data = values
    out.set_close(traj.close)
    return out


def open_trajectory(path, fields=GROUPS, grid: CoarseGrid | None = None,
                    frames_per_chunk: int | None = None) -> xr.Dataset:
    """Open a trajectory lazily with only the variables ``fields`` need (the others are dropped
    before anything is read), chunked along frames; ``radius``, ``kind`` and ``sim_time`` are
    read at once.

    ``frames_per_chunk`` defaults to the multiple of the file's own frame chunking closest to the
    DEM writer's (:func:`granflow.io.trajectory_chunk_frames`), so that no stored chunk is
    decompressed twice.
    """
    traj, frames_per_chunk = _open_needed(path, fields, grid, frames_per_chunk)
    try:
        return _chunk_frames(traj, window_chunks(traj.sizes["frame"], frames_per_chunk))
    except Exception:
        traj.close()
        raise


def coarse_grain_file(trajectory_path, out_path, grid: CoarseGrid | None = None, fields=GROUPS,
                      kinds=None, frames: slice | None = None, mirror: bool = False,
                      n_blocks: int = 32, wall_distance: float = WALL_DISTANCE,
                      min_shear: float = MIN_SHEAR, frames_per_chunk: int | None = None,
                      per_frame: bool = False, scheduler=None) -> Path:
    """Coarse-grain a stored trajectory into a fields file (atomic write; nothing on error).

    Parameters
    ----------
    trajectory_path, out_path : path
        Input trajectory netCDF and output fields netCDF.
    grid, fields, kinds
        As :func:`granflow.coarse.coarse_grain`.
    frames : slice, optional
        Frame positions of the steady window (default all frames).
    mirror, n_blocks, wall_distance, min_shear
        As :func:`granflow.coarse.time_average`.
    frames_per_chunk : int, optional
        Frames per dask chunk (memory ~ this times the particle count times the columns); see
        :func:`open_trajectory`.
    per_frame : bool
        Write the instantaneous fields of every frame instead of the time average.
    scheduler : optional
        Where the time average is computed: what
        :func:`granflow.coarse.scheduler.open_scheduler` yields (default: dask's configured
        scheduler).  The result does not depend on it.  Where it is dask's local threads by
        default (:func:`granflow.coarse.scheduler.default_threads`) and the values the average
        reads take at most :data:`EAGER_BYTES`, the trajectory is read at once and its chunks'
        tasks run in this thread without dask (``frame_chunks`` of
        :func:`granflow.coarse.coarse_grain_average`): the same result to the bit.

    Returns
    -------
    Path
        ``out_path``.
    """
    check_writable(out_path, inputs=(trajectory_path,))
    traj, frames_per_chunk = _open_needed(trajectory_path, fields, grid, frames_per_chunk)
    with traj:
        chunks = window_chunks(traj.sizes["frame"], frames_per_chunk, frames)
        steady = traj if frames is None else traj.isel(frame=frames)
        if per_frame:
            fields_ds = coarse_grain(_chunk_frames(steady, chunks), grid, fields, kinds)
        else:
            # a small trajectory at once, in this thread: the same tasks, without dask
            eager = default_threads(scheduler) and steady.nbytes <= EAGER_BYTES
            fields_ds = coarse_grain_average(
                steady.load() if eager else _chunk_frames(steady, chunks), grid, fields, kinds,
                n_blocks, mirror, wall_distance, min_shear, scheduler,
                frame_chunks=chunks if eager else None)
        attrs = dict(traj.attrs)
        old_history = attrs.pop("history", "")
        attrs.update(fields_ds.attrs)
        attrs.update(cf_global_attrs(
            title=f"coarse-grained fields of {attrs.get('scene', 'a DEM run')}",
            source=f"granflow.coarse from {Path(trajectory_path).name}",
            history=f"granflow coarse-grain {Path(trajectory_path).name}"))
        if old_history:
            attrs["history"] += "\n" + old_history
        attrs["source_trajectory"] = Path(trajectory_path).name  # no paths of this machine
        fields_ds.attrs = attrs
        # uncompressed: a fields file is small, and HDF5's per-variable zlib cost dominates
        return write_netcdf(fields_ds, out_path, default_encoding(fields_ds, zlib=False))
