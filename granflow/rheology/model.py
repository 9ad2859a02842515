"""Eq. 5: the stress of the second-order model for a general velocity gradient.

Index convention, fixed once for all of granflow: ``L[..., i, j] = dv_i / dx_j`` with components
ordered (x, y, z).  Stresses are negative in compression.
"""

from __future__ import annotations

import numpy as np


def _deviator(A):
    """``A - tr(A)/3 1`` of (..., 3, 3) tensors, as a new array (in ``A``'s memory layout)."""
    out = np.array(A, dtype=float, order="K")
    third = np.trace(out, axis1=-2, axis2=-1) / 3.0
    for k in range(3):
        out[..., k, k] -= third
    return out


def shear_rate_of_components(L, gdot_reg: float = 0.0) -> np.ndarray:
    """:func:`shear_rate` from the components ``L[i][j]`` (arrays of one shape, or the scalar 0
    where a component vanishes), summed component by component (``D'_ij = (L_ij + L_ji)/2 -
    delta_ij tr(L)/3``, the six independent ones): a gradient of many grid points and averaging
    blocks costs a few of its component arrays."""
    third = (L[0][0] + L[1][1] + L[2][2]) / 3.0
    total = np.zeros(np.broadcast_shapes(*(np.shape(c) for row in L for c in row)))
    for i in range(3):
        for j in range(i, 3):
            d = L[i][i] - third if i == j else 0.5 * (L[i][j] + L[j][i])
            d = d * d
            total += d if i == j else 2.0 * d
    total *= 2.0
    total += gdot_reg**2
    return np.sqrt(total, out=total)


def shear_rate(L, gdot_reg: float = 0.0) -> np.ndarray:
    """Shear rate ``gdot = sqrt(2 D':D' + gdot_reg^2)`` of a velocity gradient ``L`` (..., 3, 3)
    (:func:`shear_rate_of_components`, no (..., 3, 3) temporaries)."""
    L = np.moveaxis(np.asarray(L, dtype=float), (-2, -1), (0, 1))
    return shear_rate_of_components(L, gdot_reg)


def strain_rate_parts(L, gdot_reg: float = 0.0):
    """Strain-rate tensor, spin tensor and shear rate of a velocity gradient.

    Parameters
    ----------
    L : array_like, shape (..., 3, 3)
        Velocity gradient ``L_ij = dv_i/dx_j``.
    gdot_reg : float
        Regularisation of the shear rate, ``gdot = sqrt(2 D':D' + gdot_reg^2)``; zero by default.

    Returns
    -------
    D, W : ndarray, shape (..., 3, 3)
        ``D = (L + L^T)/2`` and ``W = (L - L^T)/2``.
    gdot : ndarray, shape (...)
        :func:`shear_rate`.
    """
    L = np.asarray(L, dtype=float)
    Lt = np.swapaxes(L, -1, -2)
    return 0.5 * (L + Lt), 0.5 * (L - Lt), shear_rate(L, gdot_reg)


def second_order_stress(L, P, mu1, mu2, mu3, gdot_reg: float = 0.0):
    """Cauchy stress of the second-order model, Eq. 5.

    ``sigma = P [ -1 + mu1 (2/gdot) D' - mu2 (2/gdot)^2 (D^2)' - mu3 (2/gdot)^2 (D W - W D) ]``

    In simple shear ``v_x(z)`` this gives ``sigma_xz = mu1 P sign(dv_x/dz)``,
    ``N1 = sigma_xx - sigma_zz = 4 mu3 P`` and ``N2 = sigma_zz - sigma_yy = -(mu2 + 2 mu3) P``
    (Eq. 14).

    Parameters
    ----------
    L : array_like, shape (..., 3, 3)
        Velocity gradient, ``L_ij = dv_i/dx_j``.
    P : array_like, shape (...)
        Pressure ``-tr(sigma)/3``.
    mu1, mu2, mu3 : array_like, broadcastable to shape (...)
        Coefficients of the three deviatoric terms.
    gdot_reg : float
        Shear-rate regularisation passed to :func:`strain_rate_parts`.

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    D, W, gdot = strain_rate_parts(L, gdot_reg)
    P = np.asarray(P, dtype=float)[..., None, None]
    mu1 = np.asarray(mu1, dtype=float)[..., None, None]
    mu2 = np.asarray(mu2, dtype=float)[..., None, None]
    mu3 = np.asarray(mu3, dtype=float)[..., None, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (2.0 / gdot)[..., None, None]
    Dp = _deviator(D)
    D2p = _deviator(D @ D)
    corot = D @ W - W @ D
    return P * (-np.eye(3) + mu1 * a * Dp - mu2 * a**2 * D2p - mu3 * a**2 * corot)
