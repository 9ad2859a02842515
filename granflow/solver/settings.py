"""The solver's settings: one frozen object with every default, written whole into each
solution's attributes (``settings``), so that a solver file says how it was made."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field


@dataclass(frozen=True)
class SolverSettings:
    """What :func:`granflow.solver.solve_chute` does with the DEM inputs it is given.

    Parameters
    ----------
    solver : {'steady', 'projection'}
        Steady Newton solver with continuation in ``gdot_reg``, or the paper's explicit
        projection method.
    variant : str
        ``second_order``, ``mu2_zero``, ``mu3_zero``, ``first_order`` (:mod:`.variants`), or the
        verification laws ``newtonian`` and ``second_order_fluid`` (with ``law_options``).
    ny, nz : int
        Solver grid, cells in y and z (the paper's 20 x 40).
    gdot_reg : float
        Regularisation ``gdot = sqrt(2 D':D' + gdot_reg^2)`` (units sqrt(G/d)).
    y_max : float
        Side of the domain (the paper's 10 d).
    z_min, z_max : float or None
        Bottom and top of the domain; ``None``: :func:`granflow.solver.api.chute_bounds`.
    symmetrise : bool
        Average inputs that cover negative y with their mirror image.
    p_floor : float
        Pressure floor of the granular law (:class:`.model.GranularLaw`).
    stabilisation : float
        Time scale of the Rhie-Chow pressure term (:class:`.problem.Problem`).
    theta_floor : float
        Floor of the sampled DEM Theta (the law divides by powers of it).
    initial : {'hydrostatic', 'zero'}
        Initial state (:func:`granflow.solver.api.initial_state`).
    flow_fraction : float
        Threshold of the flowing zone of the DEM-vs-solver metrics.
    solver_options : dict
        Passed to :func:`.steady.solve_steady` or :func:`.projection.solve_projection` (``tol``,
        ``reg_start``, ``dt``, ``dt_policy``, ``max_wall_time``, ...).
    law_options : dict
        Passed to :func:`.model.make_law` (``eta``, ``alpha2``, ``alpha3``).
    top : {'traction', 'free_surface'}
        The top boundary: the flat ``z_max`` under the DEM traction sigma . z_hat (the paper's),
        or a traction-free steady free surface ``h(y)`` solved for (:mod:`.surface`; steady
        solver only).
    """

    solver: str = "steady"
    variant: str = "second_order"
    ny: int = 20
    nz: int = 40
    gdot_reg: float = 1e-3
    y_max: float = 10.0
    z_min: float | None = None
    z_max: float | None = None
    symmetrise: bool = True
    p_floor: float = 1e-3
    stabilisation: float = 1e-2
    theta_floor: float = 1e-10
    initial: str = "hydrostatic"
    flow_fraction: float = 1e-2
    solver_options: dict = field(default_factory=dict)
    law_options: dict = field(default_factory=dict)
    top: str = "traction"

    def as_dict(self) -> dict:
        """Every setting by name (the ``settings`` attribute of a solution)."""
        return dataclasses.asdict(self)


#: The top boundaries :class:`SolverSettings` takes.
TOPS = ("traction", "free_surface")

#: The defaults, for the command line's ``--help``.
DEFAULTS = SolverSettings()
