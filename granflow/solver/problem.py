"""The discrete problem: grid, DEM inputs sampled where the equations need them, law, gravity."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from granflow.solver.grid import Grid
from granflow.solver.settings import SolverSettings


@dataclass(frozen=True)
class Staggered:
    """A scalar input at cell centres ``c`` (ny, nz), y-faces ``fy`` (ny+1, nz), z-faces ``fz``."""

    c: np.ndarray
    fy: np.ndarray
    fz: np.ndarray

    @classmethod
    def sample(cls, grid: Grid, fn) -> Staggered:
        """Evaluate ``fn(Y, Z)`` at the three positions of ``grid``."""
        return cls(*(np.asarray(fn(*grid.points(w)), dtype=float) * np.ones(grid.points(w)[0].shape)
                     for w in ("c", "fy", "fz")))


@dataclass(frozen=True)
class Problem:
    """Everything the residual needs.

    Parameters
    ----------
    grid : Grid
    rho : Staggered
        Density ``rho_s phi`` from DEM (Eq. 21).
    theta : Staggered
        Dimensionless temperature Theta from DEM.
    traction : ndarray, shape (3, ny)
        ``sigma . z_hat`` at the top face centres (x, y, z components).
    gravity : ndarray, shape (3,)
        ``G (sin theta, 0, -cos theta)``.
    law : GranularLaw or ConstantLaw
    gdot_reg : float
        Shear-rate regularisation ``gdot = sqrt(2 D':D' + gdot_reg^2)``.
    stabilisation : float
        Time scale ``delta`` of the Rhie-Chow pressure term in the mass flux (units sqrt(d/G)).
    source : ndarray, shape (4, ny, nz), optional
        Body sources added to the three momentum equations and to the mass balance (manufactured
        solutions only).
    side : {'mirror', 'wall'}
        The boundary y = y_max: the chute's antisymmetry plane, or a no-slip wall (verification
        channel); see :data:`.grid.RULES`.
    free_surface : bool
        The top is a traction-free steady free surface ``h(y)``, an unknown of the steady solve
        (:mod:`.surface`; ``traction`` must then be zero); False: the flat top ``z_max``.
    mass : float, optional
        Cross-section mass per unit length the free surface keeps; default that of the
        reference rectangle with ``rho`` (:func:`.surface.target_mass`).  Set where ``rho`` is
        not the density the mass was measured with (the predicted phi of the Theta closure).
    """

    grid: Grid
    rho: Staggered
    theta: Staggered
    traction: np.ndarray
    gravity: np.ndarray
    law: object
    gdot_reg: float = SolverSettings.gdot_reg
    stabilisation: float = SolverSettings.stabilisation
    source: np.ndarray | None = field(default=None)
    side: str = "mirror"
    free_surface: bool = False
    mass: float | None = None

    def with_reg(self, gdot_reg: float) -> Problem:
        return replace(self, gdot_reg=float(gdot_reg))

    def describe(self) -> dict:
        out = {"grid": self.grid.as_dict(), "law": self.law.describe(), "gdot_reg": self.gdot_reg,
               "stabilisation": self.stabilisation, "side": self.side,
               "gravity": [float(g) for g in self.gravity]}
        if self.free_surface:
            out["top"] = "free surface"
        if self.mass is not None:
            out["mass"] = float(self.mass)
        return out


def gravity(angle_tan: float, G: float = 1.0) -> np.ndarray:
    """``G (sin theta x_hat - cos theta z_hat)`` for ``tan theta = angle_tan``."""
    c = 1.0 / np.hypot(1.0, angle_tan)
    return np.array([G * angle_tan * c, 0.0, -G * c])
