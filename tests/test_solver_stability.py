"""Numerical-stability stress tests of the chute solver.

Every case must end converged (residual re-checked independently of the solver) or stopped with a
diagnostic naming the residual, the place and the iteration; never a returned NaN or garbage
field.  The fast cases run by default; the full sweep
(:func:`granflow.solver.sweep.full_sweep_cases`: angles 0.40-0.70, every grid of the benchmark,
gdot_reg down to 1e-6, noisy inputs, zero initial guess) is ``slow``; ``python -m benchmarks
stability`` runs the same cases and tabulates them.
"""

import pytest

from granflow.solver.sweep import full_sweep_cases, projection_dt_cases, steady_case

DIAGNOSTIC_KEYS = ("residual", "at y=", "z=", "iteration")


def check(row):
    assert row["outcome"] in ("converged", "diagnosed", "refused", "reduced, budget reached"), row
    if row["outcome"] == "diagnosed":
        assert all(k in row["detail"] for k in DIAGNOSTIC_KEYS), row["detail"]


@pytest.mark.parametrize("angle_tan,noise,initial", [(0.40, 0.05, "zero"), (0.60, 0.0, "hydrostatic")])
def test_small_grid_down_to_tiny_regularisation(angle_tan, noise, initial):
    row = steady_case(angle_tan, (10, 20), 1e-6, noise, initial)
    check(row)
    assert row["outcome"] == "converged", row


def test_projection_time_step_far_above_limit():
    rows = projection_dt_cases(factor=100.0)
    assert [r["outcome"] for r in rows] == ["refused", "reduced, budget reached"]
    assert "warning: True" in rows[1]["detail"]


@pytest.mark.slow
@pytest.mark.parametrize("angle_tan,grid,gdot_reg,noise,initial", full_sweep_cases())
def test_full_sweep(angle_tan, grid, gdot_reg, noise, initial):
    check(steady_case(angle_tan, grid, gdot_reg, noise, initial))


def test_free_surface_case_is_rechecked_with_its_surface():
    row = steady_case(0.60, (10, 20), 1e-2, 0.05, "hydrostatic", top="free_surface")
    check(row)
    assert row["outcome"] == "converged" and row["top"] == "free_surface", row
    assert row["residual"] < 1e-9 and "bulge" in row["detail"]
