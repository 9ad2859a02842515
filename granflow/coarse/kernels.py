"""Fused deposit kernels on plain arrays (Eqs. 6-9, Section 2.2.1).

One pass over the particles of every frame accumulates, at every grid point a particle touches,
all the weighted sums the requested fields need::

    sums[0]              = sum_i w_ki                       (Eq. 6 numerator)
    sums[1]              = sum_i w_ki d_i                    (local mean diameter)
    sums[2 + c]          = sum_i w_ki col_c,i                (Eqs. 7, 9: v_i, sigma_i)
    sums[2 + nc + p]     = sum_i w_ki col_a,i col_b,i        (Eq. 8 second moments, pair p = (a, b))

each of shape (n_frames, *grid shape).  Within a frame the kernel accumulates into a point-major
scratch buffer (all sums of a grid point side by side, so a particle's contributions stay in a
few cache lines) and stores it sums-major at the end of the frame.

The instantaneous fields of a grid point follow from its sums alone (:func:`finalize_fields`);
:func:`field_sums_lines` and :func:`field_sums_planes` fuse the deposit, the fields and their sum
over frames (the time average's numerators and counts) in one compiled pass, so that neither the
sums nor the fields of a frame ever leave the point-major scratch buffers.

Weights (PHYSICS.md section 3):

* planes ``z = z_k``: ``w_ki = pi (r_i^2 - (z_i - z_k)^2)_+``, the cross-section of sphere i;
* x-parallel lines through ``(y_j, z_k)``: ``w_ki = 2 sqrt(r_i^2 - dy^2 - (z_i - z_k)^2)_+``, the
  chord of sphere i, with ``dy`` the minimum-image distance ``y_i - y_j`` when the box is periodic
  in y (every periodic image of the particle that reaches the grid is visited; for ``r_i < L_y/2``
  at most one image touches a grid point).

Particles with ``r_i <= 0`` are skipped: that is how a caller leaves out particle kinds.
Heights are not periodic (every scene has walls or a free surface in z).  Kernels release the GIL,
so dask's threads run frame chunks in parallel.

Compiled kernels are cached on disk (``cache=True``), so that only the first process compiles
them: beside this file in ``__pycache__`` (a clone or an editable install), in numba's user-wide
cache directory when the package directory is not writable, or in ``NUMBA_CACHE_DIR`` if set.
"""

from __future__ import annotations

import math

import numba
import numpy as np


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


def _plane_grid(z0, dz, nz) -> tuple:
    """The kernels' grid tuple of the planes ``z0 + k dz``."""
    return (False, 0.0, 1.0, 1, float(z0), float(dz), int(nz), 0.0)


def _line_grid(y0, dy, ny, z0, dz, nz, period) -> tuple:
    """The kernels' grid tuple of the lines through ``(y0 + j dy, z0 + k dz)``."""
    return (True, float(y0), float(dy), int(ny), float(z0), float(dz), int(nz), float(period))


def n_sums(n_columns: int, n_pairs: int) -> int:
    """Length of the last axis of the sums: weight, diameter, columns, pair products."""
    return 2 + n_columns + n_pairs


def _floats(a) -> np.ndarray:
    """A C-contiguous float array: float32 (as the trajectory stores it) or float64 stay as they
    are (the kernels promote every value to float64 when they load it), anything else becomes
    float64."""
    a = np.asarray(a)
    return np.ascontiguousarray(a, dtype=a.dtype if a.dtype in (np.float32, np.float64)
                                else np.float64)


def _inputs(positions, radius, columns, pairs, in_place: bool = False):
    """Checked kernel inputs: positions as :func:`_floats`, radius, the columns, their number and
    the pairs.

    The columns become an array (n_columns, n_frames, n_particles) as :func:`_floats`, or with
    ``in_place`` a tuple of C-contiguous (n_frames, n_particles) arrays of one float type that
    the fused kernels read where they are (from an array of that shape or a sequence of such
    arrays); without columns, the tuple holds one unused array (a compiled kernel needs a typed
    tuple).
    """
    positions = [_floats(p) for p in positions]
    nf, n = positions[0].shape
    if any(p.shape != (nf, n) for p in positions):
        raise ValueError(f"positions have shapes {[p.shape for p in positions]}, expected one")
    radius = np.ascontiguousarray(radius, dtype=np.float64)
    if radius.shape != (n,):
        raise ValueError(f"radius has shape {radius.shape}, expected ({n},)")
    if in_place:
        columns = [_floats(c) for c in columns]
        if any(c.shape != (nf, n) for c in columns):
            raise ValueError(f"columns have shapes {[c.shape for c in columns]}, expected "
                             f"{(nf, n)} each")
        nc = len(columns)
        dtype = np.result_type(*columns) if columns else np.float64
        columns = tuple(np.ascontiguousarray(c, dtype=dtype) for c in columns) or \
            (np.zeros((1, 1)),)
    else:
        columns = _floats(columns).reshape(-1, nf, n)
        nc = columns.shape[0]
    pairs = np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2)
    if pairs.size and (pairs.min() < 0 or pairs.max() >= nc):
        raise ValueError("pairs index a column that does not exist")
    return positions, radius, columns, nc, pairs


def deposit_planes(z, radius, columns, pairs, z0: float, dz: float, nz: int) -> np.ndarray:
    """Weighted sums on planes ``z_k = z0 + k dz`` (cross-section weights, Eq. 6).

    Parameters
    ----------
    z : ndarray, shape (n_frames, n_particles)
        Particle heights.
    radius : ndarray, shape (n_particles,)
        Radii; particles with ``r <= 0`` are skipped.
    columns : ndarray, shape (n_columns, n_frames, n_particles)
        Per-particle quantities to average (velocity and stress components).
    pairs : ndarray of int, shape (n_pairs, 2)
        Column pairs whose weighted products are accumulated too (for Eq. 8).
    z0, dz, nz : float, float, int
        The uniform plane grid.

    Returns
    -------
    ndarray, shape (2 + n_columns + n_pairs, n_frames, nz)
        Sums in the order given in the module docstring (unnormalised).
    """
    (z,), radius, columns, nc, pairs = _inputs([z], radius, columns, pairs)
    out = np.empty((n_sums(nc, len(pairs)), z.shape[0], nz))
    _deposit(z, z, radius, columns, pairs, _plane_grid(z0, dz, nz), out)
    return out


def deposit_lines(y, z, radius, columns, pairs, y0: float, dy: float, ny: int, z0: float,
                  dz: float, nz: int, period_y: float = 0.0) -> np.ndarray:
    """Weighted sums on x-parallel lines through ``(y0 + j dy, z0 + k dz)`` (chord weights).

    Parameters are those of :func:`deposit_planes`, plus the particles' ``y`` (same shape as
    ``z``), the y grid, and ``period_y`` (the box length ``L_y`` when y is periodic, else 0).

    Returns
    -------
    ndarray, shape (2 + n_columns + n_pairs, n_frames, ny, nz)
    """
    (y, z), radius, columns, nc, pairs = _inputs([y, z], radius, columns, pairs)
    out = np.empty((n_sums(nc, len(pairs)), z.shape[0], ny, nz))
    _deposit(y, z, radius, columns, pairs, _line_grid(y0, dy, ny, z0, dz, nz, period_y),
             out.reshape(out.shape[:2] + (-1,)))
    return out


#: Slots of a field layout (:attr:`granflow.coarse.fields.FieldPlan.layout`): where the velocity,
#: stress and antisymmetric columns and the pair products start in a point's sums, where each
#: field group starts in its fields (-1 for a group not computed), and the number of fields.
(V_SUM, STRESS_SUM, ANTI_SUM, PAIR_SUM,
 V_OUT, T_OUT, SIGMA_C_OUT, SIGMA_K_OUT, SIGMA_OUT, ANTI_OUT, N_OUT) = range(11)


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


def _layout(layout) -> tuple[int, ...]:
    """``layout`` as the kernels' tuple of ints, checked for its length."""
    layout = tuple(int(k) for k in layout)
    if len(layout) != N_OUT + 1:
        raise ValueError(f"layout must have {N_OUT + 1} entries, got {len(layout)}")
    return layout


def finalize_fields(sums, pairs, layout, norm, rho_s, out) -> np.ndarray:
    """Instantaneous fields (Eqs. 6-9) of every grid point from the kernel's weighted sums, in
    one compiled pass (no GIL held).

    In the order of :attr:`granflow.coarse.fields.FieldPlan.outputs`: ``phi = S_w / A``,
    ``d_bar = S_wd / S_w``, ``v_a = S_wa / S_w``, ``T_ab = S_wab / S_w - v_a v_b``, contact stress
    ``S_sigma / A``, kinetic stress ``-rho_s phi T_ab``, their sum, and the antisymmetric part
    ``S_a / A``; where ``S_w = 0`` the weighted means are NaN.

    Parameters
    ----------
    sums : ndarray, shape (n_sums, ...)
        One frame's sums (:func:`deposit_lines`, :func:`deposit_planes`).
    pairs : ndarray of int, shape (n_pairs, 2)
        Velocity column pairs of the second moments (none without ``T``).
    layout : sequence of int
        Where each group starts in the sums and in the fields, by the slots ``V_SUM ... N_OUT``
        (:attr:`granflow.coarse.fields.FieldPlan.layout`).
    norm, rho_s : float
        ``A`` of Eq. 6 and the solid density.
    out : ndarray, shape (n_fields, ...)
        C-contiguous float64 array the fields are written into, and returned.
    """
    sums = np.ascontiguousarray(sums, dtype=np.float64)
    npts = sums[0].size
    layout = _layout(layout)
    nout = layout[N_OUT]
    if not (out.dtype == np.float64 and out.flags.c_contiguous and out.size == nout * npts):
        raise ValueError(f"finalize_fields: out must be a C-contiguous float64 array of {nout} x "
                         f"{npts} values")
    _finalize(sums.reshape(-1, npts), np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2),
              layout, float(norm), float(rho_s), out.reshape(nout, npts))
    return out


@numba.njit(cache=True, nogil=True)
def _add_finite(values, total, count):
    for i in range(values.size):
        x = values[i]
        if math.isfinite(x):
            total[i] += x
            count[i] += 1.0


def accumulate_finite(values: np.ndarray, total: np.ndarray, count: np.ndarray) -> None:
    """``total += values`` and ``count += 1`` where ``values`` is finite, in place (one pass).

    All three arrays have the same size; ``total`` and ``count`` must be C-contiguous float64
    arrays (a copy would take the updates).

    Raises
    ------
    ValueError
        If ``total`` or ``count`` is not a C-contiguous float64 array.
    """
    for name, a in (("total", total), ("count", count)):
        if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous):
            raise ValueError(f"accumulate_finite: {name} must be a C-contiguous float64 array")
    _add_finite(np.ascontiguousarray(values, dtype=np.float64).reshape(-1), total.reshape(-1),
                count.reshape(-1))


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


def _fused(y, z, radius, columns, nc, pairs, grid, grid_shape, layout, norm, rho_s,
           pieces) -> np.ndarray:
    """Run :func:`_field_sums` on checked inputs: the frame ranges (all frames as one piece by
    default), the buffer a piece's columns are staged in, the output (n_pieces, 2, n_fields,
    *grid_shape)."""
    nf, n = z.shape
    pieces = np.array([(0, nf)] if pieces is None else pieces, dtype=np.int64).reshape(-1, 2)
    if np.any(pieces[:, 0] < 0) or np.any(pieces[:, 1] > nf) or \
            np.any(pieces[:, 1] < pieces[:, 0]):
        raise ValueError(f"pieces {pieces.tolist()} are not frame ranges inside the {nf} frames")
    longest = int((pieces[:, 1] - pieces[:, 0]).max(initial=0))
    staged = np.empty((nc, longest, n), dtype=columns[0].dtype)
    layout = _layout(layout)
    out = np.empty((len(pieces), 2, layout[N_OUT]) + grid_shape)
    _field_sums(y, z, radius, columns, nc, pairs, grid, layout, float(norm), float(rho_s), pieces,
                staged, out.reshape(out.shape[:3] + (-1,)))
    return out


def field_sums_planes(z, radius, columns, pairs, z0: float, dz: float, nz: int, layout,
                      norm: float, rho_s: float, pieces=None) -> np.ndarray:
    """Sums over frames of the finite instantaneous fields on planes, and their counts.

    Equal to depositing every frame (:func:`deposit_planes`), computing its fields
    (:func:`finalize_fields`) and adding them where finite (:func:`accumulate_finite`), in one
    compiled pass whose sums and fields stay in point-major scratch buffers (allocated once per
    call, however many pieces).

    Parameters
    ----------
    z, radius, columns, pairs, z0, dz, nz
        As :func:`deposit_planes`.
    layout, norm, rho_s
        The request's layout and the normalisation, as :func:`finalize_fields`.
    pieces : sequence of (int, int), optional
        Frame ranges ``[lo, hi)`` summed separately (default all frames as one).

    Returns
    -------
    ndarray, shape (n_pieces, 2, n_fields, nz)
        For each piece the sums over its frames of each field where finite, and the number of
        those frames.
    """
    (z,), radius, columns, nc, pairs = _inputs([z], radius, columns, pairs, in_place=True)
    return _fused(z, z, radius, columns, nc, pairs, _plane_grid(z0, dz, nz), (nz,), layout, norm,
                  rho_s, pieces)


def field_sums_lines(y, z, radius, columns, pairs, y0: float, dy: float, ny: int, z0: float,
                     dz: float, nz: int, period_y: float, layout, norm: float, rho_s: float,
                     pieces=None) -> np.ndarray:
    """:func:`field_sums_planes` on x-parallel lines (parameters of :func:`deposit_lines`).

    Returns
    -------
    ndarray, shape (n_pieces, 2, n_fields, ny, nz)
    """
    (y, z), radius, columns, nc, pairs = _inputs([y, z], radius, columns, pairs, in_place=True)
    return _fused(y, z, radius, columns, nc, pairs, _line_grid(y0, dy, ny, z0, dz, nz, period_y),
                  (ny, nz), layout, norm, rho_s, pieces)
