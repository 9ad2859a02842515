"""granflow's netCDF files of every kind pass the IOOS compliance checker's CF suite of the version
they declare, with no issue at any priority; the checker itself catches a bad unit and the
64-bit integers of CF before 1.9.

The checker runs offline from its PyPI wheels (cf-units bundles UDUNITS-2), so nothing here needs
a system library.
"""

import dataclasses
import warnings

import numpy as np
import pytest
import xarray as xr
from datasets import synthetic_runs, synthetic_trajectory

from granflow.calibrate import CalibrationSettings, calibrate, pool_planar
from granflow.coarse import coarse_grain_file
from granflow.dem.snapshot import snapshot
from granflow.dem.trajectory import assemble, save_block, write_trajectory
from granflow.io import CF_CONVENTIONS, cf_global_attrs, write_netcdf
from granflow.solver import SolverSettings, solve_chute
from granflow.solver.problems.synthetic_chute import synthetic_chute

SUITE = "cf:" + CF_CONVENTIONS.removeprefix("CF-")


@pytest.fixture(scope="module")
def checker():
    """``issues(path, suite) -> list of 'check: message'`` for every failed check.

    The checker keeps a per-dataset cache of its geophysical variables but stores it under
    ``str(ds)`` and looks it up under ``ds``, so it never hits and a file of ~100 variables
    takes a minute; keyed as it stores, the same results come in a fifth of the time.
    """
    from compliance_checker.cf import cf_base
    from compliance_checker.cf import util as cfutil
    from compliance_checker.runner import CheckSuite

    def find_geophysical_vars(self, ds, refresh=False):
        key = str(ds)
        if refresh or key not in self._geophysical_vars:
            self._geophysical_vars[key] = cfutil.get_geophysical_variables(ds)
        return self._geophysical_vars[key]

    suite = CheckSuite()
    with warnings.catch_warnings():  # the IOOS SOS plugins announce their deprecation
        warnings.simplefilter("ignore", DeprecationWarning)
        suite.load_all_available_checkers()

    def issues(path, name=SUITE):
        ds = suite.load_dataset(str(path))
        try:
            results, crashed = suite.run_all(ds, [name], skip_checks=[])[name]
        finally:
            ds.close()
        assert not crashed, crashed
        summary = suite.build_structure(name, suite.scores(results), str(path), 1)
        return [f"{r.name}: {m}" for r in summary["all_priorities"] if r.value[0] < r.value[1]
                for m in (r.msgs or ["(no message)"])]

    with pytest.MonkeyPatch.context() as mp:
        if hasattr(cf_base.CFBaseCheck, "_find_geophysical_vars"):
            mp.setattr(cf_base.CFBaseCheck, "_find_geophysical_vars", find_geophysical_vars)
        yield issues


def _dem_trajectory(path):
    """A trajectory as the DEM runner writes it (frame blocks assembled with the runner's
    labels), from the synthetic particle data of the coarse-graining tests."""
    traj = synthetic_trajectory(n_frames=6)
    per_particle = [n for n in traj.data_vars if traj[n].dims == ("frame", "particle")]
    frames = [{n: traj[n].values[i] for n in per_particle} for i in range(traj.sizes["frame"])]
    block = path.parent / "block.npz"
    save_block(block, frames, steps=[1000 * (i + 1) for i in range(len(frames))],
               times=traj.sim_time.values.tolist())
    static = {"particle": traj.particle.values.astype(np.int64), "kind": traj.kind.values,
              "radius": traj.radius.values}
    attrs = {**traj.attrs, **cf_global_attrs("synthetic trajectory", "tests", "test")}
    return write_trajectory(assemble([block], static, attrs), path)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """One file of every kind granflow writes, from its own writers on small synthetic data."""
    tmp = tmp_path_factory.mktemp("cf")
    traj = _dem_trajectory(tmp / "run.traj.nc")
    cal = calibrate(pool_planar(synthetic_runs()),
                    dataclasses.replace(CalibrationSettings(), n_boot=4))
    return {
        "trajectory": traj,
        "fields": coarse_grain_file(traj, tmp / "run.fields.nc", n_blocks=2),
        "snapshot": snapshot(traj, tmp / "run.snapshot.nc"),
        "calibration": write_netcdf(cal, tmp / "calibration.nc"),
        "solver": write_netcdf(solve_chute(synthetic_chute(0.6), 0.6,
                                           SolverSettings(ny=6, nz=12, gdot_reg=0.1)),
                               tmp / "solver.nc"),
        "solver_free_surface": write_netcdf(
            solve_chute(synthetic_chute(0.6), 0.6,
                        SolverSettings(ny=6, nz=12, gdot_reg=0.1, top="free_surface")),
            tmp / "solver_free_surface.nc"),
    }


@pytest.mark.parametrize("kind", ["trajectory", "fields", "snapshot", "calibration", "solver",
                                  "solver_free_surface"])
def test_every_kind_of_file_passes_the_cf_checker(files, checker, kind):
    with xr.open_dataset(files[kind]) as ds:
        assert ds.attrs["Conventions"] == CF_CONVENTIONS
    assert checker(files[kind]) == []


def test_the_checker_catches_a_bad_unit(tmp_path, checker):
    ds = xr.Dataset({"phi": ("z", [0.5, 0.6], {"long_name": "packing fraction",
                                               "units": "furlong_per_d"})},
                    coords={"z": ("z", [0.0, 1.0], {"long_name": "height", "units": "1"})},
                    attrs=cf_global_attrs("bad", "tests", "test"))
    ds.to_netcdf(tmp_path / "bad.nc")
    assert any("furlong_per_d" in line for line in checker(tmp_path / "bad.nc"))


def test_the_checker_refuses_int64_before_cf_1_9(tmp_path, checker):
    """What the files held before granflow wrote int32: 64-bit integers under CF-1.8."""
    ds = xr.Dataset({"step": ("frame", np.array([1, 2], dtype=np.int64),
                              {"long_name": "LAMMPS time step", "units": "1"})},
                    attrs={**cf_global_attrs("int64", "tests", "test"), "Conventions": "CF-1.8"})
    ds.to_netcdf(tmp_path / "int64.nc")
    assert any("int64" in line for line in checker(tmp_path / "int64.nc", "cf:1.8"))
