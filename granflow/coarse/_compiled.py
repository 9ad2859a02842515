"""The compiled deposit and field kernels of :mod:`granflow.coarse.kernels` (numba), imported on
first use so that a process whose inputs take the plain-numpy path
(:mod:`granflow.coarse.plain`) never imports numba.

The algorithm, the weights and the sums' layout are described in :mod:`granflow.coarse.kernels`;
the checked entry points are there.  Within a frame the kernels accumulate into a point-major
scratch buffer (all sums of a grid point side by side, so a particle's contributions stay in a
few cache lines) and store it sums-major at the end of the frame.  Kernels release the GIL, so
dask's threads run frame chunks in parallel.

Compiled kernels are cached on disk (``cache=True``), so that only the first process compiles
them: beside this file in ``__pycache__`` (a clone or an editable install), in numba's user-wide
cache directory when the package directory is not writable, or in ``NUMBA_CACHE_DIR`` if set.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from granflow.coarse.kernels import (
    ANTI_OUT,
    ANTI_SUM,
    PAIR_SUM,
    SIGMA_C_OUT,
    SIGMA_K_OUT,
    SIGMA_OUT,
    STRESS_SUM,
    T_OUT,
    V_OUT,
    V_SUM,
)


@numba.njit(cache=True, inline="always")
def _load(vals, columns, pairs, f, i):
    """Fill ``vals`` with particle i's columns in frame f, then its pair products (Eq. 8)."""
    nc = columns.shape[0]
    for c in range(nc):
        vals[c] = columns[c, f, i]
    for p in range(pairs.shape[0]):
        vals[nc + p] = vals[pairs[p, 0]] * vals[pairs[p, 1]]


@numba.njit(cache=True, inline="always")
def _accumulate(row, w, d, vals):
    """Add one particle's weighted contributions to one grid point's sums ``row``."""
    row[0] += w
    row[1] += w * d
    for c in range(vals.shape[0]):
        row[2 + c] += w * vals[c]


@numba.njit(cache=True, inline="always")
def _plane_span(zi, r, z0, dz, nz):
    """First and last grid index k with ``|z0 + k dz - zi| <= r`` (``k1 < k0``: none)."""
    return max(math.ceil((zi - r - z0) / dz), 0), min(math.floor((zi + r - z0) / dz), nz - 1)


@numba.njit(cache=True, nogil=True)
def _plane_frame(z, radius, columns, pairs, z0, dz, nz, f, vals, buf):
    """Deposit frame f's particles on the planes into the zeroed point-major ``buf`` (nz, nq)."""
    for i in range(z.shape[1]):
        r = radius[i]
        if r <= 0.0:
            continue
        zi = z[f, i]
        k0, k1 = _plane_span(zi, r, z0, dz, nz)
        if k1 < k0:
            continue
        _load(vals, columns, pairs, f, i)
        for k in range(k0, k1 + 1):
            s = zi - (z0 + k * dz)
            w = math.pi * (r * r - s * s)
            if w > 0.0:
                _accumulate(buf[k], w, 2.0 * r, vals)


@numba.njit(cache=True, nogil=True)
def _line_frame(y, z, radius, columns, pairs, y0, dy, ny, z0, dz, nz, period, f, vals, buf):
    """Deposit frame f's particles on the lines into the zeroed point-major ``buf``
    (ny * nz, nq; point ``j * nz + k``)."""
    y_last = y0 + (ny - 1) * dy
    for i in range(z.shape[1]):
        r = radius[i]
        if r <= 0.0:
            continue
        zi = z[f, i]
        k0, k1 = _plane_span(zi, r, z0, dz, nz)
        if k1 < k0:
            continue
        yi = y[f, i]
        if period > 0.0:
            m0 = math.ceil((y0 - r - yi) / period)
            m1 = math.floor((y_last + r - yi) / period)
        else:
            m0, m1 = 0, 0
        _load(vals, columns, pairs, f, i)
        for m in range(m0, m1 + 1):
            yc = yi + m * period
            j0, j1 = _plane_span(yc, r, y0, dy, ny)
            for j in range(j0, j1 + 1):
                sy = yc - (y0 + j * dy)
                for k in range(k0, k1 + 1):
                    sz = zi - (z0 + k * dz)
                    q = r * r - sy * sy - sz * sz
                    if q > 0.0:
                        _accumulate(buf[j * nz + k], 2.0 * math.sqrt(q), 2.0 * r, vals)


@numba.njit(cache=True, nogil=True)
def _deposit_frame(y, z, radius, columns, pairs, grid, f, vals, buf):
    """Deposit frame f into the zeroed point-major ``buf`` (n_points, nq) on ``grid`` =
    ``(lines, y0, dy, ny, z0, dz, nz, period)`` (planes when ``lines`` is false: ``y`` and the
    y grid unused)."""
    lines, y0, dy, ny, z0, dz, nz, period = grid
    if lines:
        _line_frame(y, z, radius, columns, pairs, y0, dy, ny, z0, dz, nz, period, f, vals, buf)
    else:
        _plane_frame(z, radius, columns, pairs, z0, dz, nz, f, vals, buf)


@numba.njit(cache=True, nogil=True)
def _deposit(y, z, radius, columns, pairs, grid, out):
    """Sums of every frame into ``out`` (nq, n_frames, n_points), sums-major."""
    nq, nf, npts = out.shape
    vals = np.empty(columns.shape[0] + pairs.shape[0])
    buf = np.empty((npts, nq))
    for f in range(nf):
        buf[:] = 0.0
        _deposit_frame(y, z, radius, columns, pairs, grid, f, vals, buf)
        for q in range(nq):
            for p in range(npts):
                out[q, f, p] = buf[p, q]


@numba.njit(cache=True, inline="always")
def _point_fields(row, pairs, layout, norm, rho_s, out):
    """The fields of one grid point (``out``, in :func:`finalize_fields`'s order) from its sums
    ``row``, at the offsets ``layout`` gives."""
    w = row[0]
    out[0] = w / norm
    inv = 1.0 / w if w > 0 else math.nan
    out[1] = row[1] * inv
    v = layout[V_OUT]
    if v >= 0:
        for a in range(3):
            out[v + a] = row[layout[V_SUM] + a] * inv
    t = layout[T_OUT]
    for q in range(pairs.shape[0]):
        out[t + q] = row[layout[PAIR_SUM] + q] * inv - out[v + pairs[q, 0]] * out[v + pairs[q, 1]]
    if layout[SIGMA_OUT] >= 0:
        kinetic = -rho_s * out[0]
        contact, kin, total = layout[SIGMA_C_OUT], layout[SIGMA_K_OUT], layout[SIGMA_OUT]
        for c in range(6):
            out[contact + c] = row[layout[STRESS_SUM] + c] / norm
            out[kin + c] = kinetic * out[t + c]
            out[total + c] = out[contact + c] + out[kin + c]
    if layout[ANTI_OUT] >= 0:
        for c in range(3):
            out[layout[ANTI_OUT] + c] = row[layout[ANTI_SUM] + c] / norm


@numba.njit(cache=True, nogil=True)
def _finalize(sums, pairs, layout, norm, rho_s, out):
    for p in range(sums.shape[1]):
        _point_fields(sums[:, p], pairs, layout, norm, rho_s, out[:, p])


@numba.njit(cache=True, nogil=True)
def _add_finite(values, total, count):
    for i in range(values.size):
        x = values[i]
        if math.isfinite(x):
            total[i] += x
            count[i] += 1.0


@numba.njit(cache=True, inline="always")
def _add_point_fields(buf, pairs, layout, norm, rho_s, vals, total, missing):
    """Fields of every point of the point-major sums ``buf`` (n_points, nq) added to ``total``
    where finite; ``missing`` counts the others (both (n_points, n_fields))."""
    nout = vals.shape[0]
    for p in range(buf.shape[0]):
        _point_fields(buf[p], pairs, layout, norm, rho_s, vals)
        finite = True
        for c in range(nout):
            finite &= math.isfinite(vals[c])
        if finite:   # every point some particle reaches: one vectorised addition
            for c in range(nout):
                total[p, c] += vals[c]
            continue
        for c in range(nout):
            x = vals[c]
            if math.isfinite(x):
                total[p, c] += x
            else:
                missing[p, c] += 1.0


@numba.njit(cache=True, inline="always")
def _store_sums(total, missing, nf, out):
    """``out[0] = total``, ``out[1] = nf - missing``, transposed to fields-major (2, nout, np)
    64 points at a time (a point-major tile stays in cache while each field's row is written)."""
    npts = total.shape[0]
    for p0 in range(0, npts, 64):
        p1 = min(p0 + 64, npts)
        for c in range(total.shape[1]):
            for p in range(p0, p1):
                out[0, c, p] = total[p, c]
                out[1, c, p] = nf - missing[p, c]


@numba.njit(cache=True, inline="always")
def _stage(columns, nc, lo, hi, staged):
    """Copy frames ``[lo, hi)`` of the tuple ``columns`` into ``staged`` (nc, hi - lo, n): the
    deposit then reads one array (indexing the tuple per particle doubles its cost)."""
    for c in range(nc):
        col = columns[c]
        for f in range(lo, hi):
            for i in range(col.shape[1]):
                staged[c, f - lo, i] = col[f, i]


@numba.njit(cache=True, nogil=True)
def _field_sums(y, z, radius, columns, nc, pairs, grid, layout, norm, rho_s, pieces, staged,
                out):
    """For each piece k of frames, the finite fields' sums and counts into ``out[k]`` (2, nout,
    n_points); ``staged`` holds the piece's columns while it is deposited."""
    npts, nout = out.shape[3], out.shape[2]
    vals, fields = np.empty(nc + pairs.shape[0]), np.empty(nout)
    buf = np.empty((npts, 2 + nc + pairs.shape[0]))
    total, missing = np.empty((npts, nout)), np.empty((npts, nout))
    for k in range(pieces.shape[0]):
        lo, hi = pieces[k, 0], pieces[k, 1]
        piece = staged[:, :hi - lo]
        _stage(columns, nc, lo, hi, piece)
        total[:] = 0.0
        missing[:] = 0.0
        for f in range(lo, hi):
            buf[:] = 0.0
            _deposit_frame(y[lo:hi], z[lo:hi], radius, piece, pairs, grid, f - lo, vals, buf)
            _add_point_fields(buf, pairs, layout, norm, rho_s, fields, total, missing)
        _store_sums(total, missing, hi - lo, out[k])
