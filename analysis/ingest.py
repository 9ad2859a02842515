"""Coarse-grain finished campaign runs and register them in the catalog.

Usage::

    python analysis/ingest.py [--only LABEL ...] [--replace] [--scheduler SPEC]

For every run of ``analysis/campaign.py`` whose trajectory exists in ``runs/`` and has no
catalog entry yet: coarse-grain it on the paper's grid (planes every 0.25 d; the chute's
97 x 97 lines, averaged with its y -> -y mirror image; the antisymmetric stress too where the
run extracted torques), record whether the flow drifted over the averaging window
(``window_drift``: the two halves compared, :mod:`granflow.coarse.stationarity`), add the
fields and the last frame under the names :func:`granflow.catalog.entry_name` gives them
(``<label>`` and ``<label>_snapshot``: the campaign's labels are those names).  Cost: a few
seconds per run (7 s for a quick chute run on 2 cores).
``--scheduler`` says where the coarse-graining computes
(:func:`granflow.coarse.scheduler.open_scheduler`: ``threads``, ``local[:N]`` for a
dask.distributed LocalCluster, or a scheduler's address).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import xarray as xr  # noqa: E402
from campaign import RUNS, RUNS_DIR, trajectory  # noqa: E402

from granflow import catalog  # noqa: E402
from granflow.coarse import GROUPS, coarse_grain_file  # noqa: E402
from granflow.coarse.scheduler import open_scheduler  # noqa: E402
from granflow.coarse.stationarity import window_drift  # noqa: E402
from granflow.dem.measure import lowest_mobile_height, wall_pressure_summary  # noqa: E402
from granflow.dem.snapshot import snapshot  # noqa: E402
from granflow.io import default_encoding, json_attr, write_netcdf  # noqa: E402


def ingest(label: str, scene: str, replace: bool = False, scheduler=None) -> None:
    traj = trajectory(label)
    fields = RUNS_DIR / f"{label}.fields.nc"
    with xr.open_dataset(traj) as t:
        extra = wall_pressure_summary(t) | lowest_mobile_height(t)
        # the antisymmetric stress where the run extracted torques (the symmetry check)
        groups = GROUPS + (("sigma_a",) if "stress_antisym_xy" in t else ())
    mirror = scene == "inclined_chute"
    coarse_grain_file(traj, fields, fields=groups, mirror=mirror, scheduler=scheduler)
    extra["window_drift"] = json_attr(window_drift(traj, mirror=mirror))
    # measured wall pressure / lowest mobile layer travel with the fields; compressed for the
    # catalog (a chute's 97 x 97 fields: 7.1 MB plain, 3.6 MB with zlib)
    ds = xr.load_dataset(fields)
    if not ds["valid"].any():
        # a jammed run (walls holding the weight) or one far too short: nothing to calibrate on
        print(f"[ingest] {label}: no point passes the cuts (jammed or never sheared?); "
              "not added to the catalog", flush=True)
        return
    ds.attrs.update(extra)
    write_netcdf(ds, fields, default_encoding(ds, zlib=True))
    entry = catalog.add(fields, replace=replace)
    print(f"[ingest] {entry.name}: {entry.file}", flush=True)
    snap = snapshot(traj, RUNS_DIR / f"{label}.snapshot.nc")
    entry = catalog.add(snap, kind="dem_snapshot", replace=replace)
    print(f"[ingest] {entry.name}: {entry.file}", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--replace", action="store_true")
    ap.add_argument("--scheduler", default=None)
    args = ap.parse_args(argv)
    present = catalog.load_index()
    with open_scheduler(args.scheduler) as where:
        for label, scene, _ in RUNS:
            if args.only is not None and label not in args.only:
                continue
            if not trajectory(label).exists() or (label in present and not args.replace):
                continue
            ingest(label, scene, args.replace, where)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
