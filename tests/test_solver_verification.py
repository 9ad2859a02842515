"""Verification of the chute solver against analytic and manufactured solutions: the observed
order of convergence of the steady solver on grids 8-16-32 must be close to the scheme's 2."""

import numpy as np
import pytest

from granflow.solver.equations import force_balance, residual, residual_scales
from granflow.solver.grid import Grid
from granflow.solver.model import make_law
from granflow.solver.problem import Problem, Staggered, gravity
from granflow.solver.problems import manufactured, open_channel, second_order_fluid
from granflow.solver.steady import solve_steady


def orders(errors):
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


def test_newtonian_open_channel_second_order():
    errs = []
    for n in (8, 16, 32):
        prob = open_channel.problem(n, n)
        w, P = open_channel.exact(prob)
        u, info = solve_steady(prob, np.zeros((4, n, n)))
        assert info["converged"]
        errs.append(np.max(np.abs(u[0] - w)) / np.max(w))
        assert np.max(np.abs(u[1:3])) < 1e-10  # rectilinear: no transverse flow
        assert np.max(np.abs(u[3] - P)) < 1e-8  # lithostatic pressure
    assert errs[-1] < 3e-4
    assert np.all(orders(errs) > 1.8), (errs, orders(errs))


def test_manufactured_solution_full_second_order_operator():
    errs = []
    for n in (8, 16, 32):
        prob = manufactured.problem(n, 2 * n)
        ue = manufactured.exact(prob)
        u0 = ue.copy()
        u0[:3] = 0.0
        u, _ = solve_steady(prob, u0, reg_start=prob.gdot_reg)
        errs.append(np.abs(u - ue).reshape(4, -1).max(axis=1))
    errs = np.array(errs)
    assert np.all(errs[-1] / np.abs(manufactured.exact(prob)).reshape(4, -1).max(axis=1) < 2e-3)
    for f in range(4):
        assert np.all(orders(errs[:, f]) > 1.85), (f, errs[:, f], orders(errs[:, f]))


@pytest.mark.parametrize("matched_top,alpha3", [(False, -2.5), (True, 1.0)])
def test_second_order_fluid_rectilinear_with_pressure_correction(matched_top, alpha3):
    """N2 = 0 (alpha3 = -alpha2/2) under a traction-free top, or N2 != 0 under the matched normal
    traction: no secondary flow, Newtonian v_x, and P = P_lith + the derived correction."""
    ev, et, ep = [], [], []
    for n in (8, 16, 32):
        prob = second_order_fluid.problem(n, n, alpha2=5.0, alpha3=alpha3, matched_top=matched_top)
        w, P, corr = second_order_fluid.exact(prob)
        u, _ = solve_steady(prob, np.zeros((4, n, n)))
        ev.append(np.max(np.abs(u[0] - w)) / np.max(w))
        et.append(np.max(np.abs(u[1:3])) / np.max(w))
        ep.append(np.sqrt(np.mean((u[3] - P) ** 2)))
    assert np.sqrt(np.mean(corr**2)) > 50 * ep[-1]  # the correction is resolved, not noise
    assert np.all(orders(ev) > 1.8) and np.all(orders(et) > 1.8), (ev, et)
    assert np.all(orders(ep) > 1.4), ep


def test_second_order_fluid_with_n2_drives_secondary_flow():
    """The same fluid with N2 != 0 under a traction-free top is not rectilinear (the test above
    could fail)."""
    prob = second_order_fluid.problem(16, 16, alpha2=5.0, alpha3=1.0)
    w, _, _ = second_order_fluid.exact(prob)
    u, _ = solve_steady(prob, np.zeros((4, 16, 16)))
    assert np.max(np.abs(u[1:3])) > 1e-2 * np.max(w)


def _first_order_problem(variant, n=(12, 24)):
    grid = Grid(*n, *manufactured.PAPER_DOMAIN)
    return Problem(grid=grid, rho=Staggered.sample(grid, lambda Y, Z: 0.58),
                   theta=Staggered.sample(grid, lambda Y, Z: 1e-4 * np.exp((Z - 5.49) / 4.0)
                                          * (1.0 + 0.5 * np.cos(np.pi * Y / 10.0))),
                   traction=np.array([np.zeros(n[0]), np.zeros(n[0]), np.full(n[0], -0.5)]),
                   gravity=gravity(0.6), law=make_law(variant), gdot_reg=1e-3)


def test_first_order_model_has_no_transverse_flow():
    """Shear-free top under a uniform normal load, uniform rho, Theta(y, z): v_y = v_z = 0."""
    prob = _first_order_problem("first_order")
    u, _ = solve_steady(prob, np.zeros((4,) + prob.grid.shape), tol=1e-10)
    assert np.max(u[0]) > 0.1
    assert np.max(np.abs(u[1:3])) < 1e-10 * np.max(u[0])
    second, _ = solve_steady(_first_order_problem("second_order"), u)
    assert np.max(np.abs(second[1:3])) > 1e-4 * np.max(u[0])  # mu2, mu3 do drive it


def test_global_force_balance():
    from granflow.solver.api import build_problem, initial_state
    from granflow.solver.problems.synthetic_chute import synthetic_chute
    from granflow.solver.settings import SolverSettings

    prob = build_problem(synthetic_chute(), 0.6, SolverSettings(ny=10, nz=20, gdot_reg=1e-2))
    u, _ = solve_steady(prob, initial_state(prob), tol=1e-10)
    fb = force_balance(u, prob)
    assert fb["relative_imbalance"] < 1e-8
    assert abs(fb["mirror"]) < 1e-12 * fb["gravity"]  # no shear on the mirror plane
    r = residual(u, prob) / residual_scales(prob)[:, None, None]
    assert np.max(np.abs(r)) < 1e-10
