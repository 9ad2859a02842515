"""Finite-difference solver of the inclined-chute cross-section (Section 3.2, Eqs. 21-24).

Two solvers of the same discrete equations (:mod:`.equations`): the paper's explicit projection
method (:mod:`.projection`) and a steady Newton solver with continuation in the shear-rate
regularisation (:mod:`.steady`).  :func:`solve_chute` is the labelled entry point and
:class:`SolverSettings` holds its settings.
"""

from typing import TYPE_CHECKING

from granflow._lazy import lazy_exports

#: Public names by defining module, imported on first use.
_EXPORTS = {
    "granflow.solver.api": ("build_problem", "chute_bounds", "solve_angles", "solve_chute"),
    "granflow.solver.diagnostics": ("SolverDivergence",),
    "granflow.solver.grid": ("Grid",),
    "granflow.solver.model": ("make_law",),
    "granflow.solver.problem": ("Problem",),
    "granflow.solver.projection": ("solve_projection",),
    "granflow.solver.settings": ("SolverSettings",),
    "granflow.solver.steady": ("solve_steady",),
    "granflow.solver.variants": ("GRANULAR_VARIANTS", "VARIANTS"),
}

if TYPE_CHECKING:
    from granflow.solver.api import build_problem, chute_bounds, solve_angles, solve_chute
    from granflow.solver.diagnostics import SolverDivergence
    from granflow.solver.grid import Grid
    from granflow.solver.model import make_law
    from granflow.solver.problem import Problem
    from granflow.solver.projection import solve_projection
    from granflow.solver.settings import SolverSettings
    from granflow.solver.steady import solve_steady
    from granflow.solver.variants import GRANULAR_VARIANTS, VARIANTS

__all__ = ["GRANULAR_VARIANTS", "VARIANTS", "Grid", "Problem", "SolverDivergence", "SolverSettings",
           "build_problem", "chute_bounds", "make_law", "solve_angles", "solve_chute",
           "solve_projection", "solve_steady"]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
