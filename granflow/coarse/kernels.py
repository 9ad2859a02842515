"""Fused deposit kernels on plain arrays (Eqs. 6-9, Section 2.2.1).

One pass over the particles of every frame accumulates, at every grid point a particle touches,
all the weighted sums the requested fields need::

    sums[0]              = sum_i w_ki                       (Eq. 6 numerator)
    sums[1]              = sum_i w_ki d_i                    (local mean diameter)
    sums[2 + c]          = sum_i w_ki col_c,i                (Eqs. 7, 9: v_i, sigma_i)
    sums[2 + nc + p]     = sum_i w_ki col_a,i col_b,i        (Eq. 8 second moments, pair p = (a, b))

each of shape (n_frames, *grid shape).

The instantaneous fields of a grid point follow from its sums alone (:func:`finalize_fields`);
:func:`field_sums_lines` and :func:`field_sums_planes` fuse the deposit, the fields and their sum
over frames (the time average's numerators and counts) in one compiled pass, so that neither the
sums nor the fields of a frame ever leave the kernel's scratch buffers.

Weights (PHYSICS.md section 3):

* planes ``z = z_k``: ``w_ki = pi (r_i^2 - (z_i - z_k)^2)_+``, the cross-section of sphere i;
* x-parallel lines through ``(y_j, z_k)``: ``w_ki = 2 sqrt(r_i^2 - dy^2 - (z_i - z_k)^2)_+``, the
  chord of sphere i, with ``dy`` the minimum-image distance ``y_i - y_j`` when the box is periodic
  in y (every periodic image of the particle that reaches the grid is visited; for ``r_i < L_y/2``
  at most one image touches a grid point).

Particles with ``r_i <= 0`` are skipped: that is how a caller leaves out particle kinds.
Heights are not periodic (every scene has walls or a free surface in z).

This module checks the inputs; the compiled kernels (numba) are :mod:`granflow.coarse._compiled`,
imported on first use.  The fused sums of a small input (at most :data:`PLAIN_CANDIDATES`
particle-plane or particle-line pairs to test) are computed in plain numpy instead
(:mod:`granflow.coarse.plain`), equal to the bit, unless this process has paid numba's start-up
already (:func:`granflow._lazy.numba_started`): a process that coarse-grains only small
trajectories never pays it.
"""

from __future__ import annotations

import numpy as np

from granflow import _lazy

#: Largest fused input, in (frame, particle, grid point) candidates, computed in plain numpy:
#: there numpy's extra time is below the CPU time that importing numba and loading its cached
#: kernels costs a process (about 0.5 s).
PLAIN_CANDIDATES = 2**21


def _jit():
    """The compiled kernels' module (imports numba on first use)."""
    from granflow.coarse import _compiled

    return _compiled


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
    _jit()._deposit(z, z, radius, columns, pairs, _plane_grid(z0, dz, nz), out)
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
    _jit()._deposit(y, z, radius, columns, pairs, _line_grid(y0, dy, ny, z0, dz, nz, period_y),
                    out.reshape(out.shape[:2] + (-1,)))
    return out


#: Slots of a field layout (:attr:`granflow.coarse.fields.FieldPlan.layout`): where the velocity,
#: stress and antisymmetric columns and the pair products start in a point's sums, where each
#: field group starts in its fields (-1 for a group not computed), and the number of fields.
(V_SUM, STRESS_SUM, ANTI_SUM, PAIR_SUM,
 V_OUT, T_OUT, SIGMA_C_OUT, SIGMA_K_OUT, SIGMA_OUT, ANTI_OUT, N_OUT) = range(11)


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
    _jit()._finalize(sums.reshape(-1, npts),
                     np.ascontiguousarray(pairs, dtype=np.int64).reshape(-1, 2), layout,
                     float(norm), float(rho_s), out.reshape(nout, npts))
    return out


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
    _jit()._add_finite(np.ascontiguousarray(values, dtype=np.float64).reshape(-1),
                       total.reshape(-1), count.reshape(-1))


def takes_plain(n_frames: int, radius, grid) -> bool:
    """Whether fused sums over ``n_frames`` frames of the particles ``radius`` on ``grid`` (the
    kernels' grid tuple) are small enough for plain numpy: at most :data:`PLAIN_CANDIDATES`
    (frame, particle, grid point) candidates, and numba not started in this process
    (:func:`granflow._lazy.numba_started`: its start-up paid, numba is the faster)."""
    from granflow.coarse import plain

    radius = np.asarray(radius)
    return (n_frames * radius.size * plain.stencil(radius, grid) <= PLAIN_CANDIDATES
            and not _lazy.numba_started())


def grid_tuple(grid, period_y: float = 0.0) -> tuple:
    """The kernels' grid tuple of a :class:`~granflow.coarse.grids.PlaneGrid` or
    :class:`~granflow.coarse.grids.LineGrid` (``period_y``: the box length ``L_y`` when y is
    periodic, else 0)."""
    if hasattr(grid, "ny"):
        return _line_grid(grid.y0, grid.dy, grid.ny, grid.z0, grid.dz, grid.nz, period_y)
    return _plane_grid(grid.z0, grid.dz, grid.nz)


def _fused(y, z, radius, columns, nc, pairs, grid, grid_shape, layout, norm, rho_s,
           pieces, numpy_path) -> np.ndarray:
    """The fused sums on checked inputs: the frame ranges (all frames as one piece by default),
    the output (n_pieces, 2, n_fields, *grid_shape), computed by the compiled kernel (with a
    buffer its pieces' columns are staged in) or in plain numpy (``numpy_path``; ``None``:
    :func:`takes_plain` of the pieces' frames)."""
    from granflow.coarse import plain

    nf, n = z.shape
    pieces = np.array([(0, nf)] if pieces is None else pieces, dtype=np.int64).reshape(-1, 2)
    if np.any(pieces[:, 0] < 0) or np.any(pieces[:, 1] > nf) or \
            np.any(pieces[:, 1] < pieces[:, 0]):
        raise ValueError(f"pieces {pieces.tolist()} are not frame ranges inside the {nf} frames")
    layout = _layout(layout)
    out = np.empty((len(pieces), 2, layout[N_OUT]) + grid_shape)
    flat = out.reshape(out.shape[:3] + (-1,))
    if numpy_path is None:
        numpy_path = takes_plain(int((pieces[:, 1] - pieces[:, 0]).sum()), radius, grid)
    if numpy_path:
        plain.field_sums(y, z, radius, columns[:nc], pairs, grid, layout, float(norm),
                         float(rho_s), pieces, flat)
        return out
    longest = int((pieces[:, 1] - pieces[:, 0]).max(initial=0))
    staged = np.empty((nc, longest, n), dtype=columns[0].dtype)
    _jit()._field_sums(y, z, radius, columns, nc, pairs, grid, layout, float(norm),
                       float(rho_s), pieces, staged, flat)
    return out


def field_sums_planes(z, radius, columns, pairs, z0: float, dz: float, nz: int, layout,
                      norm: float, rho_s: float, pieces=None,
                      numpy_path: bool | None = None) -> np.ndarray:
    """Sums over frames of the finite instantaneous fields on planes, and their counts.

    Equal to depositing every frame (:func:`deposit_planes`), computing its fields
    (:func:`finalize_fields`) and adding them where finite (:func:`accumulate_finite`), in one
    compiled pass whose sums and fields stay in point-major scratch buffers (allocated once per
    call, however many pieces); in plain numpy, to the same bits, for a small input (module
    docstring).

    Parameters
    ----------
    z, radius, columns, pairs, z0, dz, nz
        As :func:`deposit_planes`.
    layout, norm, rho_s
        The request's layout and the normalisation, as :func:`finalize_fields`.
    pieces : sequence of (int, int), optional
        Frame ranges ``[lo, hi)`` summed separately (default all frames as one).
    numpy_path : bool, optional
        Compute in plain numpy (true) or with the compiled kernel (false), to the same bits;
        default: :func:`takes_plain` of the pieces' frames.  A caller that splits a large
        computation into small calls decides once for all of them.

    Returns
    -------
    ndarray, shape (n_pieces, 2, n_fields, nz)
        For each piece the sums over its frames of each field where finite, and the number of
        those frames.
    """
    (z,), radius, columns, nc, pairs = _inputs([z], radius, columns, pairs, in_place=True)
    return _fused(z, z, radius, columns, nc, pairs, _plane_grid(z0, dz, nz), (nz,), layout, norm,
                  rho_s, pieces, numpy_path)


def field_sums_lines(y, z, radius, columns, pairs, y0: float, dy: float, ny: int, z0: float,
                     dz: float, nz: int, period_y: float, layout, norm: float, rho_s: float,
                     pieces=None, numpy_path: bool | None = None) -> np.ndarray:
    """:func:`field_sums_planes` on x-parallel lines (parameters of :func:`deposit_lines`).

    Returns
    -------
    ndarray, shape (n_pieces, 2, n_fields, ny, nz)
    """
    (y, z), radius, columns, nc, pairs = _inputs([y, z], radius, columns, pairs, in_place=True)
    return _fused(y, z, radius, columns, nc, pairs, _line_grid(y0, dy, ny, z0, dz, nz, period_y),
                  (ny, nz), layout, norm, rho_s, pieces, numpy_path)
