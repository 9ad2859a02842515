"""Figure 10: the inclined chute, (A) a 3D view of one snapshot and (B-E) the cross-sections
viewed from +x for the four angles.

(A) The last frame of the tan theta = 0.60 run (the ``dem_snapshot`` entry of the realisation
the chute views read, as for every panel): frozen base particles grey, mobile ones coloured by
|v_x|/sqrt(G d), the solver's domain outlined on the face x = L_x.  (B-E) The slice x = L_x/2
of each angle's snapshot over the paper's -10 d ... 10 d: the discs are the particles'
cross-sections with that plane (the outer zones beyond |y| = 10 d flow towards -x, dotted
edges); black: the highest particle top in 1 d bins of y over the whole snapshot; red: the
free surface of the time-averaged fields, the highest point with phi > 0.3 at each y
(:func:`granflow.profiles.free_surface`), which shows the convex bulge; dashed: the solver's
domain (y in [0, y_max], z_min and z_max of :func:`granflow.solver.api.chute_bounds`, as the
solver chooses them from the DEM fields).  Angles without a snapshot are marked missing.
Command: ``python fig10_chute_snapshots.py --out out [--catalog DIR]``.  Cost: about 10 s.
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import numpy as np
import paths
import plotting

from granflow import catalog, profiles
from granflow.solver.api import chute_bounds
from granflow.solver.settings import SolverSettings

NAME = "fig10_chute_snapshots"


def surface(ds, width: float = 1.0):
    """Highest particle top in bins of y (mobile particles)."""
    mob = ds["kind"].values == 0
    y, top = ds["y"].values[mob].astype(float), (ds["z"] + ds["radius"]).values[mob].astype(float)
    if y.size == 0:
        return np.array([]), np.array([])
    edges = np.arange(np.floor(y.min()), np.ceil(y.max()) + width, width)
    k = np.digitize(y, edges) - 1
    h = np.full(len(edges) - 1, np.nan)
    np.fmax.at(h, k.clip(0, len(h) - 1), top)
    return 0.5 * (edges[1:] + edges[:-1]), h


#: The paper's cross-section (d): the slices' y range.
Y_SPAN = 10.0
#: The angle of the 3D view.
VIEW_ANGLE = 0.60


def fields_at(root, angle: float):
    """phi of the chute fields at ``angle`` with their own attributes (as the solver reads
    them; nothing else is read), or ``None`` where the catalog has none."""
    try:
        return catalog.chute_fields(root, angles=[angle]).isel(angle=0)[["phi"]].load()
    except catalog.CatalogError:
        return None


def solver_domain(fields) -> tuple[list, list] | None:
    """The outline ``(y, z)`` of the solver's domain on the DEM ``fields`` (y in [0, y_max]),
    or ``None`` where they do not give one (no lowest-mobile-layer attribute, no dense point at
    y_max)."""
    y_max = SolverSettings().y_max
    try:
        z0, z1 = chute_bounds(fields, y_side=y_max)
    except ValueError:
        return None
    return [0.0, y_max, y_max, 0.0, 0.0], [z0, z0, z1, z1, z0]


def draw_3d(ax, ds, norm, cmap, domain) -> None:
    """Every particle of snapshot ``ds`` as a point sized by its radius; the solver domain on
    the face x = L_x."""
    mob = ds["kind"].values == 0
    x, y, z = (ds[c].values.astype(float) for c in ("x", "y", "z"))
    r = ds["radius"].values.astype(float)
    colours = np.where(mob[:, None], cmap(norm(np.abs(ds["vx"].values))), (0.55, 0.55, 0.55, 1.0))
    ax.scatter(x, y, z, s=6.0 * r**2, c=colours, depthshade=False, linewidths=0)
    if domain is not None:
        ax.plot([float(np.nanmax(x))] * 5, *domain, color="k", lw=1.2, ls="--", zorder=10)
    ax.set(xlabel=r"$x/d$", ylabel=plotting.LABEL_Y, zlabel=plotting.LABEL_Z,
           xticks=[0.0, round(float(np.nanmax(x)))])
    ax.set_box_aspect((np.ptp(x), np.ptp(y), np.ptp(z)), zoom=1.25)
    ax.view_init(elev=18, azim=-62)


def draw(root):
    """The figure from the catalog at ``root``."""
    snaps = data.chute_snapshots(root)
    fields = {a: fields_at(root, a) for a in snaps}
    angles = sorted(set(data.PAPER_ANGLES) | set(snaps))
    nrow = -(-len(angles) // 2)
    fig = plt.figure(figsize=(7.0, 2.6 + 2.4 * nrow))
    grid = fig.add_gridspec(1 + nrow, 2, height_ratios=[1.5] + [1.0] * nrow)
    vmax = max([float(np.nanmax(np.abs(ds["vx"].values))) for ds in snaps.values()] or [1.0])
    norm = plt.Normalize(0.0, vmax)
    cmap = plt.get_cmap("viridis")
    ax3 = fig.add_subplot(grid[0, :], projection="3d", computed_zorder=False)
    ax3.set_title("(A) " + plotting.angle_text(VIEW_ANGLE), loc="left", fontsize=7)
    if VIEW_ANGLE in snaps:
        d = fields[VIEW_ANGLE]
        draw_3d(ax3, snaps[VIEW_ANGLE], norm, cmap, None if d is None else solver_domain(d))
    else:
        plotting.note(ax3, "no snapshot in the catalog")
        ax3.set_axis_off()
    missing, slices = [], []
    for k, (a, tag) in enumerate(zip(angles, "BCDEFGHI")):
        ax = fig.add_subplot(grid[1 + k // 2, k % 2])
        slices.append(ax)
        ax.set_title(f"({tag}) " + plotting.angle_text(a), loc="left", fontsize=7)
        ax.set(xlabel=plotting.LABEL_Y, ylabel=plotting.LABEL_Z)
        if a not in snaps:
            missing.append(f"{a:.2f}")
            plotting.note(ax, "no snapshot in the catalog")
            ax.set_axis_off()
            continue
        ds = snaps[a]
        s = data.particle_slice(ds, "x")
        colours = ["0.55" if k != 0 else cmap(norm(abs(v))) for k, v in zip(s["kind"], s["vx"])]
        plotting.draw_circles(ax, s["y"], s["z"], s["r"], colours)
        ys, h = surface(ds)
        ax.plot(ys, h, color="k", lw=0.8)
        d = fields[a]
        if d is not None:
            h_mean = profiles.free_surface(d)
            ax.plot(h_mean["y"], h_mean, color="tab:red", lw=1.0)
            domain = solver_domain(d)
            if domain is not None:
                ax.plot(*domain, color="k", lw=0.9, ls="--")
        for edge in (-Y_SPAN, Y_SPAN):
            ax.axvline(edge, color="0.3", lw=0.5, ls=":")
        ax.set_ylim(0.0, float(np.nanmax(h)) + 1.0 if np.isfinite(h).any() else None)
        ax.set_aspect("equal")
        ax.set_xlim(-Y_SPAN - 0.5, Y_SPAN + 0.5)
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=slices, shrink=0.6,
                 label=r"particle $|v_x|/\sqrt{Gd}$")
    plotting.list_note(fig, "no snapshot for tan theta = ", missing)
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw)


if __name__ == "__main__":
    sys.exit(main())
