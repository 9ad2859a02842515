"""Sparse Jacobians of the discrete equations by coloured finite differences.

Every residual of :mod:`.equations` at a cell depends only on unknowns within ``radius = 2``
cells in y and z (the widest stencils are the Rhie-Chow pressure term and the quadratic top
ghost), so unknowns of one field whose cell indices agree modulo ``2 radius + 1`` in both
directions never share a residual row.  Perturbing such a colour at once gives ``25 nf``
residual evaluations per Jacobian, whatever the grid size (Curtis-Powell-Reid).  Composite maps
(the projection's pressure operator, grad then div) have radius 3.  Entries that come out exactly zero are dropped, so the pattern
is the true one.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class ColouredJacobian:
    """Finite-difference Jacobian of ``fun: (nf, ny, nz) -> (mf, ny, nz)``.

    Parameters
    ----------
    nf, mf : int
        Number of unknown fields and residual fields.
    ny, nz : int
        Grid size.
    radius : int
        Stencil radius of ``fun`` (cells, in y and z).
    """

    def __init__(self, nf: int, mf: int, ny: int, nz: int, radius: int = 2):
        spacing = 2 * radius + 1
        self.nf, self.mf, self.ny, self.nz = nf, mf, ny, nz
        self.colours = []
        jj, kk = np.meshgrid(np.arange(ny), np.arange(nz), indexing="ij")
        rows = np.arange(mf * ny * nz).reshape(mf, ny, nz)
        for a in range(spacing):
            jo = jj - (jj - a + radius) % spacing + radius  # owner column index in y
            for b in range(spacing):
                ko = kk - (kk - b + radius) % spacing + radius
                ok = (jo < ny) & (ko < nz)
                mask = np.zeros((ny, nz), dtype=bool)
                mask[a::spacing, b::spacing] = True
                for f in range(nf):
                    cols = (f * ny + np.where(ok, jo, 0)) * nz + np.where(ok, ko, 0)
                    self.colours.append((f, mask, np.broadcast_to(ok, (mf, ny, nz)).ravel(),
                                         rows.ravel(), np.broadcast_to(cols, (mf, ny, nz)).ravel()))

    def __call__(self, fun, u: np.ndarray, r0: np.ndarray | None = None, step=None) -> sp.csc_matrix:
        """Jacobian at ``u`` as a CSC matrix of shape ``(mf ny nz, nf ny nz)``.

        Parameters
        ----------
        step : array of shape (nf,), optional
            Absolute perturbation per field; default ``1e-7 (1 + max|u_f|)``.
        """
        if r0 is None:
            r0 = fun(u)
        if step is None:
            step = 1e-7 * (1.0 + np.abs(u).reshape(self.nf, -1).max(axis=1))
        data, ri, ci = [], [], []
        for f, mask, ok, rows, cols in self.colours:
            if not mask.any():
                continue
            up = u.copy()
            up[f][mask] += step[f]
            dr = ((fun(up) - r0) / step[f]).ravel()
            keep = ok & (dr != 0.0)
            data.append(dr[keep])
            ri.append(rows[keep])
            ci.append(cols[keep])
        n, m = self.nf * self.ny * self.nz, self.mf * self.ny * self.nz
        return sp.csc_matrix((np.concatenate(data), (np.concatenate(ri), np.concatenate(ci))),
                             shape=(m, n))
