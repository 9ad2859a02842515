"""Numerical-stability stress tests of the chute solver (issue 5).

Every case must end converged (residual re-checked independently of the solver) or stopped with a
diagnostic naming the residual, the place and the iteration; never a returned NaN or garbage
field.  The fast cases run by default; the full sweep (all angles 0.40-0.70, every grid of the
benchmark, gdot_reg down to 1e-6, noisy inputs, zero initial guess) is ``slow``.
"""

import itertools

import pytest

from granflow.solver.sweep import projection_dt_cases, steady_case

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


ANGLES = (0.40, 0.47, 0.55, 0.60, 0.70)
#: One continuation down to gdot_reg = 1e-6 per case: on its way it solves at 1e-2 and 1e-4
#: exactly as a case stopping there would (the levels are 0.1, 0.01, ... whatever the target, and
#: a level that fails stops the case with its diagnostic), so one case covers all three
#: regularisations of the issue.  80 x 160 (about 6 minutes a case) runs the hardest combination
#: only (noisy inputs, zero initial guess).  About 50 cpu-minutes in all.
FULL_SWEEP = [
    *itertools.product(ANGLES, ((10, 20), (20, 40), (40, 80)), (1e-6,), (0.0, 0.05),
                       ("hydrostatic", "zero")),
    *itertools.product(ANGLES, ((80, 160),), (1e-6,), (0.05,), ("zero",)),
]


@pytest.mark.slow
@pytest.mark.parametrize("angle_tan,grid,gdot_reg,noise,initial", FULL_SWEEP)
def test_full_sweep(angle_tan, grid, gdot_reg, noise, initial):
    check(steady_case(angle_tan, grid, gdot_reg, noise, initial))
