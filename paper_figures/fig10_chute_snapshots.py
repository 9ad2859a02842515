"""Figure 10: the inclined chute viewed from +x for the four angles, from particle snapshots.

Each panel is the slice x = L_x/2 of the run's last frame (the ``dem_snapshot`` entry of the
``inclined_chute`` realisation that the chute views read, one per angle): the discs are the particles' cross-sections with that plane, mobile ones
coloured by |v_x|/sqrt(G d) (the outer zones flow towards -x), the frozen base grey; the line
is the free surface (the highest particle top in 1 d bins of y over the whole snapshot), which
shows its convex shape.  Dotted lines: the edges y = +-10 d of the +x gravity zone.  Angles
without a snapshot are marked missing.
Command: ``python fig10_chute_snapshots.py --out out [--catalog DIR]``.  Cost: about 10 s with
four snapshots of 10^5 particles.
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import numpy as np
import paths
import plotting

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


def draw(root):
    """The figure from the catalog at ``root``."""
    snaps = data.chute_snapshots(root)
    angles = sorted(set(data.PAPER_ANGLES) | set(snaps))
    ncol = 2
    nrow = -(-len(angles) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(7.0, 2.6 * nrow), squeeze=False)
    for ax in axes.flat[len(angles):]:
        ax.set_axis_off()
    vmax = max([float(np.nanmax(np.abs(ds["vx"].values))) for ds in snaps.values()] or [1.0])
    norm = plt.Normalize(0.0, vmax)
    cmap = plt.get_cmap("viridis")
    missing = []
    for ax, a, tag in zip(axes.flat, angles, "ABCDEFGH"):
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
        for edge in (-10.0, 10.0):
            ax.axvline(edge, color="0.3", lw=0.5, ls=":")
        ax.set_ylim(0.0, float(np.nanmax(h)) + 1.0 if np.isfinite(h).any() else None)
        ax.set_aspect("equal")
        lo, hi = float(ds["y"].min()), float(ds["y"].max())
        ax.set_xlim(lo, hi)
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=axes, shrink=0.6,
                 label=r"particle $|v_x|/\sqrt{Gd}$")
    plotting.list_note(fig, "no snapshot for tan theta = ", missing)
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw)


if __name__ == "__main__":
    sys.exit(main())
