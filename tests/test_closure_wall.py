"""Wall laws for Theta (issue #18): samples against plain numpy on synthetic planar runs, fits
recover planted laws, the Robin face value against an analytic 1-d solution at second order,
alone and as the base of the chute's 2-d energy balance; the Theta(I) base against the I and P
of a shear flow; on SYNTHETIC chute fields, a predictive solve with a wall law at the base is
the closure's fixed point."""

import json

import numpy as np
import pytest
import xarray as xr

from granflow.closure import EnergyClosure, PackingLaw, WallLaw, fit_wall, wall_samples, wall_scores
from granflow.closure.chute import (
    boundary_temperature,
    fixed_point_gap,
    solve_chute_predictive,
    solve_energy_2d,
    solve_predictive,
)
from granflow.closure.wall import BASE_DISTANCE, wall_residual
from granflow.rheology.parameters import PAPER
from granflow.solver.grid import Grid
from granflow.solver.model import make_law
from granflow.solver.problem import Problem, Staggered, gravity
from granflow.solver.settings import SolverSettings

CLOSURE = EnergyClosure(a=(0.5, -0.8, -3.0), b=(-0.4, -0.9))
#: Planted laws: Theta_w = exp(C0) I_w^C1 at every wall; d ln T / dn = G_W at the slow ones.
C0, C1, G_W = -2.3, 1.3, 0.37


def synthetic_run(T_wall, slow=True, geometry="shear_gravity", P=2.0, h=0.25):
    """A planar run (synthetic, not DEM) whose two walls obey the planted laws on the planes at
    BASE_DISTANCE from the wall surfaces: ln T linear in the wall distance n near each wall,
    slope G_W where the wall is slow and -G_W where it slips (an energy source); I from the
    planted Theta(I) everywhere, P uniform."""
    z = h * np.arange(97)
    bottom, top = 2.6, 20.65  # both planes at BASE_DISTANCE on the grid
    n = np.minimum(z - bottom, top - z)
    slope = G_W if slow else -G_W
    T = T_wall * np.exp(slope * (n - BASE_DISTANCE))
    I = np.exp((np.log(T / P) - C0) / C1)
    slip = 0.01 if slow else 1.0
    V = 2.0
    v_x = np.where(z < 12, slip, V - slip)
    ds = xr.Dataset({"T": ("z", T), "P": ("z", np.full(z.size, P)),
                     "phi": ("z", np.full(z.size, 0.6)), "I": ("z", I), "v_x": ("z", v_x),
                     "sigma_xz": ("z", np.full(z.size, 0.4 * P)),
                     "wall_surface_bottom": bottom, "wall_surface_top": top},
                    coords={"z": z, "geometry": geometry, "V_wall": V})
    return ds


def planted_samples():
    runs = {"sg_a": synthetic_run(1e-6), "sg_b": synthetic_run(3e-6),
            "ss_a": synthetic_run(1e-3, geometry="simple_shear"),
            "ss_b": synthetic_run(4e-3, geometry="simple_shear"),
            "tc_a": synthetic_run(3e-2, slow=False, geometry="tilted_chute")}
    return [s for name, ds in runs.items() for s in wall_samples(name, ds, CLOSURE)]


def test_wall_samples_match_plain_numpy():
    ds = synthetic_run(2e-6)
    bottom, top = wall_samples("run", ds, CLOSURE)
    z = ds["z"].values
    i = int(np.argmin(np.abs(z - (2.6 + BASE_DISTANCE))))
    T, P = ds["T"].values[i], 2.0
    assert (bottom.side, top.side) == ("bottom", "top")
    assert bottom.T == pytest.approx(T, rel=1e-12)
    assert bottom.Theta == pytest.approx(T / P, rel=1e-12)
    assert bottom.I == pytest.approx(ds["I"].values[i], rel=1e-12)
    assert bottom.g == pytest.approx(G_W, rel=1e-9)
    assert top.g == pytest.approx(G_W, rel=1e-9)
    k = np.sqrt(T) * np.exp(-0.4 - 0.9 * np.log(T / P))
    assert bottom.q == pytest.approx(k * T * G_W, rel=1e-9)
    assert bottom.slip == pytest.approx(0.01) and top.slip == pytest.approx(0.01)
    assert bottom.mu == pytest.approx(0.4)


def test_fits_recover_the_planted_laws_in_sample_and_leave_one_geometry_out():
    samples = planted_samples()
    theta_law = fit_wall(samples, "theta_I")
    assert theta_law.coefficients == pytest.approx((C0, C1), abs=1e-9)
    robin = fit_wall(samples, "robin")
    assert robin.coefficients == pytest.approx((G_W,), rel=1e-9)  # the slipping walls left out
    assert wall_residual(robin, samples).size == 8
    scores = wall_scores(samples)
    assert {r["mode"] for r in scores} == {"fit", "logo"}
    assert max(r["rms"] for r in scores) < 1e-8
    assert not [r for r in scores if r["form"] == "robin" and r["geometry"] == "tilted_chute"]


def test_theta_law_face_temperature_is_P_times_the_power_law():
    law = WallLaw("theta_I", (C0, C1))
    P, I = np.array([1.0, 3.0]), np.array([1e-4, 0.0])
    expected = P * np.exp(C0) * np.array([1e-4, 1e-8]) ** C1  # I floored at 1e-8
    np.testing.assert_allclose(law.face_temperature(None, P, I, 0.5), expected, rtol=1e-12)


def _robin_rod(n, g=0.6, m=1.3, L=2.0):
    """Cell-centred finite volumes of T'' = m^2 T on [0, L], T(L) = 1 (ghost 2 - T_n), the
    Robin face value of WallLaw at x = 0 (ghost 2 T_face - T_1): a plain linear solve."""
    h = L / n
    law = WallLaw("robin", (g,))
    ghost_lo = 2 * law.face_temperature(1.0, None, None, h) - 1.0  # per unit T_1: linear
    A = np.zeros((n, n))
    b = np.zeros(n)
    for i in range(n):
        A[i, i] = -2.0 / h**2 - m**2
        if i > 0:
            A[i, i - 1] = 1.0 / h**2
        if i < n - 1:
            A[i, i + 1] = 1.0 / h**2
    A[0, 0] += ghost_lo / h**2
    A[-1, -1] -= 1.0 / h**2
    b[-1] = -2.0 / h**2
    x = (np.arange(n) + 0.5) * h
    exact_A = 1.0 / (np.cosh(m * L) + g / m * np.sinh(m * L))
    exact = exact_A * (np.cosh(m * x) + g / m * np.sinh(m * x))
    return np.max(np.abs(np.linalg.solve(A, b) - exact))


def test_robin_face_value_converges_to_the_analytic_solution_at_second_order():
    errors = [_robin_rod(n) for n in (10, 20, 40, 80)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 2e-4
    assert np.all(orders > 1.8) and orders[-1] > 1.95


def test_bad_input_names_the_culprit():
    with pytest.raises(ValueError, match="unknown wall law 'dirichlet'"):
        WallLaw("dirichlet", (1.0,))
    with pytest.raises(ValueError, match="takes 1 coefficients"):
        WallLaw("robin", (1.0, 2.0))
    with pytest.raises(ValueError, match="gives a gradient"):
        WallLaw("robin", (1.0,)).theta(1e-3)
    with pytest.raises(ValueError, match="lacks the fields \\['wall_surface_top'\\]"):
        wall_samples("run_x", synthetic_run(1e-6).drop_vars("wall_surface_top"), CLOSURE)
    with pytest.raises(ValueError, match="fewer than 3 wall samples"):
        fit_wall(planted_samples()[-2:], "robin")


def _shear_problem(nz, z_min=2.0, z_max=6.0):
    """A Newtonian problem on 3 x nz cells and the simple shear v_x = a (z - z_min), P = p0
    (v = 0 on the base face; the last column sees the side's odd ghost of v_x)."""
    grid = Grid(3, nz, 10.0, z_min, z_max)
    ones = Staggered.sample(grid, lambda Y, Z: np.ones_like(Y))
    prob = Problem(grid=grid, rho=ones, theta=ones, traction=np.zeros((3, grid.ny)),
                   gravity=gravity(0.5), law=make_law("newtonian", eta=0.7), gdot_reg=1e-12)
    Y, Z = grid.points("c")
    return prob, np.stack([0.02 * (Z - z_min), 0 * Y, 0 * Y, 3.0 + 0 * Y])


def test_theta_law_base_reads_I_and_P_of_the_flow_on_the_base_faces():
    prob, u = _shear_problem(8)
    law = WallLaw("theta_I", (C0, C1))
    got = boundary_temperature(law, u, prob)["z_lo"]
    expected = 3.0 * np.exp(C0) * (0.02 / np.sqrt(3.0)) ** C1  # gdot = a, I = a / sqrt(P)
    np.testing.assert_allclose(got[:-1], expected, rtol=1e-9)
    held = boundary_temperature({"z_lo": np.full(3, 2e-3)}, u, prob)["z_lo"]
    np.testing.assert_allclose(held, 2e-3 * 3.0, rtol=1e-12)  # Theta P of the lowest cells


def test_robin_base_of_the_2d_energy_balance_converges_to_the_analytic_profile():
    """k T'' = c T (k = e^b0 and Gamma = e^a0 T at P = 1, no work), Robin d ln T/dz = g at
    z_min, T = 1 held at z_max: T = A (cosh m x + (g/m) sinh m x), m^2 = c / k."""
    closure = EnergyClosure(a=(0.2, -0.5, 0.0), b=(0.0, -0.5))
    g, m = 0.6, np.exp(0.1)
    law = WallLaw("robin", (g,))
    errors = []
    for nz in (8, 16, 32):
        prob, u = _shear_problem(nz)
        grid = prob.grid
        ones = np.ones(grid.shape)
        fixed = boundary_temperature(law, u, prob) | {"z_hi": np.ones(grid.ny)}
        got = solve_energy_2d(closure, grid, 0 * ones, ones, 0.6 * ones, ones, fixed)
        x, L = grid.z - grid.z_min, grid.z_max - grid.z_min
        exact = (np.cosh(m * x) + g / m * np.sinh(m * x)) / (np.cosh(m * L) + g / m * np.sinh(m * L))
        errors.append(np.max(np.abs(got / exact[None, :] - 1)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 3e-3 and np.all(orders > 1.8), (errors, orders)  # 2.3e-3; 1.87, 1.95


@pytest.mark.slow
def test_predictive_chute_with_a_wall_law_base_is_the_closures_fixed_point():
    """SYNTHETIC chute fields; the closure and phi law planted (the catalog's planar fit of
    session 12), the Robin law the planar walls' (this session)."""
    from granflow.solver.problems.synthetic_chute import synthetic_chute

    closure = EnergyClosure(a=(0.4862, -0.8029, -3.1996), b=(-0.3806, -0.9584))
    phi_law = PackingLaw("I", 0.6807, (0.1603,), (0.1818,))
    settings = SolverSettings(ny=6, nz=12, gdot_reg=1e-2)
    inputs = synthetic_chute(0.6)
    law = WallLaw("robin", (0.3646,))
    u, prob, info = solve_predictive(inputs, 0.6, closure, phi_law, settings, PAPER,
                                     theta_bc=law)
    assert info["converged"]
    assert fixed_point_gap(u, prob, closure, phi_law, law, settings.p_floor) < 1e-3
    ds = solve_chute_predictive(inputs, 0.6, closure, phi_law, settings, PAPER, base=law)
    meta = json.loads(ds.attrs["theta_closure"])
    assert meta["wall_law"] == law.as_dict() and "robin" in meta["boundary_conditions"]["z_lo"]
    np.testing.assert_allclose(ds["Theta"].values, prob.theta.c, rtol=1e-8)


def test_missing_makes_the_wall_law_entry_with_the_fitted_base_and_remakes_it_when_stale(
        monkeypatch, root, tmp_path):
    """SYNTHETIC chute entry; the closure, the wall law and the calibration planted, the
    predictive solve replaced by a plain one that records the base it was given."""
    from types import SimpleNamespace

    from datasets import solver_chute_entry

    import granflow.closure.chute as chute
    import granflow.workflow as workflow
    from granflow import catalog
    from granflow.io import write_netcdf
    from granflow.solver import solve_chute

    catalog.add(write_netcdf(solver_chute_entry(0.6), tmp_path / "dem.nc"), root=root)
    closure = EnergyClosure(a=(0.4862, -0.8029, -3.1996), b=(-0.3806, -0.9584))
    phi_law = PackingLaw("I", 0.6807, (0.1603,), (0.1818,))
    law = WallLaw("robin", (0.3646,))
    shas, seen = {"planar_run": "0" * 64}, []
    monkeypatch.setattr(workflow, "fit_theta_closure", lambda root: (closure, phi_law))
    monkeypatch.setattr(workflow, "closure_planar", lambda root: dict(shas))
    monkeypatch.setattr(workflow, "fit_wall_law", lambda root, c: seen.append(c) or law)
    monkeypatch.setattr(workflow, "parameter_functions", lambda source, root: PAPER)
    monkeypatch.setattr(workflow, "calibration_entry", lambda root: SimpleNamespace(
        name="calibration_quick", sha256="c" * 64))

    def plain(inputs, angle, c, p, settings, params, base):
        seen.append(base)
        return solve_chute(inputs, angle, settings, params)

    monkeypatch.setattr(chute, "solve_chute_predictive", plain)
    cheap = SolverSettings(ny=4, nz=8, gdot_reg=0.1)
    run = lambda: workflow.solve_catalog(  # noqa: E731
        ("second_order",), root=root, log=lambda *_: None, settings=cheap,
        sources=("calibration",), tops=("traction",), thetas=("closure_wall",))
    assert run() == ["solver_second_order_t0.60", "solver_theta_wall_second_order_t0.60"]
    assert seen == [closure, law]
    entry = catalog.load_index(root)["solver_theta_wall_second_order_t0.60"]
    assert xr.load_dataset(root / entry.file).attrs["theta_source"] == "closure_wall"
    assert run() == []
    shas["planar_run"] = "1" * 64
    assert run() == ["solver_theta_wall_second_order_t0.60"]
