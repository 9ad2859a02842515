"""The labelled layer: trajectory Dataset in, coarse-grained Dataset out.

:func:`coarse_grain` turns a particle trajectory (``docs/DATA_MODEL.md`` section 1) into
instantaneous fields per frame, lazily and chunked along frames when the trajectory is dask-backed,
so memory stays bounded however many frames it holds; :func:`time_average` reduces them to the
steady-state fields with standard errors, derived fields and the cut masks;
:func:`coarse_grain_average` does both in one pass whose per-frame fields never leave the chunk
tasks.  This module only names dims, coordinates and attributes and applies the cuts: the request
is :mod:`granflow.coarse.request`, the dask stages :mod:`granflow.coarse.graph`, the means and
errors :mod:`granflow.coarse.averaging`, files :mod:`granflow.coarse.files`.

Which particles enter the fields is the ``kinds`` parameter.  By default all of them do (mobile,
frozen base and wall particles alike): phi and the contact stress count the material that is
there, and frozen particles enter the velocity with their zero velocity.  The cut masks exclude
the points within 3 d of a wall, where wall particles matter.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from granflow.coarse import graph
from granflow.coarse.averaging import (
    MIN_SHEAR,
    WALL_DISTANCE,
    means_and_errors,
    shear_mask,
    wall_mask,
    wall_surface,
)
from granflow.coarse.fields import GROUPS
from granflow.coarse.grids import CoarseGrid
from granflow.coarse.metadata import describe
from granflow.coarse.request import Averaging, CoarseRequest, Particles, Window
from granflow.coarse.symmetry import check_symmetric, mirror_in_place, parity_y
from granflow.io import json_attr
from granflow.stats import method_attrs


def _label(ds: xr.Dataset) -> xr.Dataset:
    for name in list(ds.variables):
        if name not in ("i", "j"):
            ds[name].attrs.update(describe(name))
    return ds


def _wall_surfaces(traj: xr.Dataset, particles: Particles) -> dict:
    """Per-frame wall surfaces (:func:`granflow.coarse.averaging.wall_surface`), lazily for a
    dask-backed trajectory."""
    z = traj.z.astype(np.float64)
    return {f"wall_surface_{side}": wall_surface(side, z.isel(particle=sel),
                                                 xr.DataArray(r, dims="particle"))
            for side, (sel, r) in particles.walls.items()}


def coarse_grain(traj: xr.Dataset, grid: CoarseGrid | None = None, fields=GROUPS,
                 kinds=None) -> xr.Dataset:
    """Instantaneous coarse-grained fields of every frame (Eqs. 6-9).

    Parameters
    ----------
    traj : Dataset
        Particle trajectory (``docs/DATA_MODEL.md`` section 1), in memory or dask-backed (chunked
        along ``frame``, one chunk along ``particle``); the result is lazy in the second case.
    grid : PlaneGrid or LineGrid, optional
        Default :func:`granflow.coarse.request.default_grid`.
    fields : iterable of str or str
        Field groups ``phi``, ``v``, ``T``, ``sigma`` (the default, ``GROUPS``) and ``sigma_a``
        (``ALL_GROUPS``; see :mod:`granflow.coarse.fields`).
    kinds : iterable of int, optional
        Particle kinds that enter the fields; default all.

    Returns
    -------
    Dataset
        dims ``(frame, z)`` or ``(frame, y, z)``; the per-frame wall surfaces used by the wall cut.

    Raises
    ------
    ValueError
        For a missing variable, wrong dims, a grid with no point inside the box, or (when the
        values are computed) a non-finite position or column, each naming the culprit.
    """
    request = CoarseRequest.for_trajectory(traj, grid, fields, kinds)
    particles = Particles.of(traj, request)
    walls = _wall_surfaces(traj, particles)
    out = graph.per_frame_fields(traj, request, particles).assign_coords(
        field=list(request.plan.outputs), sim_time=traj.sim_time.variable,
        **request.grid.coords())
    ds = out.to_dataset("field").assign(walls)
    ds.attrs = request.attrs()
    return _label(ds.transpose("frame", ...))


def coarse_grain_average(traj: xr.Dataset, grid: CoarseGrid | None = None, fields=GROUPS,
                         kinds=None, n_blocks: int = 32, mirror: bool = False,
                         wall_distance: float = WALL_DISTANCE, min_shear: float = MIN_SHEAR,
                         scheduler=None, frame_chunks=None) -> xr.Dataset:
    """``time_average(coarse_grain(traj, ...), ...)`` in one pass over the trajectory: each
    chunk's task sums its frames' fields, so that no per-frame field leaves it.

    Parameters are those of :func:`coarse_grain` and :func:`time_average`; ``scheduler`` is what
    :func:`granflow.coarse.scheduler.open_scheduler` yields (default: dask's configured
    scheduler).  ``frame_chunks`` (frames per chunk, in order) computes an in-memory
    trajectory at once in this thread, task by task as ``traj.chunk(frame=frame_chunks)``
    would be computed (:func:`granflow.coarse.graph.trajectory_block_sums`), with the same
    result to the bit and without dask's arrays.  The result depends on neither the chunking
    nor the scheduler.
    """
    request = CoarseRequest.for_trajectory(traj, grid, fields, kinds)
    options = Averaging(n_blocks, mirror, wall_distance, min_shear)
    window = Window.of(traj.frame.values, traj.sim_time.values, options.n_blocks)
    _check_mirror(options, request.grid.dims, request.grid.coords().get("y"))
    sums, walls = graph.trajectory_block_sums(traj, request, Particles.of(traj, request), window,
                                              frame_chunks)
    template = xr.DataArray(np.zeros((len(request.plan.outputs),) + request.grid.shape),
                            dims=("field",) + tuple(request.grid.dims),
                            coords={"field": list(request.plan.outputs), **request.grid.coords()})
    return _average(sums, walls, template, request.attrs(), window, options, scheduler)


def time_average(per_frame: xr.Dataset, n_blocks: int = 32, mirror: bool = False,
                 wall_distance: float = WALL_DISTANCE,
                 min_shear: float = MIN_SHEAR) -> xr.Dataset:
    """Steady-state fields: time means, standard errors, derived fields and the cut masks.

    Every instantaneous field is averaged over all frames (NaN frames, where no particle reaches a
    point, skipped).  Standard errors come from the integrated autocorrelation time of the means
    of ``n_frames // n_blocks``-frame blocks (:func:`granflow.stats.standard_error`; at least
    ``n_blocks`` blocks, the frames left over enter the mean only), computed in the same pass
    (:func:`granflow.coarse.graph.block_sums`), with a flag saying whether the window resolves
    the correlation time; derived fields (:func:`granflow.coarse.derived.flow_state_fields`) are
    computed from the means, and their errors from the same fields computed block by block.

    Parameters
    ----------
    per_frame : Dataset
        Output of :func:`coarse_grain` over the steady window.
    n_blocks : int
        Number of blocks for the standard errors (more blocks: a more precise error where the
        correlation time is shorter than a block, and about 10 MiB each for the chute's fields).
    mirror : bool
        Average each field with its ``y -> -y`` mirror image (chute only,
        :func:`granflow.coarse.symmetry.mirror_y`).
    wall_distance, min_shear : float
        The cuts of Section 2.2.1 (3 d from a wall, total local shear 1).

    Returns
    -------
    Dataset
        Fields on the grid, ``<name>_se``, ``<name>_se_resolved`` (false where the window holds
        fewer than 10 independent samples of the field's slowest correlation: its error is then
        unreliable), ``mask_shear``, ``mask_wall``, ``valid``; attributes record the window, the
        averaging time, the options and the error's method.
    """
    on_grid = [v for v in per_frame.data_vars if per_frame[v].dims == per_frame.phi.dims]
    stacked = per_frame[on_grid].to_dataarray("field").transpose("frame", "field", ...)
    options = Averaging(n_blocks, mirror, wall_distance, min_shear)
    window = Window.of(stacked.frame.values, stacked.sim_time.values, options.n_blocks)
    template = stacked.isel(frame=0, drop=True).drop_vars("sim_time", errors="ignore")
    _check_mirror(options, template.dims, template.coords.get("y"))
    walls = {n: v.mean("frame").data for n, v in per_frame.data_vars.items()
             if n.startswith("wall_surface_")}
    sums = graph.block_sums(stacked.data, window.block_frames, window.n_blocks)
    return _average(sums, walls, template, per_frame.attrs, window, options)


def _check_mirror(options: Averaging, dims, y) -> None:
    """Refuse the mirror on a grid without a y axis symmetric about 0."""
    if options.mirror:
        if "y" not in dims:
            raise ValueError("mirror: the y -> -y average needs a grid with y (the chute's lines)")
        check_symmetric(np.asarray(y))


def _average(sums, walls: dict, template: xr.DataArray, attrs: dict, window: Window,
             options: Averaging, scheduler=None) -> xr.Dataset:
    """:func:`time_average` from the (lazy) per-block sums and counts of the fields ``template``
    (dims field, *grid) labels and the (lazy) time means of the wall surfaces ``walls``."""
    names = [str(n) for n in template.field.values]
    samples, walls = graph.finalize(sums, walls, names, window.n_blocks, scheduler)
    # the mirror and the derived fields run once on each field's samples (mean, then blocks)
    grid_dims = template.dims[1:]
    if options.mirror:
        for name, x in samples.items():
            mirror_in_place(x, parity_y(name), axis=1 + grid_dims.index("y"))
    samples = xr.Dataset({n: (("sample",) + grid_dims, x) for n, x in samples.items()},
                         coords=template.drop_vars("field").coords)
    means, errors = means_and_errors(samples, json.loads(attrs["coarse_graining"])["rho_s"])
    out = means.assign({n: ((), float(v)) for n, v in walls.items()}).assign(errors)
    masks = {}
    if "gdot" in out:
        masks["mask_shear"] = shear_mask(out.gdot, window.averaging_time, options.min_shear)
    nan = xr.DataArray(np.nan)
    masks["mask_wall"] = wall_mask(out.z, out.get("wall_surface_bottom", nan),
                                   out.get("wall_surface_top", nan),
                                   options.wall_distance).broadcast_like(out.phi)
    keep = (out.phi > 0) & ~masks["mask_wall"]
    if "mask_shear" in masks:
        keep = keep & ~masks["mask_shear"]
    out = out.assign(masks).assign(valid=keep)
    out.attrs = dict(attrs)
    out.attrs["time_averaging"] = json_attr({
        **window.attrs(), **method_attrs(),
        "mirror_y": bool(options.mirror), "wall_distance": options.wall_distance,
        "min_shear": options.min_shear,
        "wall_surface": "bottom: max(z_i + r_i) of kind 1; top: min(z_i - r_i) of kind 2"})
    out.attrs["mirror_y"] = int(bool(options.mirror))
    return _label(out)
