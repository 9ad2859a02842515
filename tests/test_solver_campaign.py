"""Solver entries for the catalog (what ``make figures`` computes), on SYNTHETIC chute fields."""

import dataclasses

import pytest
import xarray as xr
from datasets import solver_chute_entry, synthetic_runs

from granflow import catalog
from granflow.calibrate import CalibrationSettings, calibrate, pool_planar
from granflow.catalog import CatalogError
from granflow.io import write_netcdf
from granflow.rheology.parameters import PAPER, from_calibration
from granflow.workflow import solve_catalog
from granflow.workflow import solver_entry_name as entry_name


def add_synthetic_chute(root, tmp, angle, scale=1.0):
    path = write_netcdf(solver_chute_entry(angle, scale), tmp / f"dem{scale}.nc")
    return catalog.add(path, replace=True, root=root)


def add_calibration(root, tmp, n_boot=4):
    """A calibration of the SYNTHETIC planted runs, registered as the catalog's own."""
    cal = calibrate(pool_planar(synthetic_runs()),
                    dataclasses.replace(CalibrationSettings(), n_boot=n_boot))
    path = write_netcdf(cal, tmp / f"calibration{n_boot}.nc")
    return catalog.add(path, kind="calibration", name="calibration_quick", replace=True,
                       root=root)


def quiet(*_):
    pass


def test_missing_solver_entries_are_computed_once_and_redone_when_dem_changes(root, tmp_path):
    add_synthetic_chute(root, tmp_path, 0.60)
    variants = ("second_order", "first_order")
    done = solve_catalog(variants, root=root, log=quiet, sources=("paper",))
    assert done == [entry_name(v, 0.60, "paper") for v in variants]
    assert done == ["solver_paper_second_order_t0.60", "solver_paper_first_order_t0.60"]
    assert catalog.verify(root) == []
    dem = catalog.load_index(root)["inclined_chute_t0.60"]
    for v in variants:
        ds = xr.load_dataset(root / catalog.load_index(root)[entry_name(v, 0.60, "paper")].file)
        assert ds.attrs["variant"] == v and ds.attrs["dem_sha256"] == dem.sha256
        assert ds.attrs["converged"] == 1 and ds.attrs["parameter_source"] == "paper"
    assert solve_catalog(variants, root=root, log=quiet, sources=("paper",)) == []
    add_synthetic_chute(root, tmp_path, 0.60, scale=1.01)  # new DEM fields for that angle
    assert solve_catalog(variants, root=root, log=quiet, sources=("paper",)) == done


def test_own_calibration_is_the_default_and_a_new_calibration_makes_entries_stale(root, tmp_path):
    flat = ("traction",)  # the free-surface entries: the test below
    add_synthetic_chute(root, tmp_path, 0.60)
    with pytest.raises(CatalogError, match="no calibration_quick.*granflow calibrate --register"):
        solve_catalog(("second_order",), root=root, log=quiet)
    cal = add_calibration(root, tmp_path)
    done = solve_catalog(("second_order",), root=root, log=quiet, tops=flat)
    assert done == ["solver_second_order_t0.60", "solver_paper_second_order_t0.60"]
    own = xr.load_dataset(root / catalog.load_index(root)["solver_second_order_t0.60"].file)
    ref = xr.load_dataset(root / catalog.load_index(root)["solver_paper_second_order_t0.60"].file)
    assert own.attrs["parameter_source"] == "calibration"
    assert own.attrs["calibration_entry"] == "calibration_quick"
    assert own.attrs["calibration_sha256"] == cal.sha256
    # the calibration's functions, not the paper's, made the result
    planted = from_calibration(xr.load_dataset(root / cal.file))
    assert planted.f1.coefficients != PAPER.f1.coefficients
    assert float(abs(own["v_x"] - ref["v_x"]).max()) > 1e-3 * float(abs(ref["v_x"]).max())
    assert solve_catalog(("second_order",), root=root, log=quiet, tops=flat) == []
    add_calibration(root, tmp_path, n_boot=5)  # another calibration: only its solutions redone
    assert solve_catalog(("second_order",), root=root, log=quiet,
                         tops=flat) == ["solver_second_order_t0.60"]


def test_a_diverging_case_is_reported_its_stale_entry_removed_and_the_rest_solved(
        root, tmp_path, monkeypatch):
    import granflow.workflow as workflow
    from granflow.solver.diagnostics import SolverDivergence

    add_synthetic_chute(root, tmp_path, 0.60)
    variants = ("second_order", "first_order")
    solve_catalog(variants, root=root, log=quiet, sources=("paper",))
    add_synthetic_chute(root, tmp_path, 0.60, scale=1.01)  # both entries now out of date
    real = workflow.solve_case

    def diverges_for_first_order(angle, settings, source, root, theta="dem"):
        if settings.variant == "first_order":
            raise SolverDivergence("Newton stopped (planted)", {})
        return real(angle, settings, source, root, theta)

    monkeypatch.setattr(workflow, "solve_case", diverges_for_first_order)
    logged = []
    done = solve_catalog(variants, root=root, log=logged.append, sources=("paper",))
    assert done == ["solver_paper_second_order_t0.60"]
    assert any("solver_paper_first_order_t0.60: not solved" in m and "planted" in m
               for m in logged)
    assert "solver_paper_first_order_t0.60" not in catalog.load_index(root)
    assert catalog.verify(root) == []


def test_missing_asks_once_per_angle_for_the_calibration_free_surfaces_beside_the_flat_tops(
        root, tmp_path, monkeypatch):
    import granflow.workflow as workflow
    from granflow.solver.diagnostics import SolverDivergence

    add_synthetic_chute(root, tmp_path, 0.60)
    second = write_netcdf(solver_chute_entry(0.60, 1.01), tmp_path / "seed2.nc")
    catalog.add(second, name="inclined_chute_t0.60_seed2", root=root)  # two runs, one angle
    asked = []

    def planted(angle, settings, source, root, theta="dem"):
        asked.append(entry_name(settings.variant, angle, source, settings.top, theta))
        raise SolverDivergence("planted", {})

    monkeypatch.setattr(workflow, "solve_case", planted)
    assert solve_catalog(("second_order", "first_order"), root=root, log=quiet) == []
    assert asked == ["solver_second_order_t0.60", "solver_first_order_t0.60",
                     "solver_free_surface_second_order_t0.60",
                     "solver_free_surface_first_order_t0.60",
                     "solver_paper_second_order_t0.60", "solver_paper_first_order_t0.60"]


@pytest.mark.slow
def test_free_surface_entries_follow_the_calibration_and_the_dem_fields(root, tmp_path):
    from granflow.solver.settings import SolverSettings
    from granflow.workflow import solve_to_file

    # the bookkeeping is tested, not the solution: a small grid, a coarse regularisation
    small = SolverSettings(ny=6, nz=10, gdot_reg=0.1, solver_options={"tol": 1e-6})
    add_synthetic_chute(root, tmp_path, 0.60)
    cal = add_calibration(root, tmp_path)
    free = entry_name("second_order", 0.60, "calibration", "free_surface")
    paper_free = entry_name("second_order", 0.60, "paper", "free_surface")
    assert (free, paper_free) == ("solver_free_surface_second_order_t0.60",
                                  "solver_paper_free_surface_second_order_t0.60")
    solve = lambda: solve_catalog(("second_order",), root=root, log=quiet, settings=small)
    done = solve()  # the calibration's free surface is made; the paper's only where it exists
    assert done == ["solver_second_order_t0.60", free, "solver_paper_second_order_t0.60"]
    ds = xr.load_dataset(root / catalog.load_index(root)[free].file)
    assert ds.attrs["top"] == "free_surface" and "h" in ds
    assert ds.attrs["calibration_sha256"] == cal.sha256
    solve_to_file(0.60, dataclasses.replace(small, top="free_surface"), "paper",
                  tmp_path / "paper_free.nc", register=True, root=root)
    assert solve() == []
    add_calibration(root, tmp_path, n_boot=5)  # a recalibration: both of its entries are stale
    assert solve() == ["solver_second_order_t0.60", free]
    assert xr.load_dataset(root / catalog.load_index(root)[free].file).attrs[
        "calibration_sha256"] == catalog.load_index(root)["calibration_quick"].sha256
    add_synthetic_chute(root, tmp_path, 0.60, scale=1.01)  # new DEM fields: every entry stale
    assert solve() == ["solver_second_order_t0.60", free, "solver_paper_second_order_t0.60",
                       paper_free]
    assert catalog.verify(root) == []
