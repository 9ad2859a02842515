"""Second-order finite-difference operators on the cell-centred grid of :mod:`.grid`.

Every operator states where its input and output live, in the notation of xgcm's grid ufuncs:
``c+g`` is a cell field with its ghost layer, shape (ny+2, nz+2); ``c`` cells (ny, nz); ``fy``
y-faces (ny+1, nz); ``fz`` z-faces (ny, nz+1).  Compact differences across a face are used for
the derivative normal to it, and the average of the two neighbouring centred differences for the
derivative along it, so the viscous operator has a compact 3 x 3 stencil without odd-even
decoupling of the velocity.
"""

from __future__ import annotations

import numpy as np


def ddy_fy(ap: np.ndarray, hy: float) -> np.ndarray:
    """``(c+g) -> (fy)``: compact ``d/dy`` across the y-faces."""
    return (ap[1:, 1:-1] - ap[:-1, 1:-1]) / hy


def ddz_fz(ap: np.ndarray, hz: float) -> np.ndarray:
    """``(c+g) -> (fz)``: compact ``d/dz`` across the z-faces."""
    return (ap[1:-1, 1:] - ap[1:-1, :-1]) / hz


def ddz_fy(ap: np.ndarray, hz: float) -> np.ndarray:
    """``(c+g) -> (fy)``: ``d/dz`` on the y-faces, the mean of the centred differences of the two
    neighbouring cells (ghost columns included, hence the corner ghosts)."""
    dz = (ap[:, 2:] - ap[:, :-2]) / (2.0 * hz)
    return 0.5 * (dz[1:] + dz[:-1])


def ddy_fz(ap: np.ndarray, hy: float) -> np.ndarray:
    """``(c+g) -> (fz)``: ``d/dy`` on the z-faces, mean of the two neighbouring centred differences."""
    dy = (ap[2:, :] - ap[:-2, :]) / (2.0 * hy)
    return 0.5 * (dy[:, 1:] + dy[:, :-1])


def ddy_c(ap: np.ndarray, hy: float) -> np.ndarray:
    """``(c+g) -> (c)``: centred ``d/dy``."""
    return (ap[2:, 1:-1] - ap[:-2, 1:-1]) / (2.0 * hy)


def ddz_c(ap: np.ndarray, hz: float) -> np.ndarray:
    """``(c+g) -> (c)``: centred ``d/dz``."""
    return (ap[1:-1, 2:] - ap[1:-1, :-2]) / (2.0 * hz)


def avg_fy(ap: np.ndarray) -> np.ndarray:
    """``(c+g) -> (fy)``: mean of the two cells beside each y-face."""
    return 0.5 * (ap[1:, 1:-1] + ap[:-1, 1:-1])


def avg_fz(ap: np.ndarray) -> np.ndarray:
    """``(c+g) -> (fz)``: mean of the two cells beside each z-face."""
    return 0.5 * (ap[1:-1, 1:] + ap[1:-1, :-1])


def div_faces(fy: np.ndarray, fz: np.ndarray, hy: float, hz: float) -> np.ndarray:
    """``(fy), (fz) -> (c)``: finite-volume divergence of a flux given on the faces."""
    return (fy[1:] - fy[:-1]) / hy + (fz[:, 1:] - fz[:, :-1]) / hz


def pressure_jump_fy(pp: np.ndarray, hy: float) -> np.ndarray:
    """``(c+g) -> (fy)``: compact minus interpolated centred pressure gradient across y-faces.

    ``(P_{j+1} - P_j)/h - (G_j + G_{j+1})/2`` with ``G`` the centred gradient: O(h^2) for smooth
    P, large for an odd-even (checkerboard) mode.  It is the Rhie-Chow flux correction; the two
    boundary faces, where the mass flux is fixed by the boundary condition, get zero.
    """
    g = (pp[2:, 1:-1] - pp[:-2, 1:-1]) / (2.0 * hy)
    out = np.zeros((pp.shape[0] - 1, pp.shape[1] - 2))
    out[1:-1] = (pp[2:-1, 1:-1] - pp[1:-2, 1:-1]) / hy - 0.5 * (g[1:] + g[:-1])
    return out


def pressure_jump_fz(pp: np.ndarray, hz: float) -> np.ndarray:
    """``(c+g) -> (fz)``: the z-face analogue of :func:`pressure_jump_fy`."""
    g = (pp[1:-1, 2:] - pp[1:-1, :-2]) / (2.0 * hz)
    out = np.zeros((pp.shape[0] - 2, pp.shape[1] - 1))
    out[:, 1:-1] = (pp[1:-1, 2:-1] - pp[1:-1, 1:-2]) / hz - 0.5 * (g[:, 1:] + g[:, :-1])
    return out
