"""What a coarse-graining computes, as frozen records built once and handed to every stage.

:class:`CoarseRequest` (grid, field plan, normalisation, period, density, kinds) is resolved and
checked against the trajectory by :meth:`CoarseRequest.for_trajectory`; :class:`Particles` holds
the per-particle arrays the chunk tasks need (ids, the radii that enter the fields, the walls);
:class:`Averaging` (blocks, mirror, the cuts) and :class:`Window` (the frames averaged and their
blocks) describe the time average.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import xarray as xr

from granflow.coarse.averaging import MIN_SHEAR, WALL_DISTANCE, block_length
from granflow.coarse.fields import GROUPS, FieldPlan
from granflow.coarse.grids import Box, CoarseGrid, LineGrid, PlaneGrid
from granflow.io import json_attr
from granflow.scenes import planar

#: Wall kinds of the trajectory (``kind`` variable) and which side of the flow they bound.
WALL_KINDS = {"bottom": 1, "top": 2}


def default_grid(traj: xr.Dataset) -> CoarseGrid:
    """The paper's grid for the trajectory's scene: planes every 0.25 d through the box for the
    planar scenes, the 97 x 97 line grid for the inclined chute.

    Raises
    ------
    ValueError
        If the ``scene`` attribute names neither.
    """
    scene = str(traj.attrs.get("scene", ""))
    if scene in planar.GEOMETRIES:
        return PlaneGrid.for_box(Box.from_attrs(traj.attrs))
    if "chute" in scene:
        return LineGrid()
    raise ValueError(f"no default grid for scene {scene!r}; pass a PlaneGrid or LineGrid")


def required_variables(plan: FieldPlan, grid: CoarseGrid) -> tuple[str, ...]:
    """The trajectory variables a request reads: positions, per-particle columns and metadata."""
    positions = ("y", "z") if isinstance(grid, LineGrid) else ("z",)
    return positions + plan.columns + ("radius", "kind", "sim_time")


def _rho_s(attrs: dict) -> float:
    material = attrs.get("material")
    if material is None:
        return 1.0
    return float(json.loads(material).get("rho_s", 1.0))


def _validate(traj: xr.Dataset, names, box: Box, grid: CoarseGrid) -> None:
    """Refuse a trajectory the request cannot read, naming the culprit."""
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
    if isinstance(grid, LineGrid) and scene in planar.GEOMETRIES:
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


@dataclass(frozen=True)
class CoarseRequest:
    """One coarse-graining request, resolved against a trajectory.

    Parameters
    ----------
    grid : PlaneGrid or LineGrid
        Where the fields are computed.
    plan : FieldPlan
        Which columns are read and which fields come out.
    normalisation : float
        ``A`` of Eq. 6 (the box's horizontal area for planes, ``L_x`` for lines).
    period_y : float
        The box length ``L_y`` when y is periodic, else 0 (the lines' minimum image).
    rho_s : float
        Solid density (the kinetic stress, the derived fields).
    kinds : tuple of int, optional
        Particle kinds that enter the fields, sorted; ``None``: all.
    """

    grid: CoarseGrid
    plan: FieldPlan
    normalisation: float
    period_y: float
    rho_s: float
    kinds: tuple[int, ...] | None = None

    @classmethod
    def for_trajectory(cls, traj: xr.Dataset, grid: CoarseGrid | None = None, fields=GROUPS,
                       kinds=None) -> CoarseRequest:
        """The request for ``traj`` (grid default :func:`default_grid`), once the trajectory
        holds what it needs.

        Raises
        ------
        ValueError
            For an unknown field, a missing variable, wrong dims, a grid with no point inside the
            box, lines on a planar scene, or a radius that is not positive and finite.
        """
        plan = FieldPlan.from_request(fields)
        grid = default_grid(traj) if grid is None else grid
        box = Box.from_attrs(traj.attrs)
        _validate(traj, required_variables(plan, grid), box, grid)
        return cls(grid=grid, plan=plan, normalisation=grid.normalisation(box),
                   period_y=box.lengths[1] if box.periodic[1] else 0.0, rho_s=_rho_s(traj.attrs),
                   kinds=None if kinds is None else tuple(sorted(int(k) for k in kinds)))

    @property
    def inputs(self) -> tuple[str, ...]:
        """The per-frame variables a chunk task reads, in its argument order: positions, then
        :attr:`FieldPlan.columns`."""
        return required_variables(self.plan, self.grid)[:len(self.grid.dims)] + self.plan.columns

    def attrs(self) -> dict:
        """The ``coarse_graining`` attribute of the output."""
        return {"coarse_graining": json_attr({
            "grid": self.grid.to_dict(), "fields": list(self.plan.groups),
            "kinds": "all" if self.kinds is None else list(self.kinds),
            "normalisation": self.normalisation, "rho_s": self.rho_s, "period_y": self.period_y,
            "weights": "cross-sectional area (planes)" if isinstance(self.grid, PlaneGrid)
            else "overlap length, minimum image in y (lines)"})}


@dataclass(frozen=True, eq=False)
class Particles:
    """The per-particle arrays of a trajectory that the chunk tasks need.

    Parameters
    ----------
    ids : ndarray
        The ``particle`` coordinate (error messages name a particle by it).
    radius : ndarray of float64
        Radii, 0 for the kinds the request leaves out (the kernels skip them).
    walls : dict
        For each wall side present (:data:`WALL_KINDS`), the positions of its particles in the
        particle axis and their radii (float64), whether or not the wall particles enter the
        fields: the walls are there either way.
    """

    ids: np.ndarray
    radius: np.ndarray
    walls: dict

    @classmethod
    def of(cls, traj: xr.Dataset, request: CoarseRequest) -> Particles:
        """The particles of ``traj``, with the radii of the kinds ``request`` leaves out 0."""
        kind = traj.kind.values
        radius = np.asarray(traj.radius.values, dtype=float)
        weights = radius if request.kinds is None else \
            np.where(np.isin(kind, list(request.kinds)), radius, 0.0)
        walls = {side: (sel, radius[sel]) for side, k in WALL_KINDS.items()
                 if (sel := np.nonzero(kind == k)[0]).size}
        return cls(ids=traj.particle.values, radius=weights, walls=walls)


@dataclass(frozen=True)
class Averaging:
    """How a time average reduces the frames (:func:`granflow.coarse.time_average`).

    Parameters
    ----------
    n_blocks : int
        Number of blocks for the standard errors.
    mirror : bool
        Average each field with its ``y -> -y`` mirror image (chute only).
    wall_distance, min_shear : float
        The cuts of Section 2.2.1 (:func:`granflow.coarse.averaging.wall_mask`,
        :func:`granflow.coarse.averaging.shear_mask`).
    """

    n_blocks: int = 32
    mirror: bool = False
    wall_distance: float = WALL_DISTANCE
    min_shear: float = MIN_SHEAR


@dataclass(frozen=True, eq=False)
class Window:
    """The frames a time average covers and its blocks.

    Parameters
    ----------
    frames, sim_time : ndarray
        Frame ids and their simulated times.
    block_frames : int
        Frames per block; the frames after the last full block enter the mean only.
    """

    frames: np.ndarray
    sim_time: np.ndarray
    block_frames: int

    @classmethod
    def of(cls, frames, sim_time, n_blocks: int) -> Window:
        """The window over ``frames`` with at least ``n_blocks`` blocks
        (:func:`granflow.coarse.averaging.block_length`)."""
        return cls(np.asarray(frames), np.asarray(sim_time), block_length(len(frames), n_blocks))

    @property
    def n_frames(self) -> int:
        return len(self.frames)

    @property
    def n_blocks(self) -> int:
        """Number of full blocks."""
        return self.n_frames // self.block_frames

    @property
    def averaging_time(self) -> float:
        t = self.sim_time
        return float(t[-1] - t[0]) if self.n_frames > 1 else 0.0

    def attrs(self) -> dict:
        """The window's part of the ``time_averaging`` attribute."""
        t = self.sim_time
        return {"frames": [int(self.frames[0]), int(self.frames[-1])], "n_frames": self.n_frames,
                "sim_time_window": [float(t[0]), float(t[-1])],
                "averaging_time": self.averaging_time, "block_frames": self.block_frames,
                "n_blocks": self.n_blocks}
