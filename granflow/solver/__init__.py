"""Finite-difference solver of the inclined-chute cross-section (Section 3.2, Eqs. 21-24).

Two solvers of the same discrete equations (:mod:`.equations`): the paper's explicit projection
method (:mod:`.projection`) and a steady Newton solver with continuation in the shear-rate
regularisation (:mod:`.steady`).  :func:`solve` is the labelled entry point.
"""

from typing import TYPE_CHECKING

from granflow._lazy import lazy_exports

#: Public names by defining module, imported on first use.
_EXPORTS = {
    "granflow.solver.api": ("build_problem", "chute_bounds", "solve", "solve_angles"),
    "granflow.solver.diagnostics": ("SolverDivergence",),
    "granflow.solver.grid": ("Grid",),
    "granflow.solver.model": ("VARIANTS", "make_law"),
    "granflow.solver.problem": ("Problem",),
    "granflow.solver.projection": ("solve_projection",),
    "granflow.solver.steady": ("solve_steady",),
}

if TYPE_CHECKING:
    from granflow.solver.api import build_problem, chute_bounds, solve, solve_angles
    from granflow.solver.diagnostics import SolverDivergence
    from granflow.solver.grid import Grid
    from granflow.solver.model import VARIANTS, make_law
    from granflow.solver.problem import Problem
    from granflow.solver.projection import solve_projection
    from granflow.solver.steady import solve_steady

__all__ = ["VARIANTS", "Grid", "Problem", "SolverDivergence", "build_problem", "chute_bounds",
           "make_law", "solve", "solve_angles", "solve_projection", "solve_steady"]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
