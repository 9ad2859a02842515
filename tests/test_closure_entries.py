"""``granflow solve --theta closure`` (issue #18).

On SYNTHETIC chute fields: how ``--missing`` treats the entries (made once, remade when a planar
run the closure rests on or the objective of its fit changes; the predictive solve replaced by a plain one to keep it
cheap) and, slow, the registered entry against a direct :func:`solve_predictive` call with its
Theta the closure's fixed point on its own flow.  The closure is planted there (the
coefficients the catalog's planar runs gave, session 12) in place of the fit on the catalog's
planar runs, which a synthetic catalog does not hold.  On the committed catalog: each
Theta-closure entry's Theta is the fixed point of the closure it records on its own flow.
Under a free surface (issue #19, cheap): the entry is the closure's fixed point and keeps DEM's
mass, and the solve reads neither DEM's traction nor its Theta away from the base."""

import json
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr
from datasets import solver_chute_entry

from granflow import catalog
from granflow.closure import EnergyClosure, PackingLaw
from granflow.closure.chute import (
    THETA_MAX,
    base_theta,
    fixed_point_gap,
    on_faces,
    solve_predictive,
)
from granflow.io import write_netcdf
from granflow.rheology.parameters import PAPER
from granflow.solver import surface
from granflow.solver.api import build_problem, sample_inputs
from granflow.solver.settings import SolverSettings

CLOSURE = EnergyClosure(a=(0.4862, -0.8029, -3.1996), b=(-0.3806, -0.9584))
LAW = PackingLaw("I", 0.6807, (0.1603,), (0.1818,))
SETTINGS = SolverSettings(ny=6, nz=12, gdot_reg=1e-2)
ANGLE = 0.60
NAME = "solver_paper_theta_closure_second_order_t0.60"


@pytest.fixture
def planted(monkeypatch, root, tmp_path):
    """A catalog at ``root`` with one SYNTHETIC chute entry; the closure fit and the planar
    entries it rests on planted (their sha256 in the returned dict, to change)."""
    import granflow.workflow as workflow

    catalog.add(write_netcdf(solver_chute_entry(ANGLE), tmp_path / "dem.nc"), root=root)
    shas = {"planar_run": "0" * 64}
    monkeypatch.setattr(workflow, "fit_theta_closure", lambda root: (CLOSURE, LAW))
    monkeypatch.setattr(workflow, "closure_planar", lambda root: dict(shas))
    return shas


@pytest.mark.slow
def test_the_entry_is_the_predictive_solve_and_its_theta_the_closures_fixed_point(
        planted, root, tmp_path):
    from granflow.workflow import solve_to_file

    path, entry = solve_to_file(ANGLE, SETTINGS, "paper", tmp_path / "out.nc", register=True,
                                root=root, theta="closure")
    assert entry.name == NAME and catalog.verify(root) == []
    ds = xr.load_dataset(root / entry.file)
    xr.testing.assert_identical(ds, xr.load_dataset(path))
    inputs = catalog.chute_fields(root, angles=[ANGLE]).isel(angle=0).load()
    prob0 = build_problem(inputs, ANGLE, SETTINGS, PAPER)
    u, prob, info = solve_predictive(inputs, ANGLE, CLOSURE, LAW, SETTINGS, PAPER,
                                     theta_bc=base_theta(inputs, prob0.grid))
    assert info["converged"] and ds.attrs["converged"] == 1
    for i, k in enumerate(("v_x", "v_y", "v_z", "P")):
        np.testing.assert_allclose(ds[k].values, u[i], rtol=1e-8, atol=1e-12, err_msg=k)
    np.testing.assert_allclose(ds["Theta"].values, prob.theta.c, rtol=1e-10)
    np.testing.assert_allclose(ds["rho"].values, prob.rho.c, rtol=1e-10)
    # provenance: what the closure was, its bounds and boundary conditions, what it rests on
    meta = json.loads(ds.attrs["theta_closure"])
    assert meta["closure"] == {"a": list(CLOSURE.a), "b": list(CLOSURE.b)}
    assert meta["phi_law"]["c0"] == LAW.c0 and meta["theta_range"][1] == THETA_MAX
    assert meta["outer"] == info["outer"] and meta["converged"]
    assert "DEM" in meta["boundary_conditions"]["z_lo"]
    assert json.loads(ds.attrs["closure_planar_sha256"]) == planted
    assert ds.attrs["theta_source"] == "closure" and ds.attrs["parameter_source"] == "paper"
    assert "predicted" in ds["Theta"].attrs["long_name"]
    # the stored Theta solves the discrete energy balance with the stored flow: rebuilt from
    # the entry's cell fields alone, the balance's Theta is within the outer tolerance of it
    g = prob0.grid
    stored = replace(prob0, rho=on_faces(g, ds["rho"].values),
                     theta=on_faces(g, ds["Theta"].values, log=True))
    v = np.stack([ds[k].values for k in ("v_x", "v_y", "v_z", "P")])
    assert fixed_point_gap(v, stored, CLOSURE, LAW, base_theta(inputs, g), SETTINGS.p_floor) < 1e-3
    # and it is not the DEM's Theta (which the baseline would carry)
    dem = sample_inputs(inputs, ("Theta",), *g.points("c"))["Theta"]
    assert np.max(np.abs(np.log(ds["Theta"].values / dem))) > 0.1


def test_missing_makes_the_closure_entry_and_remakes_it_when_a_planar_run_changes(
        planted, root, tmp_path, monkeypatch):
    import granflow.closure.chute as chute
    import granflow.workflow as workflow
    from granflow.solver import solve_chute
    from granflow.workflow import solve_catalog

    seen = []

    def plain(inputs, angle, closure, law, settings, params):  # not the minute of the real one
        seen.append((closure, law))
        return solve_chute(inputs, angle, settings, params)

    monkeypatch.setattr(chute, "solve_chute_predictive", plain)

    # the calibration planted too: the paper's functions under a calibration entry's name
    monkeypatch.setattr(workflow, "parameter_functions", lambda source, root: PAPER)
    monkeypatch.setattr(workflow, "calibration_entry", lambda root: SimpleNamespace(
        name="calibration_quick", sha256="c" * 64))
    # one DEM-Theta entry and one Theta-closure entry, in that order; nothing again; the
    # closure one alone when a planar run the closure was fitted on changes
    cheap = SolverSettings(ny=4, nz=8, gdot_reg=0.1)
    run = lambda: solve_catalog(("second_order",), root=root, log=lambda *_: None,  # noqa: E731
                                settings=cheap, sources=("calibration",), tops=("traction",),
                                thetas=("dem", "closure"))
    assert run() == ["solver_second_order_t0.60", "solver_theta_closure_second_order_t0.60"]
    assert seen == [(CLOSURE, LAW)]
    ds = xr.load_dataset(root / catalog.load_index(root)[
        "solver_theta_closure_second_order_t0.60"].file)
    assert ds.attrs["theta_source"] == "closure"
    assert json.loads(ds.attrs["closure_planar_sha256"]) == planted
    assert run() == []
    planted["planar_run"] = "1" * 64
    assert run() == ["solver_theta_closure_second_order_t0.60"]
    # and when the chute's closure is fitted by another objective
    assert ds.attrs["closure_objective"] == "profile"
    monkeypatch.setattr("granflow.closure.energy.CHUTE_OBJECTIVE", "balance")
    assert run() == ["solver_theta_closure_second_order_t0.60"]
    assert run() == []
    assert solve_catalog(("second_order",), root=root, log=lambda *_: None, settings=cheap,
                         sources=("calibration",), tops=("traction",)) == []  # no "closure"
    assert catalog.verify(root) == []


CLOSURE_ENTRIES = {n: e for n, e in catalog.load_index().items()
                   if e.kind == "solver" and n.startswith("solver_theta_closure_")}


@pytest.mark.skipif(not CLOSURE_ENTRIES, reason="no Theta-closure entry in the catalog")
@pytest.mark.parametrize("name", [  # ~4 s each: the last angle by default, the others slow
    pytest.param(n, marks=[] if n == max(CLOSURE_ENTRIES) else [pytest.mark.slow])
    for n in sorted(CLOSURE_ENTRIES)])
def test_committed_closure_entries_are_the_fixed_point_of_their_closure(name):
    """Rebuilt from the entry's cells (under a free surface, the cells that follow its
    surface h), the DEM inputs it names and the closure and phi law it records, the energy
    balance gives back the stored Theta within the outer tolerance (1e-3 in ln Theta), and that
    Theta is not DEM's."""
    from granflow.workflow import dem_entry, parameter_functions

    ds = xr.load_dataset(catalog.CATALOG_DIR / CLOSURE_ENTRIES[name].file)
    angle = float(ds.attrs["angle_tan"])
    assert ds.attrs["dem_entry"] == dem_entry(angle).name
    meta = json.loads(ds.attrs["theta_closure"])
    closure = EnergyClosure(a=tuple(meta["closure"]["a"]), b=tuple(meta["closure"]["b"]))
    law = PackingLaw(meta["phi_law"]["name"], meta["phi_law"]["c0"],
                     tuple(meta["phi_law"]["coefficients"]), tuple(meta["phi_law"]["exponents"]))
    settings = SolverSettings(**json.loads(ds.attrs["settings"]))
    inputs = catalog.chute_fields(angles=[angle]).isel(angle=0).load()
    prob = build_problem(inputs, angle, settings, parameter_functions(ds.attrs["parameter_source"]))
    g = prob.grid
    stored = replace(prob, rho=on_faces(g, ds["rho"].values),
                     theta=on_faces(g, ds["Theta"].values, log=True))
    v = np.stack([ds[k].values for k in ("v_x", "v_y", "v_z", "P")])
    h = ds["h"].values if settings.top == "free_surface" else None
    gap = fixed_point_gap(v, stored, closure, law, base_theta(inputs, g), settings.p_floor,
                          tuple(meta["theta_range"]), h=h)
    assert meta["converged"] and gap < 1e-3
    dem = sample_inputs(inputs, ("Theta",), *g.points("c"))["Theta"]
    assert np.sqrt(np.mean(np.log(ds["Theta"].values / dem) ** 2)) > 0.1


def test_the_command_solves_the_closure_under_a_free_surface(monkeypatch):
    from click.testing import CliRunner

    import granflow.workflow as workflow
    from granflow.cli import main

    seen = []
    monkeypatch.setattr(workflow, "solve_to_file", lambda angle, settings, params, out, register,
                        theta: seen.append((angle, settings.top, theta)) or ("x.nc", None))
    got = CliRunner().invoke(main, ["solve", "--angle", "0.6", "--theta", "closure", "--top",
                                    "free_surface"])
    assert got.exit_code == 0, got.output
    assert seen == [(0.6, "free_surface", "closure")]


FREE = replace(SETTINGS, ny=4, nz=8, gdot_reg=5e-2, top="free_surface")


def test_the_fully_predictive_entry_is_the_closures_fixed_point_and_keeps_dems_mass(
        planted, root, tmp_path):
    """Under the free surface (issue #19): rebuilt from the entry's cells and surface, the
    energy balance gives back the stored Theta within the outer tolerance, and the
    cross-section holds DEM's mass (rho_s phi over the reference rectangle) to round-off,
    which the predicted phi on the rectangle does not."""
    from granflow.workflow import solve_to_file

    path, entry = solve_to_file(ANGLE, FREE, "paper", tmp_path / "out.nc", register=True,
                                root=root, theta="closure")
    assert entry.name == "solver_paper_theta_closure_free_surface_second_order_t0.60"
    ds = xr.load_dataset(path)
    meta = json.loads(ds.attrs["theta_closure"])
    assert ds.attrs["converged"] == 1 and meta["converged"] and ds.attrs["top"] == "free_surface"
    assert "free surface" in meta["boundary_conditions"]["z_hi"]
    inputs = catalog.chute_fields(root, angles=[ANGLE]).isel(angle=0).load()
    dem = build_problem(inputs, ANGLE, FREE, PAPER)
    g, h = dem.grid, ds["h"].values
    stored = replace(dem, rho=on_faces(g, ds["rho"].values),
                     theta=on_faces(g, ds["Theta"].values, log=True))
    v = np.stack([ds[k].values for k in ("v_x", "v_y", "v_z", "P")])
    gap = fixed_point_gap(v, stored, CLOSURE, LAW, base_theta(inputs, g), FREE.p_floor, h=h)
    assert gap < 1e-3  # 8.1e-4
    flat = np.full(g.ny, g.z_max)
    m_dem = surface.mass(dem, flat)
    assert abs(surface.mass(stored, h) - m_dem) < 1e-12 * m_dem
    assert abs(surface.mass(stored, flat) / m_dem - 1) > 1e-3  # predicted phi: 0.58 % more
    assert np.ptp(h) > 0.5  # the surface bulges (1.3 d)


def test_the_fully_predictive_solve_reads_no_dem_traction_nor_bulk_theta(planted, root):
    """Two outer iterations (the first momentum solve from the flat top, an energy balance,
    the warm-started free-surface solve) are the same bit for bit when DEM's traction fields
    and Theta are changed: only the domain, phi's mass and the base Theta enter."""
    inputs = catalog.chute_fields(root, angles=[ANGLE]).isel(angle=0).load()
    bc = base_theta(inputs, build_problem(inputs, ANGLE, FREE, PAPER).grid)
    other = inputs.assign({k: 2.0 * inputs[k] + 0.1 for k in ("sigma_xz", "sigma_yz",
                                                              "sigma_zz")}
                          | {"Theta": 3.0 * inputs["Theta"]})
    runs = [solve_predictive(ds, ANGLE, CLOSURE, LAW, FREE, PAPER, theta_bc=bc, max_outer=2)
            for ds in (inputs, other)]
    (u, prob, info), (u2, _, info2) = runs
    assert info["outer"] == 2 and not info["converged"]
    np.testing.assert_array_equal(u, u2)
    np.testing.assert_array_equal(info["momentum"]["h"], info2["momentum"]["h"])
    np.testing.assert_array_equal(prob.traction, 0.0)


def test_missing_lists_the_fully_predictive_entry_of_every_angle(planted, root):
    from granflow.workflow import _catalog_cases

    cases = _catalog_cases(("second_order",), ("calibration",), ("traction", "free_surface"),
                           ("dem", "closure"), root)
    assert [(c[0], c[4]) for c in cases if c[5] == "closure"] == [
        ("solver_theta_closure_second_order_t0.60", "traction"),
        ("solver_theta_closure_free_surface_second_order_t0.60", "free_surface")]


def test_an_outer_iteration_that_does_not_converge_stops_with_a_diagnostic(planted, root):
    from granflow.closure.chute import solve_chute_predictive
    from granflow.solver.diagnostics import SolverDivergence

    inputs = catalog.chute_fields(root, angles=[ANGLE]).isel(angle=0).load()
    with pytest.raises(SolverDivergence, match="did not converge in 2 iterations") as err:
        solve_chute_predictive(inputs, ANGLE, CLOSURE, LAW, replace(FREE, top="traction"), PAPER,
                               max_outer=2)
    assert len(err.value.info["changes"]) == 2 and err.value.info["angle_tan"] == ANGLE
