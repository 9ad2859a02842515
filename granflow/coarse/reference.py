"""Plain-numpy reference for the deposit kernels: explicit (particle, grid point, weight) triples
and one ``np.bincount`` per accumulated quantity.

Independent of :mod:`granflow.coarse.kernels` (vectorised numpy over a stencil of index offsets,
not per-particle index ranges), it is the check the tests compare the fused kernels against and
the baseline the benchmark measures them against.  Single frame; same sums layout as the kernels.
"""

from __future__ import annotations

import numpy as np


def _images(period, span, r_max):
    if period <= 0:
        return [0.0]
    n = int(np.ceil((span + 2 * r_max) / period)) + 1
    return [m * period for m in range(-n, n + 1)]


def plane_triples(z, radius, z0, dz, nz):
    """``(particle, plane index, weight)`` with ``w = pi (r^2 - (z_i - z_k)^2)`` > 0 (Eq. 6)."""
    reach = int(np.ceil(radius.max() / dz)) + 1
    centre = np.rint((z - z0) / dz).astype(np.int64)
    p_all, k_all, w_all = [], [], []
    for o in range(-reach, reach + 1):
        k = centre + o
        w = np.pi * (radius**2 - (z - (z0 + k * dz)) ** 2)
        ok = (w > 0) & (k >= 0) & (k < nz) & (radius > 0)
        p_all.append(np.nonzero(ok)[0])
        k_all.append(k[ok])
        w_all.append(w[ok])
    return np.concatenate(p_all), np.concatenate(k_all), np.concatenate(w_all)


def line_triples(y, z, radius, y0, dy, ny, z0, dz, nz, period_y=0.0):
    """``(particle, flat index j*nz + k, weight)``, chord ``2 sqrt(r^2 - sy^2 - sz^2)`` > 0, over
    every periodic image in y when ``period_y > 0``."""
    r_max = radius.max()
    ry, rz = int(np.ceil(r_max / dy)) + 1, int(np.ceil(r_max / dz)) + 1
    cz = np.rint((z - z0) / dz).astype(np.int64)
    p_all, i_all, w_all = [], [], []
    for shift in _images(period_y, (ny - 1) * dy, r_max):
        ys = y + shift
        cy = np.rint((ys - y0) / dy).astype(np.int64)
        for oy in range(-ry, ry + 1):
            j = cy + oy
            sy2 = (ys - (y0 + j * dy)) ** 2
            for oz in range(-rz, rz + 1):
                k = cz + oz
                q = radius**2 - sy2 - (z - (z0 + k * dz)) ** 2
                ok = (q > 0) & (j >= 0) & (j < ny) & (k >= 0) & (k < nz) & (radius > 0)
                p_all.append(np.nonzero(ok)[0])
                i_all.append((j * nz + k)[ok])
                w_all.append(2.0 * np.sqrt(q[ok]))
    return np.concatenate(p_all), np.concatenate(i_all), np.concatenate(w_all)


def bincount_sums(p, idx, w, n_points, radius, columns, pairs):
    """The kernels' sums layout for one frame, one ``np.bincount`` per quantity.

    Parameters
    ----------
    p, idx, w : ndarray
        Triples from :func:`plane_triples` or :func:`line_triples`.
    n_points : int
        Number of grid points (flat).
    radius : ndarray, shape (n_particles,)
    columns : ndarray, shape (n_columns, n_particles)
    pairs : ndarray of int, shape (n_pairs, 2)

    Returns
    -------
    ndarray, shape (n_points, 2 + n_columns + n_pairs)
    """
    qty = [np.ones_like(w), 2.0 * radius[p]]
    qty += [c[p] for c in columns]
    qty += [columns[a][p] * columns[b][p] for a, b in pairs]
    return np.stack([np.bincount(idx, weights=w * q, minlength=n_points) for q in qty], axis=-1)
