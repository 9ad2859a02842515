"""Newtonian flow down a rectangular open channel: the classical series solution.

Half channel ``0 <= y <= b`` (mirror at y = 0, no slip at y = b), ``0 <= z <= H`` (no slip at the
base, traction-free top).  With ``v = (w(y, z), 0, 0)`` Eq. 21 reduces to
``eta lap w = -rho G sin theta``, whose solution is the duct series (e.g. White, Viscous Fluid
Flow, section 3-3, for the duct of width 2b and depth 2H mirrored at the free surface):

``w = A [ (b^2 - y^2)/2 - sum_{n odd} 16 b^2 (-1)^((n-1)/2) / (n pi)^3
          cos(k_n y) cosh(k_n (z - H)) / cosh(k_n H) ]``,  ``k_n = n pi / (2 b)``,
``A = rho G sin theta / eta``.  The pressure is lithostatic, ``P = rho G cos theta (H - z)``.
"""

from __future__ import annotations

import numpy as np

from granflow.solver.grid import Grid
from granflow.solver.model import make_law
from granflow.solver.problem import Problem, Staggered, gravity


def series(y, z, b: float, H: float, A: float, terms: int = 400):
    """``(w, dw/dy, dw/dz)`` of the open channel (module docstring), ``terms`` odd modes."""
    y, z = np.broadcast_arrays(np.asarray(y, float), np.asarray(z, float))
    w, wy, wz = 0.5 * (b**2 - y**2), -y, np.zeros_like(z)
    for m in range(terms):
        n = 2 * m + 1
        k = n * np.pi / (2.0 * b)
        # cosh(k (z - H)) / cosh(k H) and sinh(k (z - H)) / cosh(k H) without overflow
        far, near = np.exp(-k * (2.0 * H - z)), np.exp(-k * z)
        norm = 1.0 + np.exp(-2.0 * k * H)
        ch, sh = (far + near) / norm, (far - near) / norm
        c = 16.0 * b**2 * (-1) ** m / (n * np.pi) ** 3
        w = w - c * np.cos(k * y) * ch
        wy = wy + c * k * np.sin(k * y) * ch
        wz = wz - c * k * np.cos(k * y) * sh
    return A * w, A * wy, A * wz


def problem(ny: int, nz: int, b: float = 10.0, H: float = 10.0, angle_tan: float = 0.5,
            eta: float = 5.0, rho: float = 0.6) -> Problem:
    """The open channel as a :class:`Problem` (Newtonian law, traction-free top)."""
    grid = Grid(ny, nz, y_max=b, z_min=0.0, z_max=H)
    return Problem(grid=grid, rho=Staggered.sample(grid, lambda Y, Z: rho),
                   theta=Staggered.sample(grid, lambda Y, Z: 1.0),
                   traction=np.zeros((3, ny)), gravity=gravity(angle_tan),
                   law=make_law("newtonian", eta=eta), gdot_reg=0.0, side="wall")


def exact(prob: Problem):
    """Exact ``(w, P)`` at the cell centres of ``prob``."""
    g = prob.grid
    Y, Z = g.points("c")
    rho = float(prob.rho.c.mean())
    A = rho * prob.gravity[0] / prob.law.eta
    return (series(Y, Z - g.z_min, g.y_max, g.z_max - g.z_min, A)[0],
            -rho * prob.gravity[2] * (g.z_max - Z))
