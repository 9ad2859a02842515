"""Coarse-graining from file to file: open a stored trajectory lazily with only the variables a
request reads, and write the fields atomically with the trajectory's attributes and provenance."""

from __future__ import annotations

from pathlib import Path

import xarray as xr

from granflow.coarse.api import coarse_grain, coarse_grain_average
from granflow.coarse.averaging import MIN_SHEAR, WALL_DISTANCE
from granflow.coarse.fields import GROUPS, FieldPlan
from granflow.coarse.grids import CoarseGrid
from granflow.coarse.request import default_grid, required_variables
from granflow.io import (
    cf_global_attrs,
    check_writable,
    default_encoding,
    trajectory_chunk_frames,
    write_netcdf,
)


def open_trajectory(path, fields=GROUPS, grid: CoarseGrid | None = None,
                    frames_per_chunk: int | None = None) -> xr.Dataset:
    """Open a trajectory lazily with only the variables ``fields`` need (the others are dropped
    before anything is read), chunked along frames; ``radius``, ``kind`` and ``sim_time`` are
    read at once.

    ``frames_per_chunk`` defaults to the multiple of the file's own frame chunking closest to the
    DEM writer's (:func:`granflow.io.trajectory_chunk_frames`), so that no stored chunk is
    decompressed twice.
    """
    # one open: nothing is read until the variables are chunked; the netCDF4 engine, so that a
    # file of another format fails with an OSError that names it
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
        # computation for each later use), the others chunked along frames
        small = {n: traj.variables[n].load().data for n in ("radius", "kind", "sim_time")
                 if n in traj.variables}
        traj = traj.chunk({"frame": frames_per_chunk, "particle": -1})
        for n, values in small.items():
            traj.variables[n].data = values
    except Exception:
        lazy.close()
        raise
    traj.set_close(lazy.close)
    return traj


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
        scheduler).  The result does not depend on it.

    Returns
    -------
    Path
        ``out_path``.
    """
    check_writable(out_path, inputs=(trajectory_path,))
    with open_trajectory(trajectory_path, fields, grid, frames_per_chunk) as traj:
        if frames is not None:
            traj = traj.isel(frame=frames)
        if per_frame:
            fields_ds = coarse_grain(traj, grid, fields, kinds)
        else:
            fields_ds = coarse_grain_average(traj, grid, fields, kinds, n_blocks, mirror,
                                             wall_distance, min_shear, scheduler)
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
