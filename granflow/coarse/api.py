"""The labelled layer: trajectory Dataset in, coarse-grained Dataset out.

:func:`coarse_grain` turns a particle trajectory (``docs/DATA_MODEL.md`` section 1) into
instantaneous fields per frame, lazily and chunked along frames when the trajectory is dask-backed,
so memory stays bounded however many frames it holds; :func:`time_average` reduces them to the
steady-state fields with standard errors, derived fields and the cut masks;
:func:`coarse_grain_file` does both from file to file, reading only the variables the requested
fields need.

Which particles enter the fields is the ``kinds`` parameter.  By default all of them do (mobile,
frozen base and wall particles alike): phi and the contact stress count the material that is
there, and frozen particles enter the velocity with their zero velocity.  The cut masks exclude
the points within 3 d of a wall, where wall particles matter.
"""

from __future__ import annotations

import json
from functools import partial
from itertools import pairwise
from pathlib import Path

import dask
import numpy as np
import xarray as xr

from granflow.coarse.averaging import (
    block_length,
    block_sums,
    chained_sum,
    group_sums,
    shear_mask,
    wall_mask,
)
from granflow.coarse.derived import derived_fields
from granflow.coarse.fields import GROUPS, FieldPlan
from granflow.coarse.grids import Box, Grid, LineGrid, PlaneGrid
from granflow.coarse.kernels import (
    deposit_lines,
    deposit_planes,
    field_sums_lines,
    field_sums_planes,
)
from granflow.coarse.metadata import describe
from granflow.coarse.symmetry import check_symmetric, mirror_in_place, parity_y
from granflow.io import (
    cf_global_attrs,
    check_writable,
    default_encoding,
    json_attr,
    trajectory_chunk_frames,
    write_netcdf,
)
from granflow.stats import method_attrs, standard_error

#: Scenes coarse-grained on planes; a scene whose name otherwise contains "chute" gets lines.
PLANAR_SCENES = ("simple_shear", "shear_gravity", "vertical_chute", "tilted_chute", "concave")
#: Upper bound on the per-frame fields (or kernel sums) of one dask chunk (below glibc's largest
#: mmap threshold).
OUTPUT_CHUNK_BYTES = 2**24
#: Wall kinds of the trajectory (``kind`` variable) and which side of the flow they bound.
WALL_KINDS = {"bottom": 1, "top": 2}


def default_grid(traj: xr.Dataset) -> Grid:
    """The paper's grid for the trajectory's scene: planes every 0.25 d through the box for the
    planar scenes, the 97 x 97 line grid for the inclined chute.

    Raises
    ------
    ValueError
        If the ``scene`` attribute names neither.
    """
    scene = str(traj.attrs.get("scene", ""))
    if scene in PLANAR_SCENES:
        return PlaneGrid.for_box(Box.from_attrs(traj.attrs))
    if "chute" in scene:
        return LineGrid()
    raise ValueError(f"no default grid for scene {scene!r}; pass a PlaneGrid or LineGrid")


def required_variables(plan: FieldPlan, grid: Grid) -> tuple[str, ...]:
    """The trajectory variables a request reads: positions, per-particle columns and metadata."""
    positions = ("y", "z") if isinstance(grid, LineGrid) else ("z",)
    return positions + plan.columns + ("radius", "kind", "sim_time")


def _rho_s(attrs: dict) -> float:
    material = attrs.get("material")
    if material is None:
        return 1.0
    return float(json.loads(material).get("rho_s", 1.0))


def _validate(traj: xr.Dataset, names, box: Box, grid: Grid) -> None:
    missing = [n for n in names if n not in traj.variables]
    if missing:
        raise ValueError(f"trajectory: missing variable(s) {', '.join(missing)} "
                         f"needed by the requested fields")
    expected = {"radius": ("particle",), "kind": ("particle",), "sim_time": ("frame",)}
    for n in names:
        dims = expected.get(n, ("frame", "particle"))
        if traj[n].dims != dims:
            raise ValueError(f"trajectory: variable {n} has dims {traj[n].dims}, expected {dims}")
    scene = traj.attrs.get("scene")
    if isinstance(grid, LineGrid) and scene in PLANAR_SCENES:
        raise ValueError(f"grid: lines (the chute's y-z grid) on the planar scene {scene!r}, whose "
                         "fields depend on z alone: use planes")
    if grid.points_inside(box) == 0:
        raise ValueError(f"grid {grid.to_dict()} has no point inside the box "
                         f"lo={box.lo}, hi={box.hi}")
    radius = np.asarray(traj.radius.values, dtype=float)
    bad = ~(np.isfinite(radius) & (radius > 0))
    if bad.any():
        raise ValueError(f"trajectory: radius is not positive and finite for particle "
                         f"{traj.particle.values[np.argmax(bad)]}")
    if isinstance(grid, LineGrid) and box.periodic[1] and radius.max() >= box.lengths[1] / 2:
        raise ValueError("trajectory: a particle diameter exceeds the periodic box length L_y")


def _frame_block(frames, *arrays, names, particles, radius, plan, grid, norm, period, rho_s,
                 walls, pieces=None):
    """Instantaneous fields of one chunk of frames: arrays (n_frames, n_particles) in ``names``
    order (positions then columns); returns (n_frames, n_fields, *grid.shape).

    With ``pieces``, consecutive ``(lo, hi)`` frame ranges inside the chunk, returns instead for
    each piece the sums over its frames of the finite fields and their counts, shape
    (2, n_fields, *grid.shape), from one call of the fused kernels (:func:`field_sums_lines`),
    which keep no per-frame fields.  The kernels read the columns where they are (stacking a
    chunk's columns took tens of MB of fresh memory per task).  The last element is then the sum
    over the pieces' frames of each wall surface (:func:`_wall_surface`; ``walls`` maps each
    side to its particles' positions in the arrays and their radii).
    """
    first = pieces[0][0] if pieces else 0   # the frames this task reads
    last = pieces[-1][1] if pieces else len(frames)
    for name, a in zip(names, arrays):
        bad = ~np.isfinite(a[first:last])
        if bad.any():
            f, i = np.unravel_index(np.argmax(bad), bad.shape)
            raise ValueError(f"trajectory: {name} is not finite at frame {frames[first + f]}, "
                             f"particle {particles[i]}")
    npos = len(grid.dims)
    positions, columns = arrays[:npos], arrays[npos:]
    lines = isinstance(grid, LineGrid)
    if pieces is None:
        # as stored (float32 from a file): the kernels promote to float64 as they load
        if lines:
            sums = deposit_lines(*positions, radius, columns, plan.pairs, grid.y0, grid.dy,
                                 grid.ny, grid.z0, grid.dz, grid.nz, period)
        else:
            sums = deposit_planes(*positions, radius, columns, plan.pairs, grid.z0, grid.dz,
                                  grid.nz)
        out = np.empty((len(frames), len(plan.outputs)) + grid.shape)
        for f in range(len(frames)):
            plan.finalize(sums[:, f], norm, rho_s, out=out[f])
        return out
    request = {"layout": plan.layout, "norm": norm, "rho_s": rho_s, "pieces": pieces}
    if lines:
        out = field_sums_lines(*positions, radius, columns, plan.pairs, grid.y0, grid.dy,
                               grid.ny, grid.z0, grid.dz, grid.nz, period, **request)
    else:
        out = field_sums_planes(*positions, radius, columns, plan.pairs, grid.z0, grid.dz,
                                grid.nz, **request)
    z = positions[-1][first:last]
    wall_sums = np.array([_wall_surface(side, z[:, sel].astype(np.float64), r).sum()
                          for side, (sel, r) in walls.items()])
    return tuple(out) + (wall_sums,)


def _label(ds: xr.Dataset) -> xr.Dataset:
    for name in list(ds.variables):
        if name not in ("i", "j"):
            ds[name].attrs.update(describe(name))
    return ds


def _wall_surface(side: str, z, r):
    """A wall's surface in each frame (``z``: its particles' heights, particles on the last
    axis): highest ``z + r`` of the bottom wall, lowest ``z - r`` of the top."""
    return (z + r).max(axis=-1) if side == "bottom" else (z - r).min(axis=-1)


def _wall_particles(traj: xr.Dataset) -> dict:
    """For each wall side present, the positions of its particles and their radii (float64)
    (whether or not the wall particles enter the fields: the walls are there either way)."""
    kind = traj.kind.values
    radius = np.asarray(traj.radius.values, dtype=np.float64)
    return {side: (sel, radius[sel]) for side, k in WALL_KINDS.items()
            if (sel := np.nonzero(kind == k)[0]).size}


def _wall_surfaces(traj: xr.Dataset) -> dict:
    """Per-frame wall surfaces (:func:`_wall_surface`), lazily for a dask-backed trajectory."""
    z = traj.z.astype(np.float64)
    return {f"wall_surface_{side}": _wall_surface(side, z.isel(particle=sel),
                                                  xr.DataArray(r, dims="particle"))
            for side, (sel, r) in _wall_particles(traj).items()}


def _compute_chunks(stored, step: int) -> tuple[int, ...]:
    """Frame chunks: the stored ones, split every ``step`` frames, never merged."""
    return tuple(int(c) for size in stored for c in [step] * (size // step) + [size % step] if c)


def _prepare(traj: xr.Dataset, grid: Grid | None, plan: FieldPlan, kinds, reduce: bool = False):
    """Validate the trajectory and chunk it for the kernel.

    Returns the trajectory (dask chunks along frames), the kernel's input variable names, its
    keyword arguments, the per-frame wall surfaces (for per-frame output; a reduction's tasks sum
    them) and the coarse-graining attributes.  With ``step`` the most frames whose per-frame
    fields fit in ``OUTPUT_CHUNK_BYTES`` (malloc then reuses the buffers), the chunks are: for
    per-frame output, the stored ones split every ``step`` frames (a stored chunk is still read
    once); for a reduction (``reduce``, whose tasks keep no per-frame fields), the stored ones as
    they are.  An in-memory trajectory stays as it is for per-frame output and is split every
    ``step`` frames for a reduction, so that dask's threads share it.
    """
    grid = default_grid(traj) if grid is None else grid
    box = Box.from_attrs(traj.attrs)
    names = required_variables(plan, grid)
    _validate(traj, names, box, grid)
    radius = np.asarray(traj.radius.values, dtype=float)
    if kinds is not None:
        radius = np.where(np.isin(traj.kind.values, list(kinds)), radius, 0.0)
    inputs = names[:len(grid.dims)] + plan.columns
    # before rechunking, which would make kind a dask array again
    walls = {} if reduce else _wall_surfaces(traj)
    step = max(1, OUTPUT_CHUNK_BYTES // (8 * len(plan.outputs) * int(np.prod(grid.shape))))
    stored = next((traj[n].chunks[0] for n in inputs if traj[n].chunks), None)
    if stored is not None:
        chunks = stored if reduce else _compute_chunks(stored, step)
    else:
        chunks = _compute_chunks((traj.sizes["frame"],), step) if reduce else None
    if chunks is not None:
        traj = traj.chunk({"frame": chunks, "particle": -1})
    period = box.lengths[1] if box.periodic[1] else 0.0
    kwargs = {"names": inputs, "particles": traj.particle.values, "radius": radius,
              "plan": plan, "grid": grid, "norm": grid.normalisation(box), "period": period,
              "rho_s": _rho_s(traj.attrs), "walls": _wall_particles(traj)}
    attrs = {"coarse_graining": json_attr({
        "grid": grid.to_dict(), "fields": list(plan.groups), "kinds": "all" if kinds is None
        else sorted(int(k) for k in kinds), "normalisation": grid.normalisation(box),
        "rho_s": _rho_s(traj.attrs), "period_y": period,
        "weights": "cross-sectional area (planes)" if isinstance(grid, PlaneGrid)
        else "overlap length, minimum image in y (lines)"})}
    return traj, inputs, kwargs, walls, attrs


def _instantaneous(traj: xr.Dataset, grid: Grid | None, plan: FieldPlan,
                   kinds) -> tuple[xr.DataArray, dict, dict]:
    """The per-frame fields as one array (frame, field, *grid), the wall surfaces and the
    coarse-graining attributes."""
    traj, inputs, kwargs, walls, attrs = _prepare(traj, grid, plan, kinds)
    grid = kwargs["grid"]
    out = xr.apply_ufunc(
        _frame_block, traj.frame, *(traj[n] for n in inputs),
        input_core_dims=[[]] + [["particle"]] * len(inputs),
        output_core_dims=[["field"] + list(grid.dims)],
        dask="parallelized", output_dtypes=[np.float64],
        dask_gufunc_kwargs={"output_sizes": {**dict(zip(grid.dims, grid.shape)),
                                             "field": len(plan.outputs)}},
        kwargs=kwargs,
    )
    out = out.assign_coords(field=list(plan.outputs), sim_time=traj.sim_time.variable,
                            **grid.coords())
    return out, walls, attrs


def _block_sums_of_trajectory(traj: xr.Dataset, grid: Grid | None, plan: FieldPlan, kinds,
                              b: int, nb: int):
    """Per-block sums and counts of the instantaneous fields (as
    :func:`granflow.coarse.averaging.block_sums` of :func:`coarse_grain`'s output), reduced
    inside each chunk's task so the per-frame fields never leave it; with the field template
    (field, *grid), the time means of the wall surfaces (lazy) and the coarse-graining
    attributes.

    One task per frame chunk returns the sums of each piece of the chunk that lies in one block
    (chunks are not split at block edges).  One task rather than several per chunk keeps the
    trajectory's read going while another thread runs the kernels: with the reads serialised
    behind the HDF5 lock, a chunk's kernels in one task let the next chunk's reads proceed.  The
    last chunk, read when nothing else is, is shared by two tasks.
    """
    traj, inputs, kwargs, _, attrs = _prepare(traj, grid, plan, kinds, reduce=True)
    grid = kwargs["grid"]
    chunks = traj.chunks["frame"]
    starts = np.cumsum((0,) + chunks)[:-1]
    frames = traj.frame.values
    edges = np.arange(0, nb * b + 1, b)
    delayed = [traj[n].data.to_delayed(optimize_graph=False)[:, 0] for n in inputs]
    # the constant arguments bound once (dask would otherwise traverse them for every task);
    # not pure, which would hash the particle arrays per task
    task = dask.delayed(partial(_frame_block, **kwargs), pure=False)
    partials, piece_starts, piece_sizes, wall_sums = [], [], [], []
    for k, (s, c) in enumerate(zip(starts, chunks)):
        cuts = np.unique(np.concatenate([[s, s + c], edges[(edges > s) & (edges < s + c)]]))
        pieces = [(int(lo - s), int(hi - s)) for lo, hi in pairwise(cuts)]
        # the last chunk's pieces in two tasks: nothing is left to read, both threads finish it
        h = len(pieces) // 2 if k == len(chunks) - 1 else 0
        for part in (pieces[:h], pieces[h:]) if h else (pieces,):
            out = task(frames[s:s + c], *(d[k] for d in delayed), pieces=part)
            partials += [out[i] for i in range(len(part))]
            wall_sums.append(out[len(part)])
            piece_starts += [int(s) + lo for lo, _ in part]
            piece_sizes += [hi - lo for lo, hi in part]
    template = xr.DataArray(np.zeros((len(plan.outputs),) + grid.shape),
                            dims=("field",) + tuple(grid.dims),
                            coords={"field": list(plan.outputs), **grid.coords()})
    # a chain, not one task over every chunk's result: dask then holds all of them (measured:
    # peak memory 88 -> 177 MiB from 256 to 1024 frames of the benchmark's chute, 4 blocks)
    wall_means = chained_sum(wall_sums) / sum(piece_sizes)
    walls = {f"wall_surface_{side}": wall_means[k] for k, side in enumerate(kwargs["walls"])}
    return (group_sums(partials, piece_starts, piece_sizes, b, nb), template, walls, attrs)


def coarse_grain(traj: xr.Dataset, grid: Grid | None = None, fields=GROUPS,
                 kinds=None) -> xr.Dataset:
    """Instantaneous coarse-grained fields of every frame (Eqs. 6-9).

    Parameters
    ----------
    traj : Dataset
        Particle trajectory (``docs/DATA_MODEL.md`` section 1), in memory or dask-backed (chunked
        along ``frame``, one chunk along ``particle``); the result is lazy in the second case.
    grid : PlaneGrid or LineGrid, optional
        Default :func:`default_grid`.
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
    out, walls, attrs = _instantaneous(traj, grid, FieldPlan.from_request(fields), kinds)
    ds = out.to_dataset("field").assign(walls)
    ds.attrs = attrs
    return _label(ds.transpose("frame", ...))


def time_average(per_frame: xr.Dataset, n_blocks: int = 32, mirror: bool = False,
                 wall_distance: float = 3.0, min_shear: float = 1.0) -> xr.Dataset:
    """Steady-state fields: time means, standard errors, derived fields and the cut masks.

    Every instantaneous field is averaged over all frames (NaN frames, where no particle reaches a
    point, skipped).  Standard errors come from the integrated autocorrelation time of the means
    of ``n_frames // n_blocks``-frame blocks (:func:`granflow.stats.standard_error`; at least
    ``n_blocks`` blocks, the frames left over enter the mean only), computed in the same pass
    (:func:`granflow.coarse.averaging.block_sums`), with a flag saying whether the window
    resolves the correlation time; derived fields (:func:`granflow.coarse.derived.derived_fields`)
    are computed from the means, and their errors from the same fields computed block by block.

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
    b = block_length(stacked.sizes["frame"], n_blocks)
    nb = stacked.sizes["frame"] // b
    template = stacked.isel(frame=0, drop=True).drop_vars("sim_time", errors="ignore")
    walls = {n: v.mean("frame").data for n, v in per_frame.data_vars.items()
             if n.startswith("wall_surface_")}
    return _average(block_sums(stacked.data, b, nb), template, stacked.frame.values,
                    stacked.sim_time.values, walls, per_frame.attrs, b, mirror, wall_distance,
                    min_shear)


def _average(sums, template: xr.DataArray, frame_ids, t, walls: dict, attrs: dict, b: int,
             mirror: bool, wall_distance: float, min_shear: float,
             scheduler=None) -> xr.Dataset:
    """:func:`time_average` from the (lazy) per-block sums and counts of the fields ``template``
    (dims field, *grid) labels, over the frames ``frame_ids`` at times ``t``, ``b`` frames per
    block, and the (lazy) time means of the wall surfaces ``walls``, computed on ``scheduler``
    (:func:`granflow.coarse.scheduler.open_scheduler`)."""
    nf = len(frame_ids)
    nb = nf // b
    # the total in the same computation, added block by block as the blocks complete
    groups, total, walls = dask.compute(sums, chained_sum(sums), walls, scheduler=scheduler)
    # per field one array of samples, the mean first and then the blocks, so that the mirror
    # and the derived fields run once on plain arrays rather than once per block, and no array
    # is larger than a field's samples (one 72 MB array for the chute cost up to 0.2 s in fresh
    # pages on this project's machines)
    names = [str(n) for n in template.field.values]
    if mirror:
        if "y" not in template.dims:
            raise ValueError("mirror: the y -> -y average needs a grid with y (the chute's lines)")
        check_symmetric(template.y.values)
    grid_dims = template.dims[1:]
    fields = {}
    with np.errstate(invalid="ignore", divide="ignore"):
        for f, name in enumerate(names):
            x = np.empty((1 + nb,) + total.shape[2:])
            for k, g in enumerate([total] + list(groups[:nb])):
                np.divide(g[0, f], g[1, f], out=x[k])
            if mirror:
                mirror_in_place(x, parity_y(name), axis=1 + grid_dims.index("y"))
            fields[name] = (("sample",) + grid_dims, x)
    fields = xr.Dataset(fields, coords=template.drop_vars("field").coords)
    fields = fields.assign(derived_fields(fields, json.loads(attrs["coarse_graining"])["rho_s"]))
    blocks = fields.isel(sample=slice(1, None))
    se = {}
    for n, v in blocks.data_vars.items():
        dims = [d for d in v.dims if d != "sample"]
        error, resolved = standard_error(v.values, axis=v.get_axis_num("sample"))
        se[f"{n}_se"], se[f"{n}_se_resolved"] = (dims, error), (dims, resolved)
    out = fields.isel(sample=0, drop=True).assign(
        {n: ((), float(v)) for n, v in walls.items()}).assign(se)
    averaging_time = float(t[-1] - t[0]) if nf > 1 else 0.0
    masks = {}
    if "gdot" in out:
        masks["mask_shear"] = shear_mask(out.gdot, averaging_time, min_shear)
    nan = xr.DataArray(np.nan)
    masks["mask_wall"] = wall_mask(out.z, out.get("wall_surface_bottom", nan),
                                   out.get("wall_surface_top", nan),
                                   wall_distance).broadcast_like(out.phi)
    keep = (out.phi > 0) & ~masks["mask_wall"]
    if "mask_shear" in masks:
        keep = keep & ~masks["mask_shear"]
    out = out.assign(masks).assign(valid=keep)
    out.attrs = dict(attrs)
    out.attrs["time_averaging"] = json_attr({
        "frames": [int(frame_ids[0]), int(frame_ids[-1])],
        "n_frames": nf, "sim_time_window": [float(t[0]), float(t[-1])],
        "averaging_time": averaging_time, "block_frames": b, "n_blocks": nb,
        **method_attrs(),
        "mirror_y": bool(mirror), "wall_distance": wall_distance, "min_shear": min_shear,
        "wall_surface": "bottom: max(z_i + r_i) of kind 1; top: min(z_i - r_i) of kind 2"})
    out.attrs["mirror_y"] = int(bool(mirror))
    return _label(out)


def open_trajectory(path, fields=GROUPS, grid: Grid | None = None,
                    frames_per_chunk: int | None = None) -> xr.Dataset:
    """Open a trajectory lazily with only the variables ``fields`` need (the others are dropped
    before anything is read), chunked along frames; ``radius``, ``kind`` and ``sim_time`` are
    read at once.

    ``frames_per_chunk`` defaults to the multiple of the file's own frame chunking closest to the
    DEM writer's (:func:`granflow.io.trajectory_chunk_frames`), so that no stored chunk is
    decompressed twice.
    """
    # one open: nothing is read until the variables are chunked; the netCDF4 engine, so that a
    # file of another format fails with an OSError that names it
    lazy = xr.open_dataset(path, engine="netcdf4")
    try:
        if frames_per_chunk is None:
            stored = (lazy["z"].encoding.get("chunksizes") or (1,))[0] if "z" in lazy else 1
            target = trajectory_chunk_frames(lazy.sizes.get("particle", 1))
            frames_per_chunk = stored * max(1, round(target / stored))
        grid = default_grid(xr.Dataset(attrs=lazy.attrs)) if grid is None else grid
        keep = set(required_variables(FieldPlan.from_request(fields), grid)) | {"frame",
                                                                                "particle"}
        traj = lazy.drop_vars(sorted(set(lazy.variables) - keep))
        # the small one-dimensional variables in memory at once (rather than one dask
        # computation for each later use), the others chunked along frames
        small = {n: traj.variables[n].load().data for n in ("radius", "kind", "sim_time")
                 if n in traj.variables}
        traj = traj.chunk({"frame": frames_per_chunk, "particle": -1})
        for n, values in small.items():
            traj.variables[n].data = values
    except Exception:
        lazy.close()
        raise
    traj.set_close(lazy.close)
    return traj


def coarse_grain_file(trajectory_path, out_path, grid: Grid | None = None, fields=GROUPS,
                      kinds=None, frames: slice | None = None, mirror: bool = False,
                      n_blocks: int = 32, frames_per_chunk: int | None = None,
                      per_frame: bool = False, scheduler=None) -> Path:
    """Coarse-grain a stored trajectory into a fields file (atomic write; nothing on error).

    Parameters
    ----------
    trajectory_path, out_path : path
        Input trajectory netCDF and output fields netCDF.
    grid, fields, kinds
        As :func:`coarse_grain`.
    frames : slice, optional
        Frame positions of the steady window (default all frames).
    mirror, n_blocks
        As :func:`time_average`.
    frames_per_chunk : int, optional
        Frames per dask chunk (memory ~ this times the particle count times the columns); see
        :func:`open_trajectory`.
    per_frame : bool
        Write the instantaneous fields of every frame instead of the time average.
    scheduler : optional
        Where the time average is computed: what
        :func:`granflow.coarse.scheduler.open_scheduler` yields (default: dask's configured
        scheduler).  The result does not depend on it.

    Returns
    -------
    Path
        ``out_path``.
    """
    check_writable(out_path, inputs=(trajectory_path,))
    with open_trajectory(trajectory_path, fields, grid, frames_per_chunk) as traj:
        if frames is not None:
            traj = traj.isel(frame=frames)
        if per_frame:
            fields_ds = coarse_grain(traj, grid, fields, kinds)
        else:
            b = block_length(traj.sizes["frame"], n_blocks)
            sums, template, walls, cg_attrs = _block_sums_of_trajectory(
                traj, grid, FieldPlan.from_request(fields), kinds, b, traj.sizes["frame"] // b)
            fields_ds = _average(sums, template, traj.frame.values, traj.sim_time.values,
                                 walls, cg_attrs, b, mirror, wall_distance=3.0, min_shear=1.0,
                                 scheduler=scheduler)
        attrs = {k: v for k, v in traj.attrs.items()}
        old_history = attrs.pop("history", "")
        attrs.update(fields_ds.attrs)
        attrs.update(cf_global_attrs(
            title=f"coarse-grained fields of {attrs.get('scene', 'a DEM run')}",
            source=f"granflow.coarse from {Path(trajectory_path).name}",
            history=f"granflow coarse-grain {trajectory_path}"))
        if old_history:
            attrs["history"] += "\n" + old_history
        attrs["source_trajectory"] = str(trajectory_path)
        fields_ds.attrs = attrs
        # uncompressed: a fields file is small, and HDF5's per-variable zlib cost dominates
        return write_netcdf(fields_ds, out_path, default_encoding(fields_ds, zlib=False))
