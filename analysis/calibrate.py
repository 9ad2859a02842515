"""Calibrate the second-order model (Section 2.3) from planar coarse-grained field files.

Command::

    .venv/bin/python analysis/calibrate.py FIELDS.nc [FIELDS.nc ...] --out out/calibration.nc \
        [--table out/calibration_table.md] [--n-boot 200] [--seed 0]

Each file holds one run's time-averaged planar fields (docs/DATA_MODEL.md section 2) with the
geometry in its ``geometry`` or ``scene`` attribute; the run is named by its ``run`` attribute or
else the file name.  Writes the calibration Dataset (netCDF, atomically) and the generated
comparison table against the paper.  Once the catalog exists it will supply the runs instead.

Cost: about 3 cpu-seconds for 10,000 profile points (100 runs) with 200 bootstrap replicates,
peak memory about 300 MB; both grow as points x replicates.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import xarray as xr

from granflow.calibrate import CalibrationSettings, calibrate, comparison_table, pool_planar
from granflow.io import check_writable, write_netcdf


def main(argv=None) -> xr.Dataset:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fields", nargs="+", type=Path, help="planar field netCDF files")
    parser.add_argument("--out", type=Path, required=True, help="calibration netCDF to write")
    parser.add_argument("--table", type=Path, help="markdown comparison table to write")
    parser.add_argument("--n-boot", type=int, default=CalibrationSettings.n_boot)
    parser.add_argument("--seed", type=int, default=CalibrationSettings.seed)
    args = parser.parse_args(argv)
    for path in (args.out, args.table):
        if path is not None:
            check_writable(path)
    runs = {}
    for path in args.fields:
        ds = xr.load_dataset(path)
        name = ds.attrs.get("run", path.stem)
        if name in runs:
            raise SystemExit(f"two field files name the run {name!r}")
        runs[name] = ds
    settings = dataclasses.replace(CalibrationSettings(), n_boot=args.n_boot, seed=args.seed)
    cal = calibrate(pool_planar(runs), settings)
    cal.attrs["input_files"] = " ".join(str(p) for p in args.fields)
    write_netcdf(cal, args.out)
    if args.table is not None:
        args.table.parent.mkdir(parents=True, exist_ok=True)
        args.table.write_text(comparison_table(cal))
    return cal


if __name__ == "__main__":
    main()
