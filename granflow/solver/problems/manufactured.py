"""A manufactured solution through the full second-order granular operator.

Smooth fields on the paper's domain that satisfy every boundary condition of the chute (mirror at
y = 0; v_x = v_y = 0 and v_z, P even at y = y_max; no slip at z_min), with ``P > 0``:

``v_x = U cos(pi eta/2) sin(pi s/2)``, ``v_y = V sin(pi eta) sin(pi s)``,
``v_z = W cos(pi eta) sin^2(pi s/2)``, ``P = P0 (1.6 - s) + P1 cos(pi eta)``,
``eta = y / y_max``, ``s = (z - z_min)/(z_max - z_min)``; rho and Theta vary smoothly in y and z.
The stress is Eq. 5 evaluated by :func:`granflow.rheology.second_order_stress` on the analytic
velocity gradient, its divergence by fourth-order differences with a step of 1e-3 (error far
below any grid's); the sources make these fields an exact solution of the continuous problem,
and the exact top traction is imposed.
"""

from __future__ import annotations

import numpy as np

from granflow.rheology.model import second_order_stress, strain_rate_parts
from granflow.solver.grid import Grid
from granflow.solver.model import make_law
from granflow.solver.problem import Problem, Staggered, gravity

#: The paper's chute domain ``(y_max, z_min, z_max)`` in d (Section 3.2).
PAPER_DOMAIN = (10.0, 5.49, 24.25)

U, V, W, P0, P1 = 1.0, 0.05, 0.05, 10.0, 0.5


def _coords(grid: Grid, Y, Z):
    return Y / grid.y_max, (Z - grid.z_min) / (grid.z_max - grid.z_min)


def fields(grid: Grid, Y, Z):
    """Exact ``(v (3,...), P, L (..., 3, 3), rho, Theta)`` at points ``(Y, Z)``."""
    e, s = _coords(grid, Y, Z)
    a, c = np.pi / grid.y_max, np.pi / (grid.z_max - grid.z_min)
    v = np.array([U * np.cos(np.pi * e / 2) * np.sin(np.pi * s / 2),
                  V * np.sin(np.pi * e) * np.sin(np.pi * s),
                  W * np.cos(np.pi * e) * np.sin(np.pi * s / 2) ** 2])
    L = np.zeros(np.shape(Y) + (3, 3))
    L[..., 0, 1] = -U * a / 2 * np.sin(np.pi * e / 2) * np.sin(np.pi * s / 2)
    L[..., 0, 2] = U * c / 2 * np.cos(np.pi * e / 2) * np.cos(np.pi * s / 2)
    L[..., 1, 1] = V * a * np.cos(np.pi * e) * np.sin(np.pi * s)
    L[..., 1, 2] = V * c * np.sin(np.pi * e) * np.cos(np.pi * s)
    L[..., 2, 1] = -W * a * np.sin(np.pi * e) * np.sin(np.pi * s / 2) ** 2
    L[..., 2, 2] = W * c / 2 * np.cos(np.pi * e) * np.sin(np.pi * s)
    P = P0 * (1.6 - s) + P1 * np.cos(np.pi * e)
    rho = 0.6 - 0.05 * s**2 + 0.02 * np.cos(np.pi * e) * s
    theta = 1e-3 * np.exp(3.0 * s) * (1.0 + 0.3 * np.cos(np.pi * e))
    return v, P, L, rho, theta


def stress(grid: Grid, law, gdot_reg: float, Y, Z):
    """Exact Eq. 5 stress ``(..., 3, 3)`` at ``(Y, Z)``."""
    _, P, L, _, theta = fields(grid, Y, Z)
    _, _, gdot = strain_rate_parts(L, gdot_reg)
    mu1, mu2, mu3, _ = law.mu(gdot, P, theta)
    return second_order_stress(L, P, mu1, mu2, mu3, gdot_reg)


def _d4(fn, Y, Z, axis: int, h: float = 1e-3):
    """Fourth-order central difference of ``fn(Y, Z)`` along y (0) or z (1)."""
    dy, dz = (h, 0.0) if axis == 0 else (0.0, h)
    f = [fn(Y + m * dy, Z + m * dz) for m in (-2, -1, 1, 2)]
    return (f[0] - 8 * f[1] + 8 * f[2] - f[3]) / (12 * h)


def problem(ny: int, nz: int, variant: str = "second_order", gdot_reg: float = 0.05,
            angle_tan: float = 0.6, grid: Grid | None = None) -> Problem:
    """The manufactured problem on an ``ny x nz`` grid of the paper's domain."""
    grid = grid or Grid(ny, nz, *PAPER_DOMAIN)
    law = make_law(variant)
    G = gravity(angle_tan)
    src = sources(grid, law, gdot_reg, G, *grid.points("c"))
    yt = grid.y
    top = stress(grid, law, gdot_reg, yt, np.full_like(yt, grid.z_max))[:, :, 2].T
    sample = lambda k: Staggered.sample(grid, lambda y, z: fields(grid, y, z)[k])
    return Problem(grid=grid, rho=sample(3), theta=sample(4), traction=top, gravity=G, law=law,
                   gdot_reg=gdot_reg, source=src)


def sources(grid: Grid, law, gdot_reg: float, G: np.ndarray, Y, Z) -> np.ndarray:
    """Sources ``(4, ...)`` at the points ``(Y, Z)`` that make the fields an exact solution:
    minus the momentum residual ``div sigma + rho (G - (v . grad) v)`` and ``div(rho v)``."""
    v, _, L, rho, _ = fields(grid, Y, Z)
    sig = lambda y, z: stress(grid, law, gdot_reg, y, z)
    div = _d4(sig, Y, Z, 0)[..., :, 1] + _d4(sig, Y, Z, 1)[..., :, 2]
    adv = v[1][..., None] * L[..., :, 1] + v[2][..., None] * L[..., :, 2]
    src = np.empty((4,) + np.shape(Y))
    src[:3] = -np.moveaxis(div + rho[..., None] * (G - adv), -1, 0)
    mass = lambda y, z: fields(grid, y, z)[3] * fields(grid, y, z)[0]
    src[3] = _d4(mass, Y, Z, 0)[1] + _d4(mass, Y, Z, 1)[2]
    return src


def exact(prob: Problem) -> np.ndarray:
    """Exact state ``(v_x, v_y, v_z, P)`` at the cell centres, shape (4, ny, nz)."""
    v, P, *_ = fields(prob.grid, *prob.grid.points("c"))
    return np.concatenate([v, P[None]])
