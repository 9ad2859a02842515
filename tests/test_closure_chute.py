"""Predictive chute mode (issue #18): the shear work against an analytic Couette value, the 2-d
energy balance against a manufactured solution at second order, the face interpolation."""

import numpy as np
import pytest

from granflow.closure import EnergyClosure
from granflow.closure.chute import on_faces, shear_work, solve_energy_2d, solve_predictive
from granflow.solver.grid import Grid
from granflow.solver.model import make_law
from granflow.solver.problem import Problem, Staggered, gravity


def test_shear_work_of_a_newtonian_shear_flow_is_eta_gammadot_squared():
    grid = Grid(6, 10, 10.0, 2.0, 12.0)
    ones = Staggered.sample(grid, lambda Y, Z: np.ones_like(Y))
    prob = Problem(grid=grid, rho=ones, theta=ones, traction=np.zeros((3, grid.ny)),
                   gravity=gravity(0.5), law=make_law("newtonian", eta=0.7), gdot_reg=1e-9)
    Y, Z = grid.points("c")
    a = 0.3
    u = np.stack([a * (Z - grid.z_min), 0 * Y, 0 * Y, 2.0 + 0 * Y])
    # the last column of cells sees the side's odd ghost of v_x (v_x = 0 at y = y_max), which
    # this field does not satisfy
    np.testing.assert_allclose(shear_work(u, prob)[:-1], 0.7 * a**2, rtol=1e-9)


def _manufactured(n):
    """T^(m+1) = S = 2 + cos(pi y/Ly) cos(pi (z - z0)/H), P = 1, k = c T^m: zero flux on all
    sides, div(k grad T) = c/(m+1) lap S."""
    closure = EnergyClosure(a=(1.0, -0.5, 0.0), b=(0.5, -0.2))
    m, c = 0.5 - 0.2, np.exp(0.5)
    grid = Grid(n, 2 * n, 10.0, 0.0, 20.0)
    Y, Z = grid.points("c")
    S = 2 + np.cos(np.pi * Y / 10.0) * np.cos(np.pi * Z / 20.0)
    lap = -((np.pi / 10.0) ** 2 + (np.pi / 20.0) ** 2) * (S - 2)
    T = S ** (1 / (m + 1))
    P, phi = np.ones_like(T), np.full_like(T, 0.6)
    work = closure.dissipation(T, P, phi) - c / (m + 1) * lap
    return closure, grid, work, P, phi, T


def test_energy_2d_converges_at_second_order_to_a_manufactured_solution():
    errors = []
    for n in (8, 16):
        closure, grid, work, P, phi, T = _manufactured(n)
        got = solve_energy_2d(closure, grid, work, P, phi, np.full_like(T, 1.0))
        errors.append(np.max(np.abs(got / T - 1)))
    assert errors[1] < 2e-3
    assert 3.3 < errors[0] / errors[1] < 4.7, errors


def test_energy_2d_with_base_and_top_held_at_the_exact_values_converges_too():
    errors = []
    for n in (8, 16):
        closure, grid, work, P, phi, T = _manufactured(n)
        m = 0.5 - 0.2
        ends = {k: (2 + np.cos(np.pi * grid.y / 10.0) * c) ** (1 / (m + 1))
                for k, c in (("z_lo", 1.0), ("z_hi", -1.0))}
        got = solve_energy_2d(closure, grid, work, P, phi, np.full_like(T, 1.0), ends)
        errors.append(np.max(np.abs(got / T - 1)))
    # the held faces take k from the cell beside them (first order there): the observed ratio
    # is 2.66 from 8 to 16 cells, against 4 with zero flux
    assert errors[1] < 1e-3
    assert 2.5 < errors[0] / errors[1] < 5.0, errors
    with pytest.raises(ValueError, match=r"fixed T only on z_lo or z_hi, got \['y_lo'\]"):
        solve_energy_2d(closure, grid, work, P, phi, T, {"y_lo": T[0]})


def test_on_faces_reproduces_linear_fields_and_log_linear_ones():
    grid = Grid(5, 7, 10.0, 3.0, 17.0)
    field = lambda Y, Z: 0.5 + 0.01 * Y - 0.02 * Z  # noqa: E731
    got = on_faces(grid, field(*grid.points("c")))
    for where in ("c", "fy", "fz"):
        np.testing.assert_allclose(getattr(got, where), field(*grid.points(where)), rtol=1e-12)
    got = on_faces(grid, np.exp(field(*grid.points("c"))), log=True)
    np.testing.assert_allclose(got.fz, np.exp(field(*grid.points("fz"))), rtol=1e-12)


def test_predictive_chute_refuses_a_local_closure():
    with pytest.raises(ValueError, match="needs an energy closure with a conductivity"):
        solve_predictive(None, 0.6, EnergyClosure(a=(0.0, 0.0, 0.0)), None)
