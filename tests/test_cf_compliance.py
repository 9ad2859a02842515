"""granflow's netCDF files pass the CF checker (cfchecker, offline, with empty name tables).

Needs the UDUNITS-2 C library (Debian: libudunits2-0); ``.ci/run`` installs it, elsewhere the
test is skipped with that reason.
"""

import subprocess
import sys
from pathlib import Path

import pytest
from coarse_fixtures import synthetic_trajectory

from granflow.coarse import coarse_grain_file
from granflow.io import cf_global_attrs

TABLES = Path(__file__).parent / "data" / "cf_tables"
CATALOG = Path(__file__).resolve().parent.parent / "catalog"


def cfchecks(path: Path) -> str:
    try:
        import cfchecker.cfchecks  # noqa: F401  (fails without the UDUNITS-2 library)
    except (ImportError, FileNotFoundError, OSError) as exc:
        pytest.skip(f"cfchecker unavailable: {exc}")
    proc = subprocess.run(
        [sys.executable, "-m", "cfchecker.cfchecks", "-s", str(TABLES / "standard_name_table.xml"),
         "-a", str(TABLES / "area_type_table.xml"), "-r", str(TABLES / "region_name_table.xml"),
         str(path)], capture_output=True, text=True)
    return proc.stdout + proc.stderr


def assert_no_errors(report: str):
    assert "ERRORS detected: 0" in report, "\n".join(
        ln for ln in report.splitlines() if "ERROR" in ln)


def test_trajectory_and_fields_files_pass_the_cf_checker(tmp_path):
    traj = synthetic_trajectory()
    traj.attrs.update(cf_global_attrs("synthetic trajectory", "tests", "test"))
    src = tmp_path / "traj.nc"
    from granflow.dem.trajectory import write_trajectory

    write_trajectory(traj, src)
    assert_no_errors(cfchecks(src))
    assert_no_errors(cfchecks(coarse_grain_file(src, tmp_path / "fields.nc")))


def test_a_sample_of_the_committed_catalog_passes_the_cf_checker():
    """One file of every kind (fields, snapshot, calibration, solver)."""
    files = [sorted(kind.glob("*.nc"))[0] for kind in sorted(CATALOG.iterdir())
             if kind.is_dir() and any(kind.glob("*.nc"))]
    if not files:
        pytest.skip("the catalog holds no netCDF files yet")
    for path in files:
        assert_no_errors(cfchecks(path))


def test_the_checker_catches_a_bad_unit(tmp_path):
    import xarray as xr

    ds = xr.Dataset({"phi": ("z", [0.5, 0.6], {"long_name": "packing fraction", "units": "furlong_per_d"})},
                    coords={"z": ("z", [0.0, 1.0], {"long_name": "height", "units": "1"})},
                    attrs=cf_global_attrs("bad", "tests", "test"))
    bad = tmp_path / "bad.nc"
    ds.to_netcdf(bad)
    assert "ERRORS detected: 0" not in cfchecks(bad)
