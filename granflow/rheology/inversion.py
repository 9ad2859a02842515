"""Inversion of Eq. 5: mu1, mu2, mu3 from a measured stress (Eq. 15 and its general form).

Eq. 5 writes the deviatoric stress as ``s = sigma + P 1 = P (mu1 B1 + mu2 B2 + mu3 B3)`` with the
basis tensors

    B1 = (2/gdot) D',   B2 = -(2/gdot)^2 (D^2)',   B3 = -(2/gdot)^2 (D W - W D).

Orthogonality under ``A:B = A_ij B_ij`` (the four tensors of the paper are 1, B1, B2, B3):

* ``1`` is orthogonal to B1, B2 and B3: all three are traceless (``tr(DW - WD) = 0`` always).
* ``B3`` is orthogonal to B1 and B2 for every L: ``D':(DW - WD) = tr(D' D W) - tr(D D' W) = 0`` since
  D' and D commute, and ``(D^2)':(DW - WD) = tr(D^3 W) - tr(D^2 W D) = 0``.
* ``B1`` and ``B2`` are orthogonal only when ``tr(D'^3) + 2 e D':D' = 0`` with ``e = tr(D)/3``;
  for an isochoric flow that is ``det D' = 0``.  Planar shear (one non-zero gradient component,
  D' eigenvalues ``(gdot/2, 0, -gdot/2)``) satisfies it, which is what makes the component formulas
  of Eq. 15 exact.  A flow with several gradient components generally does not (the chute's
  cross-section, with ``v_x(y, z)`` and a secondary flow; any flow with an extensional part), and
  in uniaxial extension or compression B2 is parallel to B1, so mu1 and mu2 cannot be separated.
  B3 vanishes where D and W commute (no spin, ``W = 0``, or a spin about a principal axis of D
  whose perpendicular strain rates are equal); mu3 is then undetermined.

:func:`project_stress` therefore solves the 2 x 2 Gram system for (mu1, mu2) and divides by
``B3:B3`` for mu3: exact for any stress built with Eq. 5 wherever B1, B2 are independent, and equal
to the plain projections ``s:B_k / (P B_k:B_k)`` where the basis is orthogonal.

Note on the paper's Eq. 15: its inner-product expressions for mu2 and mu3 lack a minus sign (with
Eq. 14, ``sigma:(D^2)' = -mu2 P gdot^2 / 6`` and ``sigma:(DW - WD) = -2 mu3 P gdot^2``); the
component expressions, used here, are right.
"""

from __future__ import annotations

import numpy as np

from granflow.rheology.model import _deviator, strain_rate_parts


def _norm(A):
    return np.sqrt(np.einsum("...ij,...ij->...", A, A))


def planar_inversion(sigma_xx, sigma_yy, sigma_zz, sigma_xz, P):
    """mu1, mu2, mu3 of a planar shear flow ``v_x(z)`` from its stress, Eq. 15.

    Parameters
    ----------
    sigma_xx, sigma_yy, sigma_zz, sigma_xz : array_like
        Stress components (compression negative), x the flow, y the vorticity and z the gradient
        direction.
    P : array_like
        Pressure ``-tr(sigma)/3``.

    Returns
    -------
    mu1, mu2, mu3 : ndarray
        ``|sigma_xz|/P``, ``-(sigma_xx + sigma_zz - 2 sigma_yy)/(2P)``, ``(sigma_xx - sigma_zz)/(4P)``.
    """
    sxx, syy, szz, sxz, P = (np.asarray(a, dtype=float) for a in
                             (sigma_xx, sigma_yy, sigma_zz, sigma_xz, P))
    return np.abs(sxz) / P, -(sxx + szz - 2.0 * syy) / (2.0 * P), (sxx - szz) / (4.0 * P)


def basis_tensors(L, gdot_reg: float = 0.0):
    """The deviatoric basis tensors B1, B2, B3 of Eq. 5 (module docstring), shape ``(..., 3, 3, 3)``.

    The first trailing axis of length 3 indexes k = 1, 2, 3; ``L[..., i, j] = dv_i/dx_j``.
    """
    D, W, gdot = strain_rate_parts(L, gdot_reg)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (2.0 / gdot)[..., None, None]
    return np.stack([a * _deviator(D), -a**2 * _deviator(D @ D), -a**2 * (D @ W - W @ D)], axis=-3)


def project_stress(sigma, L, rtol: float = 1e-9, gdot_reg: float = 0.0):
    """mu1, mu2, mu3 of a general flow by projecting the stress onto the basis of Eq. 5.

    Parameters
    ----------
    sigma : array_like, shape (..., 3, 3)
        Measured stress (compression negative).
    L : array_like, shape (..., 3, 3)
        Velocity gradient ``L_ij = dv_i/dx_j``.
    rtol : float
        A coefficient is NaN where its Gram determinant (B1, B2) or ``B3:B3`` is below ``rtol`` times
        the product of the norms involved: the basis is degenerate there (module docstring).
    gdot_reg : float
        Shear-rate regularisation of :func:`granflow.rheology.model.strain_rate_parts`.

    Returns
    -------
    mu1, mu2, mu3 : ndarray, shape (...)
        Least-squares coefficients; exact for a stress from Eq. 5 where the basis is not degenerate.
    P : ndarray, shape (...)
        ``-tr(sigma)/3``.
    cos12 : ndarray, shape (...)
        ``B1:B2 / (|B1| |B2|)``, zero where the basis is orthogonal (planar shear).
    residual : ndarray, shape (...)
        ``|s - P sum_k mu_k B_k| / |s|``: the share of the deviatoric stress ``s`` that Eq. 5 cannot
        represent for this L.
    """
    sigma = np.asarray(sigma, dtype=float)
    B = basis_tensors(L, gdot_reg)
    P = -np.trace(sigma, axis1=-2, axis2=-1) / 3.0
    s = sigma + P[..., None, None] * np.eye(3)
    G = np.einsum("...kij,...lij->...kl", B, B)
    b = np.einsum("...ij,...kij->...k", s, B) / P[..., None]
    g11, g22, g12, g33 = G[..., 0, 0], G[..., 1, 1], G[..., 0, 1], G[..., 2, 2]
    det = g11 * g22 - g12**2
    with np.errstate(divide="ignore", invalid="ignore"):
        ok12 = det > rtol * g11 * g22
        ok3 = g33 > rtol * np.sqrt(g11 * g22)
        mu1 = np.where(ok12, (g22 * b[..., 0] - g12 * b[..., 1]) / det, np.nan)
        mu2 = np.where(ok12, (g11 * b[..., 1] - g12 * b[..., 0]) / det, np.nan)
        mu3 = np.where(ok3, b[..., 2] / g33, np.nan)
        cos12 = g12 / np.sqrt(g11 * g22)
        mu = np.stack([mu1, mu2, mu3], axis=-1)
        fit = P[..., None, None] * np.einsum("...k,...kij->...ij", np.nan_to_num(mu), B)
        residual = _norm(s - fit) / _norm(s)
    return mu1, mu2, mu3, P, cos12, residual
