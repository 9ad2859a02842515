"""analysis/calibrate.py end to end on synthetic field files."""

import importlib.util
from pathlib import Path

import numpy as np
import xarray as xr
from datasets import PLANTED, synthetic_runs

from granflow.io import write_netcdf

SCRIPT = Path(__file__).resolve().parent.parent / "analysis" / "calibrate.py"


def load_script():
    spec = importlib.util.spec_from_file_location("analysis_calibrate", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_script_writes_calibration_and_table(tmp_path):
    files = [write_netcdf(ds, tmp_path / f"{name}.nc") for name, ds in synthetic_runs().items()]
    out, table = tmp_path / "out" / "calibration.nc", tmp_path / "out" / "table.md"
    load_script().main([*map(str, files), "--out", str(out), "--table", str(table),
                        "--n-boot", "20"])
    with xr.open_dataset(out) as cal:
        assert cal.sizes["run"] == len(files) and cal.sizes["boot"] == 20
        np.testing.assert_allclose(cal["f3_coefficient"], PLANTED.f3.coefficients, rtol=1e-7)
    assert table.read_text().startswith("| quantity | granflow | Kim & Kamrin 2023 |")
