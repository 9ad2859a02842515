"""Second-order fluid with constant coefficients in the open channel: rectilinear flow and its
pressure correction.

Law: ``sigma = -P 1 + c1 D' - c2 (D^2)' - c3 (D W - W D)`` with constants ``c1 = 2 eta``,
``c2 = 4 alpha2``, ``c3 = 4 alpha3``.  Try ``v = (w(y, z), 0, 0)``; with ``a = w_y``, ``b = w_z``:
``(D^2)' = (1/4) diag(a^2 + b^2, a^2, b^2) + (1/4) ab (e_y e_z + e_z e_y) - (a^2 + b^2)/6 1`` and
``D W - W D = (1/2) [ -(a^2 + b^2) e_x e_x + a^2 e_y e_y + b^2 e_z e_z + ab (e_y e_z + e_z e_y) ]``, so

``sigma_yy = -Q - k a^2``, ``sigma_zz = -Q - k b^2``, ``sigma_yz = -k a b``,
``Q = P - c2 |grad w|^2 / 6``, ``k = c2/4 + c3/2 = alpha2 + 2 alpha3``.

The x balance is Newtonian, ``lap w = -s``, ``s = rho G sin(theta) / eta``.  Using
``d_y(a^2) + d_z(ab) = a lap w + d_y(|grad w|^2/2)`` (and its z twin) with constant ``lap w``, the
transverse balances become ``grad [ Q + k (w lap w + |grad w|^2/2) ] = rho G_z z_hat``:

``P = rho G cos(theta) (H - z) + c2 |grad w|^2 / 6 - k (|grad w|^2 / 2 - s w)``,

with the top normal traction ``sigma_zz(H) = -Q(H) = k (a^2/2 - s w)`` (b = 0 on the top).  So:

- if ``k = 0`` (zero second normal-stress difference, ``N2 = -(mu2 + 2 mu3) P = 0``) the rectilinear
  Newtonian velocity with ``P = P_lith + (2/3) alpha2 |grad w|^2`` solves the problem under a
  traction-free top: no secondary flow, and that pressure correction;
- if ``k != 0`` it does so only under the normal top traction ``k (a^2/2 - s w)``; a traction-free top
  then drives a secondary flow.

Under a free surface instead, the hydrostatic head of a displaced surface supplies that traction:
to first order in ``k``, with ``d sigma_zz / dz = rho G cos(theta)`` at the top,
``h = H - k (a^2/2 - s w) / (rho G cos theta) + const`` (:func:`first_order_surface`).  At the
centre ``a = 0`` and ``w`` is largest, at the wall ``w = 0``, so for ``k > 0`` (``N2 < 0``) the
surface bulges up at the centre, for ``k < 0`` down (Tanner 1970; Wineman & Pipkin 1966).

Shallow wide layer (``H << b``).  Away from the wall ``w = s z (2H - z) / 2`` (z from the base),
so at the centre ``a = 0`` and ``w = s H^2 / 2``; at the wall ``w = 0`` and, from the wall-layer
series ``w = s [z (2H - z)/2 - sum_{n odd} 16 H^2 / (n pi)^3 sin(n pi z / 2H)
exp(-n pi (b - y) / 2H)]``, ``a = -(8 C / pi^2) s H`` on the surface (``C = 0.9159...``,
Catalan's constant).  The bulge is then, with corrections ``O(exp(-pi b / 2H))`` and ``O(k^2)``,

``h(0) - h(b) = k (s H)^2 [1 + (8 C / pi^2)^2] / (2 rho G cos theta)
             = -0.7756 N2(gdot_base) / (rho G cos theta)``

(:func:`thin_layer_bulge`), with ``N2(gdot) = -k gdot^2`` the second normal-stress difference
of simple shear at the base shear rate ``gdot_base = s H``: linear in N2 and of the opposite
sign.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from granflow.solver.model import make_law
from granflow.solver.problems import open_channel


def problem(ny: int, nz: int, alpha2: float = 20.0, alpha3: float = -10.0, eta: float = 5.0,
            matched_top: bool = False, **kw):
    """Open channel with the constant-coefficient second-order fluid.

    ``matched_top`` imposes the normal traction under which rectilinear flow is exact (module
    docstring); otherwise the top is traction-free.
    """
    base = open_channel.problem(ny, nz, eta=eta, **kw)
    prob = replace(base, law=make_law("second_order_fluid", eta=eta, alpha2=alpha2, alpha3=alpha3))
    if matched_top:
        g = prob.grid
        w, a, _ = _series(prob, g.y, np.full(g.ny, g.z_max))
        k, s = _k(prob), _s(prob)
        traction = np.zeros((3, g.ny))
        traction[2] = k * (0.5 * a**2 - s * w)
        prob = replace(prob, traction=traction)
    return prob


def _k(prob):
    return prob.law.alpha2 + 2.0 * prob.law.alpha3


def _s(prob):
    return float(prob.rho.c.mean()) * prob.gravity[0] / prob.law.eta


def _series(prob, Y, Z):
    g = prob.grid
    return open_channel.series(Y, Z - g.z_min, g.y_max, g.z_max - g.z_min, _s(prob))


def exact(prob) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(w, P, P - P_lith)`` of the rectilinear solution at the cell centres (module docstring)."""
    g = prob.grid
    Y, Z = g.points("c")
    w, a, b = _series(prob, Y, Z)
    grad2 = a**2 + b**2
    rho = float(prob.rho.c.mean())
    correction = 4.0 * prob.law.alpha2 * grad2 / 6.0 - _k(prob) * (0.5 * grad2 - _s(prob) * w)
    return w, -rho * prob.gravity[2] * (g.z_max - Z) + correction, correction


def first_order_surface(prob) -> np.ndarray:
    """First-order free surface ``h - mean(h)`` at the cell columns (module docstring), the mean
    over the columns removed (a mass constraint fixes the level)."""
    g = prob.grid
    w, a, _ = _series(prob, g.y, np.full(g.ny, g.z_max))
    rho = float(prob.rho.c.mean())
    dh = -_k(prob) * (0.5 * a**2 - _s(prob) * w) / (-rho * prob.gravity[2])
    return dh - dh.mean()


#: Catalan's constant, sum over odd n of (-1)^((n-1)/2) / n^2.
CATALAN = 0.915965594177219


def thin_layer_bulge(prob) -> float:
    """Leading-order bulge ``h(0) - h(b)`` of a shallow wide layer (module docstring)."""
    g = prob.grid
    rho, H = float(prob.rho.c.mean()), g.z_max - g.z_min
    wall_slope = 8.0 * CATALAN / np.pi**2
    return _k(prob) * (_s(prob) * H) ** 2 * (1.0 + wall_slope**2) / (-2.0 * rho * prob.gravity[2])
