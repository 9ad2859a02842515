"""Every dask graph of the coarse-graining, in three declared stages.

* chunk: one task per frame chunk.  For a time average, :func:`chunk_sums` runs the fused kernel
  (:func:`granflow.coarse.kernels.field_sums_lines`), which returns the sums over frames of the
  finite fields and their counts without keeping any per-frame field; for per-frame output,
  :func:`chunk_fields` deposits the chunk's frames and computes each frame's fields;
* combine: :func:`chained_sum` adds delayed arrays one after the other, so that memory holds one
  running total and the items not yet added; :func:`group_sums` makes the per-block sums of the
  per-chunk ones, and :func:`block_sums` does both for any per-frame array (chunk
  :func:`nansum_count`);
* finalize: :func:`finalize` computes the block sums, their total and the wall means in one
  :func:`dask.compute` and divides them into the time mean and the block means of each field.

:func:`per_frame_fields` and :func:`trajectory_block_sums` build the graphs of a trajectory.  The
results depend on neither the chunking nor the scheduler: every task is the same computation on
the same frames, and the sums are added in a fixed order.  The chunk and combine stages also run
eagerly (``eager``, :func:`trajectory_block_sums` with ``frame_chunks``): each task is then
called at once, in graph order, on the arrays a dask computation would hand it, with the same
result to the bit and without dask's arrays or scheduler.
"""

from __future__ import annotations

from functools import partial
from itertools import pairwise

import dask
import dask.array as da
import numpy as np
import xarray as xr

from granflow.coarse.averaging import wall_surface
from granflow.coarse.grids import LineGrid
from granflow.coarse.kernels import (
    accumulate_finite,
    deposit_lines,
    deposit_planes,
    field_sums_lines,
    field_sums_planes,
    grid_tuple,
    takes_plain,
)
from granflow.coarse.request import CoarseRequest, Particles, Window
from granflow.coarse.scheduler import resolve

#: Upper bound on the per-frame fields (or kernel sums) of one dask chunk (below glibc's largest
#: mmap threshold, so that malloc reuses the buffers).
OUTPUT_CHUNK_BYTES = 2**24


def _check_finite(frames, arrays, names, ids, first: int, last: int) -> None:
    """Refuse a non-finite value in frames ``[first, last)`` of the chunk, naming the variable,
    the frame and the particle."""
    for name, a in zip(names, arrays):
        bad = ~np.isfinite(a[first:last])
        if bad.any():
            f, i = np.unravel_index(np.argmax(bad), bad.shape)
            raise ValueError(f"trajectory: {name} is not finite at frame {frames[first + f]}, "
                             f"particle {ids[i]}")


def chunk_fields(frames, *arrays, request: CoarseRequest, particles: Particles) -> np.ndarray:
    """The instantaneous fields of one chunk of frames, shape (n_frames, n_fields, *grid.shape).

    ``arrays``: (n_frames, n_particles) in :attr:`CoarseRequest.inputs` order, as stored
    (float32 from a file: the kernels promote to float64 as they load).
    """
    _check_finite(frames, arrays, request.inputs, particles.ids, 0, len(frames))
    grid, plan = request.grid, request.plan
    positions, columns = arrays[:len(grid.dims)], arrays[len(grid.dims):]
    if isinstance(grid, LineGrid):
        sums = deposit_lines(*positions, particles.radius, columns, plan.pairs, grid.y0, grid.dy,
                             grid.ny, grid.z0, grid.dz, grid.nz, request.period_y)
    else:
        sums = deposit_planes(*positions, particles.radius, columns, plan.pairs, grid.z0,
                              grid.dz, grid.nz)
    out = np.empty((len(frames), len(plan.outputs)) + grid.shape)
    for f in range(len(frames)):
        plan.finalize(sums[:, f], request.normalisation, request.rho_s, out=out[f])
    return out


def chunk_sums(frames, *arrays, request: CoarseRequest, particles: Particles, pieces,
               numpy_path: bool | None = None) -> tuple[np.ndarray, ...]:
    """The sums over each piece of one chunk of frames of the finite fields and their counts.

    Parameters
    ----------
    frames, arrays
        As :func:`chunk_fields`; the kernels read the columns where they are.
    pieces : sequence of (int, int)
        Consecutive frame ranges ``[lo, hi)`` inside the chunk (the chunk's parts in each
        averaging block); only their frames are read.
    numpy_path : bool, optional
        The kernels' plain-numpy path or the compiled one
        (:func:`granflow.coarse.kernels.field_sums_planes`), decided for the whole trajectory.

    Returns
    -------
    tuple of ndarray
        For each piece an array (2, n_fields, *grid.shape), then the sums over the pieces'
        frames of each wall surface (:func:`granflow.coarse.averaging.wall_surface`).
    """
    first, last = pieces[0][0], pieces[-1][1]
    _check_finite(frames, arrays, request.inputs, particles.ids, first, last)
    grid, plan = request.grid, request.plan
    positions, columns = arrays[:len(grid.dims)], arrays[len(grid.dims):]
    kernel_args = {"layout": plan.layout, "norm": request.normalisation,
                   "rho_s": request.rho_s, "pieces": pieces, "numpy_path": numpy_path}
    if isinstance(grid, LineGrid):
        out = field_sums_lines(*positions, particles.radius, columns, plan.pairs, grid.y0, grid.dy,
                               grid.ny, grid.z0, grid.dz, grid.nz, request.period_y,
                               **kernel_args)
    else:
        out = field_sums_planes(*positions, particles.radius, columns, plan.pairs, grid.z0,
                                grid.dz, grid.nz, **kernel_args)
    z = positions[-1][first:last]
    walls = np.array([wall_surface(side, z[:, sel].astype(np.float64), r).sum()
                      for side, (sel, r) in particles.walls.items()])
    return tuple(out) + (walls,)


def _split_chunks(stored, step: int) -> tuple[int, ...]:
    """Frame chunks: the stored ones, split every ``step`` frames, never merged."""
    return tuple(int(c) for size in stored for c in [step] * (size // step) + [size % step] if c)


def _chunked(traj: xr.Dataset, request: CoarseRequest, reduce: bool) -> xr.Dataset:
    """The trajectory chunked for the chunk tasks (one chunk along particles).

    With ``step`` the most frames whose per-frame fields fit in :data:`OUTPUT_CHUNK_BYTES`, the
    frame chunks are: for per-frame output, the stored ones split every ``step`` frames (a stored
    chunk is still read once); for a reduction (``reduce``, whose tasks keep no per-frame fields),
    the stored ones as they are.  An in-memory trajectory stays as it is for per-frame output and
    is split every ``step`` frames for a reduction, so that dask's threads share it.
    """
    plan, grid = request.plan, request.grid
    step = max(1, OUTPUT_CHUNK_BYTES // (8 * len(plan.outputs) * int(np.prod(grid.shape))))
    stored = next((traj[n].chunks[0] for n in request.inputs if traj[n].chunks), None)
    if stored is not None:
        chunks = stored if reduce else _split_chunks(stored, step)
    else:
        chunks = _split_chunks((traj.sizes["frame"],), step) if reduce else None
    return traj if chunks is None else traj.chunk({"frame": chunks, "particle": -1})


def per_frame_fields(traj: xr.Dataset, request: CoarseRequest,
                     particles: Particles) -> xr.DataArray:
    """The instantaneous fields of every frame, dims (frame, field, *grid dims), lazy for a
    dask-backed trajectory (one :func:`chunk_fields` task per chunk), without coordinates."""
    traj = _chunked(traj, request, reduce=False)
    grid = request.grid
    return xr.apply_ufunc(
        chunk_fields, traj.frame, *(traj[n] for n in request.inputs),
        input_core_dims=[[]] + [["particle"]] * len(request.inputs),
        output_core_dims=[["field"] + list(grid.dims)],
        dask="parallelized", output_dtypes=[np.float64],
        dask_gufunc_kwargs={"output_sizes": {**dict(zip(grid.dims, grid.shape)),
                                             "field": len(request.plan.outputs)}},
        kwargs={"request": request, "particles": particles},
    )


def trajectory_block_sums(traj: xr.Dataset, request: CoarseRequest, particles: Particles,
                          window: Window, frame_chunks=None) -> tuple[list, dict]:
    """Per-block sums and counts of the instantaneous fields (as :func:`block_sums` of
    :func:`per_frame_fields`), reduced inside each chunk's task so the per-frame fields never
    leave it, and the time means of the wall surfaces (both delayed, or computed with
    ``frame_chunks``).

    ``frame_chunks`` (frames per chunk, in order) computes an in-memory trajectory at once: each
    task of the graph of the trajectory chunked so is called in graph order, on the same frames
    (slices of the arrays rather than dask chunks), with the same result to the bit.

    One task per frame chunk returns the sums of each piece of the chunk that lies in one block
    (chunks are not split at block edges).  One task rather than several per chunk keeps the
    trajectory's read going while another thread runs the kernels: with the reads serialised
    behind the HDF5 lock, a chunk's kernels in one task let the next chunk's reads proceed.  The
    last chunk, read when nothing else is, is shared by two tasks.
    """
    eager = frame_chunks is not None
    if eager:
        chunks = tuple(int(c) for c in frame_chunks)
        if sum(chunks) != traj.sizes["frame"] or min(chunks) < 1:
            raise ValueError(f"frame_chunks {chunks} do not split the {traj.sizes['frame']} "
                             "frames")
    else:
        traj = _chunked(traj, request, reduce=True)
        chunks = traj.chunks["frame"]
    b, nb = window.block_frames, window.n_blocks
    starts = np.cumsum((0,) + chunks)[:-1]
    frames = traj.frame.values
    edges = np.arange(0, nb * b + 1, b)
    if eager:
        blocks = [[a[s:s + c] for s, c in zip(starts, chunks)]
                  for a in (traj[n].values for n in request.inputs)]
    else:
        blocks = [traj[n].data.to_delayed(optimize_graph=False)[:, 0] for n in request.inputs]
    # the constant arguments bound once (dask would otherwise traverse them for every task); the
    # kernels' path decided for all the frames, not chunk by chunk (each chunk may be small)
    numpy_path = takes_plain(sum(chunks), particles.radius,
                             grid_tuple(request.grid, request.period_y))
    task = _task(partial(chunk_sums, request=request, particles=particles,
                         numpy_path=numpy_path), eager)
    partials, piece_starts, piece_sizes, wall_sums = [], [], [], []
    for k, (s, c) in enumerate(zip(starts, chunks)):
        cuts = np.unique(np.concatenate([[s, s + c], edges[(edges > s) & (edges < s + c)]]))
        pieces = [(int(lo - s), int(hi - s)) for lo, hi in pairwise(cuts)]
        # the last chunk's pieces in two tasks: nothing is left to read, both threads finish it
        h = len(pieces) // 2 if k == len(chunks) - 1 else 0
        for part in (pieces[:h], pieces[h:]) if h else (pieces,):
            out = task(frames[s:s + c], *(d[k] for d in blocks), pieces=part)
            partials += [out[i] for i in range(len(part))]
            wall_sums.append(out[len(part)])
            piece_starts += [int(s) + lo for lo, _ in part]
            piece_sizes += [hi - lo for lo, hi in part]
    # a chain, not one task over every chunk's result: dask would then hold all of them
    wall_means = chained_sum(wall_sums, eager) / sum(piece_sizes)
    walls = {f"wall_surface_{side}": wall_means[k] for k, side in enumerate(particles.walls)}
    return group_sums(partials, piece_starts, piece_sizes, b, nb, eager), walls


def nansum_count(frames) -> np.ndarray:
    """Sum over the leading (frame) axis of the finite values, and their count: shape (2, ...)."""
    frames = np.asarray(frames)
    out = np.zeros((2,) + frames.shape[1:])
    flat = out.reshape(2, -1)           # rows stay arrays (views) even for a 1-D series
    for frame in frames:
        accumulate_finite(frame, flat[0], flat[1])
    return out


def _task(func, eager: bool = False):
    """``func`` as a task of the graph: ``dask.delayed`` (not pure, which would hash the
    arguments of every call), or with ``eager`` ``func`` itself, called at once."""
    return func if eager else dask.delayed(func, pure=False)


def add_arrays(*arrays) -> np.ndarray:
    """Sum of arrays of one shape, in order, into a new array."""
    total = arrays[0].copy()
    for a in arrays[1:]:
        total += a
    return total


def _add_into(total: np.ndarray, a) -> np.ndarray:
    """``total += a`` in place (``total`` is a running sum no other task holds)."""
    total += a
    return total


def chained_sum(items, eager: bool = False):
    """Delayed sum, in order, of delayed arrays of one shape: a chain of additions whose first
    link makes a new array and whose others add into it, so that memory holds one running total
    and the items not yet added, however many there are (a tree of additions holds a partial sum
    per level).  With ``eager``, the same additions of arrays, done at once."""
    if len(items) == 1:
        return items[0]
    total = _task(add_arrays, eager)(items[0], items[1])
    into = _task(_add_into, eager)
    for a in items[2:]:
        total = into(total, a)
    return total


def group_sums(partials, starts, sizes, b: int, nb: int, eager: bool = False) -> list:
    """Per-block sums from per-chunk sums, each chunk lying inside one block.

    Parameters
    ----------
    partials : sequence of dask.delayed
        Per frame chunk, in frame order, an array (2, ...) of the sums of the finite values and
        their counts (:func:`nansum_count`, or the fused :func:`chunk_sums`).
    starts, sizes : sequence of int
        First frame position and length of each chunk.
    b, nb : int
        As :func:`block_sums`.
    eager : bool
        ``partials`` are arrays, added at once (:func:`chained_sum`).

    Returns
    -------
    list of dask.delayed
        For each block (the full ones, then the partial one if any), an array (2, ...)
        (computed, with ``eager``).

    Raises
    ------
    ValueError
        If a chunk straddles a block edge.
    """
    starts, sizes = np.asarray(starts), np.asarray(sizes)
    group = np.minimum(starts // b, nb)
    if np.any(np.minimum((starts + sizes - 1) // b, nb) != group):
        raise ValueError("group_sums: a frame chunk straddles a block edge")
    bounds = np.searchsorted(group, np.arange(group[-1] + 2))
    # each block's chunks added one after the other (chained_sum): memory does not grow with
    # the frames a block holds
    return [chained_sum(list(partials[lo:hi]), eager) for lo, hi in pairwise(bounds)]


def block_sums(data, b: int, nb: int) -> list:
    """Per-block sums and counts of the finite samples of a series, lazily, in bounded memory.

    Parameters
    ----------
    data : numpy or dask array, shape (n_frames, ...)
        Per-frame values (NaN where undefined).
    b, nb : int
        Block length and number of full blocks; frames after ``nb * b`` form a last, partial
        block that enters the mean but not the standard error.

    Returns
    -------
    list of dask.delayed
        For each block (the full ones, then the partial one if any), the sum of the finite values
        and their count, shape (2, ...).  Frame chunks are split at block edges (a no-op when the
        caller chunked along them), never merged (:func:`group_sums`).
    """
    data = da.asarray(data)
    nf = data.shape[0]
    starts = np.cumsum((0,) + data.chunks[0])
    edges = np.unique(np.concatenate([starts, np.arange(0, nb * b + 1, b), [nf]]))
    data = data.rechunk((tuple(np.diff(edges)),) + data.shape[1:])
    task = _task(nansum_count)
    return group_sums([task(chunk) for chunk in data.to_delayed().ravel()], edges[:-1],
                      np.diff(edges), b, nb)


def finalize(sums: list, walls: dict, names, n_blocks: int,
             scheduler=None) -> tuple[dict, dict]:
    """Compute the block sums, their total and the wall means, and divide the sums into means.

    Parameters
    ----------
    sums : list of dask.delayed or of ndarray
        Per-block sums and counts (2, n_fields, *grid) of the fields ``names``
        (:func:`block_sums`, :func:`trajectory_block_sums`); arrays (computed eagerly) are
        added here without dask.
    walls : dict
        Delayed (or plain) time means of the wall surfaces.
    n_blocks : int
        Number of full blocks (the first ``n_blocks`` of ``sums``).
    scheduler : optional
        Where to compute (:func:`granflow.coarse.scheduler.open_scheduler`; ``None``: dask's
        configured scheduler, :func:`granflow.coarse.scheduler.resolve`).

    Returns
    -------
    samples : dict of str to ndarray
        Per field an array (1 + n_blocks, *grid): the time mean, then the block means; one
        array per field, so that no array is larger than a field's samples.
    walls : dict
        The wall means, computed.
    """
    if all(isinstance(s, np.ndarray) for s in sums):
        groups, total = sums, chained_sum(sums, eager=True)
    else:
        # the total in the same computation, added block by block as the blocks complete
        groups, total, walls = dask.compute(sums, chained_sum(sums), walls,
                                             scheduler=resolve(scheduler))
    samples = {}
    with np.errstate(invalid="ignore", divide="ignore"):
        for f, name in enumerate(names):
            x = np.empty((1 + n_blocks,) + total.shape[2:])
            for k, g in enumerate([total] + list(groups[:n_blocks])):
                np.divide(g[0, f], g[1, f], out=x[k])
            samples[str(name)] = x
    return samples, walls
