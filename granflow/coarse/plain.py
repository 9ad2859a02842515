"""The fused kernel's sums (:func:`granflow.coarse.kernels.field_sums_planes`,
:func:`~granflow.coarse.kernels.field_sums_lines`) in plain numpy, for inputs too small to pay
numba's start-up (importing numba and loading its cached kernels costs a process about 0.5 s of
CPU, more than a small trajectory's whole coarse-graining).

The same floating-point operations in the same order as :mod:`granflow.coarse._compiled`, so
that the results are equal to the bit:

* the contributions of a frame's particles are listed in the kernels' loop order (particle,
  periodic image, y line, z plane) and added to each grid point's sums by ``np.bincount``, which
  adds in the order of its input, each sum starting from 0;
* the weights, the pair products and the fields of Eqs. 6-9 are the kernels' expressions term by
  term (no fused multiply-add in either);
* the fields are added over frames one frame after the other, where finite (adding 0.0 for a
  non-finite value leaves a sum that starts at +0.0 unchanged, as skipping it does).
"""

from __future__ import annotations

import numpy as np

from granflow.coarse.kernels import (
    ANTI_OUT,
    ANTI_SUM,
    N_OUT,
    PAIR_SUM,
    SIGMA_C_OUT,
    SIGMA_K_OUT,
    SIGMA_OUT,
    STRESS_SUM,
    T_OUT,
    V_OUT,
    V_SUM,
)

#: Most (frame, particle, grid point) candidates listed at once: bounds the scratch arrays (about
#: 20 of this length) whatever the number of frames.
SLAB = 2**18


def stencil(radius, grid) -> int:
    """Most grid points (over every periodic image) one particle can reach on ``grid`` (the
    kernels' grid tuple): the candidates per particle and frame."""
    lines, y0, dy, ny, z0, dz, nz, period = grid
    reach = 2.0 * float(np.max(radius, initial=0.0))
    count = min(int(reach // dz) + 1, nz)
    if lines:
        images = int(((ny - 1) * dy + reach) // period) + 1 if period > 0.0 else 1
        count *= images * min(int(reach // dy) + 1, ny)
    return count


def _span(x, r, x0, dx, n):
    """First and last index ``k`` with ``|x0 + k dx - x| <= r``, clipped to the grid."""
    return (np.maximum(np.ceil((x - r - x0) / dx), 0).astype(np.int64),
            np.minimum(np.floor((x + r - x0) / dx), n - 1).astype(np.int64))


def _offsets(first, last):
    """``first + o`` for ``o = 0 ... max(last - first)`` on a new last axis, and where it is
    inside ``[first, last]``."""
    k = first[..., None] + np.arange(max(int((last - first).max(initial=0)) + 1, 0))
    return k, k <= last[..., None]


def _contributions(y, z, radius, grid):
    """Every contribution of the frames ``z`` (frames, particles) in the kernels' order: its flat
    grid point (frame in ``z`` times the points, plus the point), frame, particle and weight."""
    lines, y0, dy, ny, z0, dz, nz, period = grid
    nf = z.shape[0]
    r = radius[None, :]
    k, inside = _offsets(*_span(z, r, z0, dz, nz))             # (f, i, K)
    inside &= (r > 0.0)[..., None]
    sz = z[..., None] - (z0 + k * dz)
    if not lines:
        w = np.pi * ((r * r)[..., None] - sz * sz)
        point = np.arange(nf)[:, None, None] * nz + k
    else:
        y_last = y0 + (ny - 1) * dy
        if period > 0.0:
            m, has_m = _offsets(np.ceil((y0 - r - y) / period).astype(np.int64),
                                np.floor((y_last + r - y) / period).astype(np.int64))
        else:
            m, has_m = np.zeros(z.shape + (1,), np.int64), np.ones(z.shape + (1,), bool)
        yc = y[..., None] + m * period                          # (f, i, M)
        j, has_j = _offsets(*_span(yc, r[..., None], y0, dy, ny))  # (f, i, M, J)
        sy = yc[..., None] - (y0 + j * dy)
        q = ((r * r)[..., None, None, None] - (sy * sy)[..., None]) - (sz * sz)[:, :, None, None]
        inside = (inside[:, :, None, None, :] & has_m[..., None, None]
                  & has_j[..., None])
        with np.errstate(invalid="ignore"):
            w = 2.0 * np.sqrt(q)
        w = np.where(q > 0.0, w, 0.0)
        point = (np.arange(nf)[:, None, None, None, None] * (ny * nz)
                 + j[..., None] * nz + k[:, :, None, None, :])
    keep = inside & (w > 0.0)
    frame, particle = np.nonzero(keep)[:2]
    return point[keep], frame, particle, w[keep]


def _sums(y, z, radius, columns, pairs, grid, n_points):
    """The sums of the kernels' layout for every frame of ``z``: (n_sums, frames, n_points)."""
    nf = z.shape[0]
    point, frame, particle, w = _contributions(y, z, radius, grid)
    flat = frame * z.shape[1] + particle
    vals = [c.reshape(-1)[flat].astype(np.float64) for c in columns]
    vals += [vals[a] * vals[b] for a, b in pairs]
    size = nf * n_points
    out = np.empty((2 + len(vals), nf, n_points))
    out[0] = np.bincount(point, weights=w, minlength=size).reshape(nf, n_points)
    out[1] = np.bincount(point, weights=w * (2.0 * radius[particle]),
                         minlength=size).reshape(nf, n_points)
    for c, v in enumerate(vals):
        out[2 + c] = np.bincount(point, weights=w * v, minlength=size).reshape(nf, n_points)
    return out


def fields(sums, pairs, layout, norm, rho_s):
    """The fields of every point (the kernels' ``_point_fields``) from the sums (n_sums, ...):
    an array (n_fields, ...)."""
    out = np.empty((layout[N_OUT],) + sums.shape[1:])
    w = sums[0]
    out[0] = w / norm
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(w > 0, 1.0 / w, np.nan)
    out[1] = sums[1] * inv
    v = layout[V_OUT]
    if v >= 0:
        for a in range(3):
            out[v + a] = sums[layout[V_SUM] + a] * inv
    t = layout[T_OUT]
    for q, (a, b) in enumerate(pairs):
        out[t + q] = sums[layout[PAIR_SUM] + q] * inv - out[v + a] * out[v + b]
    if layout[SIGMA_OUT] >= 0:
        kinetic = -rho_s * out[0]
        contact, kin, total = layout[SIGMA_C_OUT], layout[SIGMA_K_OUT], layout[SIGMA_OUT]
        for c in range(6):
            out[contact + c] = sums[layout[STRESS_SUM] + c] / norm
            out[kin + c] = kinetic * out[t + c]
            out[total + c] = out[contact + c] + out[kin + c]
    if layout[ANTI_OUT] >= 0:
        for c in range(3):
            out[layout[ANTI_OUT] + c] = sums[layout[ANTI_SUM] + c] / norm
    return out


def field_sums(y, z, radius, columns, pairs, grid, layout, norm, rho_s, pieces, out):
    """The kernels' ``_field_sums`` in numpy: for each piece k of frames the sums over its frames
    of the finite fields and their counts into ``out[k]`` (2, n_fields, n_points)."""
    npts = out.shape[3]
    step = max(1, SLAB // max(1, z.shape[1] * stencil(radius, grid)))
    for (lo, hi), piece in zip(pieces, out):
        total, count = piece[0], piece[1]
        total[:] = 0.0
        count[:] = 0.0
        for a in range(lo, hi, step):
            b = min(a + step, hi)
            f = fields(_sums(y[a:b], z[a:b], radius, [c[a:b] for c in columns], pairs, grid,
                             npts), pairs, layout, norm, rho_s)
            finite = np.isfinite(f)
            for g in range(b - a):
                total += np.where(finite[:, g], f[:, g], 0.0)
                count += finite[:, g]
