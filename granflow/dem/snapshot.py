"""One frame of a trajectory, small enough for the catalog (the particle pictures of Figs. 2, 10)."""

from __future__ import annotations

from pathlib import Path

import xarray as xr

from granflow.io import cf_global_attrs, default_encoding, write_netcdf

SNAPSHOT_VARIABLES = ("x", "y", "z", "vx", "vy", "vz", "radius", "kind")


def snapshot(trajectory_path, out_path, frame: int = -1) -> Path:
    """Write positions, velocities, radii and kinds of one frame, with the run's provenance.

    Parameters
    ----------
    trajectory_path, out_path : path
        Trajectory netCDF (``docs/DATA_MODEL.md`` section 1) and the snapshot file to write.
    frame : int
        Frame position (default: the last).
    """
    with xr.open_dataset(trajectory_path) as traj:
        keep = [v for v in SNAPSHOT_VARIABLES if v in traj.variables]
        snap = traj[keep].isel(frame=frame).load()
    snap = snap.drop_vars([c for c in ("frame",) if c in snap.coords])
    attrs = dict(traj.attrs)
    attrs.pop("lammps_input", None)
    attrs.update(cf_global_attrs(
        title=f"particle snapshot of {attrs.get('scene', 'a DEM run')}",
        source=f"granflow.dem.snapshot from {Path(trajectory_path).name}",
        history=f"granflow snapshot {Path(trajectory_path).name} frame {frame}"))
    attrs["snapshot_sim_time"] = float(snap["sim_time"]) if "sim_time" in snap else float("nan")
    snap.attrs = attrs
    return write_netcdf(snap, out_path, default_encoding(snap, float32=True, zlib=True))
