"""The paper's projection method (Eqs. 22-24) against the steady solver, and its time step."""

import numpy as np
import pytest

from granflow import GranflowWarning
from granflow.solver.api import build_problem, initial_state
from granflow.solver.diagnostics import SolverDivergence
from granflow.solver.equations import residual, residual_scales
from granflow.solver.problems import open_channel
from granflow.solver.problems.synthetic_chute import synthetic_chute
from granflow.solver.projection import solve_projection, stable_dt
from granflow.solver.settings import SolverSettings
from granflow.solver.steady import solve_steady


@pytest.fixture(scope="module")
def chute():
    """Second-order law on the synthetic chute, coarse grid, large regularisation (fast march)."""
    return build_problem(synthetic_chute(), 0.6, SolverSettings(ny=6, nz=12, gdot_reg=0.3))


def test_projection_agrees_with_steady(chute):
    tol = 1e-4
    u0 = initial_state(chute)
    us, _ = solve_steady(chute, u0)
    up, info = solve_projection(chute, u0, tol=tol)
    assert info["converged"] and info["criterion"].startswith("max|dv/dt|/G")
    # the projection's fixed point is the steady discrete solution: its steady residual is the
    # stopping criterion (momentum, in units of rho G) and mass balance holds at every step
    r = residual(up, chute) / residual_scales(chute)[:, None, None]
    assert np.max(np.abs(r[:3])) < tol
    assert np.max(np.abs(r[3])) < 1e-10
    # and the distance to the steady solution is the residual times the slowest relaxation time
    # (here about 10 time units)
    assert np.max(np.abs(up[:3] - us[:3])) < 100 * tol
    assert np.max(np.abs(up[3] - us[3])) < 100 * tol


def test_projection_newtonian_open_channel():
    prob = open_channel.problem(8, 8, H=5.0, b=5.0)
    u0 = np.zeros((4, 8, 8))
    us, _ = solve_steady(prob, u0)
    up, _ = solve_projection(prob, u0, tol=1e-8)
    assert np.max(np.abs(up - us)) < 1e-6


def test_user_dt_above_limit_is_refused_or_reduced(chute):
    u0 = initial_state(chute)
    lim = stable_dt(u0, chute)
    with pytest.raises(ValueError, match="exceeds the stable limit"):
        solve_projection(chute, u0, dt=100 * lim, dt_policy="refuse", max_steps=10)
    with pytest.warns(GranflowWarning, match="reduced"), \
            pytest.raises(SolverDivergence, match="not steady"):
        solve_projection(chute, u0, dt=100 * lim, max_steps=100, check_every=50)


def test_unstable_step_is_diagnosed_not_returned(chute, monkeypatch):
    """Bypass the limiter: the march must stop with a diagnostic, never return NaN fields."""
    import granflow.solver.projection as proj

    u0 = initial_state(chute)
    lim = stable_dt(u0, chute)
    monkeypatch.setattr(proj, "stable_dt", lambda u, prob, safety=0.5: 50 * lim)
    with pytest.raises(SolverDivergence, match="blew up") as err:
        proj.solve_projection(chute, u0, check_every=10, max_steps=100_000)
    assert err.value.info["residual"] in ("x-momentum", "y-momentum", "z-momentum", "mass")
