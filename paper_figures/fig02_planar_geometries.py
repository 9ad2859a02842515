"""Figure 2: the planar shear geometries, drawn from particle snapshots of the runs.

Each panel is the slice y = L_y/2 of one run's last frame (``dem_snapshot`` entries): the discs
are the particles' cross-sections with that plane, mobile particles coloured by v_x, the frozen
bottom wall and the moving top wall grey; colours are v_x over the run's largest |v_x| (runs
with and without gravity have different velocity units).  Arrows: the top wall's velocity (mean
v_x of its particles in the snapshot) and the body force of the scene (gravity G (sin theta, 0, -cos theta)
or the concave flow's F_z proportional to (z - z0)), both from the run's ``scene_params``.
(A) simple shear, (B) shear under gravity, (C) vertical chute, (D) tilted chute, (E) concave.
Geometries without a snapshot in the catalog are marked as missing.  Command:
``python fig02_planar_geometries.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import json
import math
import sys

import data
import matplotlib.pyplot as plt
import numpy as np
import paths
import plotting
from matplotlib import patheffects

from granflow.scenes.planar import GEOMETRIES

NAME = "fig02_planar_geometries"
WALL_COLOURS = {1: "0.35", 2: "0.6"}
#: Body-force arrows: a colour the v_x map does not use, with a white outline, readable over
#: particles of any colour.
FORCE_COLOUR = "darkgreen"
HALO = [patheffects.withStroke(linewidth=3.0, foreground="white")]


def pick(snaps: dict, geometry: str):
    for name, (entry, ds) in sorted(snaps.items()):
        if (entry.geometry or ds.attrs.get("scene")) == geometry:
            return name, ds
    return None, None


def draw_snapshot(ax, ds, norm, cmap) -> None:
    s = data.particle_slice(ds, "y")
    mobile = ds["kind"].values == 0
    vmax = float(np.nanmax(np.abs(ds["vx"].values[mobile]))) if mobile.any() else 1.0
    vmax = vmax if vmax > 0 else 1.0
    colours = [WALL_COLOURS[k] if k in WALL_COLOURS else cmap(norm(v / vmax))
               for k, v in zip(s["kind"], s["vx"])]
    plotting.draw_circles(ax, s["x"], s["z"], s["r"], colours)
    box = json.loads(ds.attrs["box"])
    x0, x1 = box["xlo"], box["xhi"]
    z0, z1 = float(np.min(s["z"] - s["r"])), float(np.max(s["z"] + s["r"]))
    ax.set_xlim(x0, x1)
    ax.set_ylim(z0 - 0.5, z1 + 3.0)
    ax.set_aspect("equal")
    p = data.scene_params(ds)
    top = s["kind"] == 2
    L = 0.25 * (x1 - x0)
    if top.any():
        v_top = float(np.mean(ds["vx"].values[ds["kind"].values == 2]))
        if abs(v_top) > 1e-9:
            xa = x0 + 0.3 * (x1 - x0)
            ax.annotate("", (xa + np.sign(v_top) * L, z1 + 1.0), (xa, z1 + 1.0),
                        arrowprops={"arrowstyle": "-|>", "color": "k", "lw": 1.0}, annotation_clip=False)
            unit = r"\sqrt{Gd}" if float(p.get("G", 0.0) or 0.0) > 0 else r"d\sqrt{P_{\rm wall}/\rho_s}"
            ax.text(x0 + 0.5 * (x1 - x0), z1 + 1.6, rf"$V_{{\rm wall}} = {v_top:.3g}\,{unit}$",
                    ha="center", va="bottom", fontsize=6)
    G = float(p.get("G", 0.0) or 0.0)
    if G > 0:
        th = math.radians(float(p.get("theta_deg", 0.0)))
        gx, gz = math.sin(th), -math.cos(th)
        xc, zc = x0 + 0.12 * (x1 - x0), 0.5 * (z0 + z1)
        ax.annotate("", (xc + L * gx, zc + L * gz), (xc, zc), annotation_clip=False,
                    arrowprops={"arrowstyle": "-|>", "color": FORCE_COLOUR, "lw": 1.4,
                                "path_effects": HALO})
        ax.text(xc, zc, r"$\mathbf{G}$ ", color=FORCE_COLOUR, ha="right", va="center", fontsize=7,
                path_effects=HALO)
    Gc = float(p.get("G_concave", 0.0) or 0.0)
    if Gc > 0:
        zm = 0.5 * (z0 + z1)
        for zk in np.linspace(z0 + 3.0, z1 - 3.0, 5):
            ax.annotate("", (x1 - 0.08 * (x1 - x0), zk + 0.2 * (zk - zm)),
                        (x1 - 0.08 * (x1 - x0), zk), annotation_clip=False,
                        arrowprops={"arrowstyle": "-|>", "color": FORCE_COLOUR, "lw": 1.0,
                                    "path_effects": HALO})
        # beside the panel, clear of the wall-velocity label above it
        ax.text(x1 + 0.3, zm, r"$F_z \propto (z - z_0)$", color=FORCE_COLOUR, ha="left",
                va="center", rotation=90, fontsize=6)


def draw(root):
    """The figure from the catalog at ``root``."""
    snaps = data.snapshots(root)
    fig, axes = plt.subplots(1, 5, figsize=(7.4, 3.0))
    chosen = {g: pick(snaps, g) for g in GEOMETRIES}
    norm = plt.Normalize(-1.0, 1.0)
    cmap = plt.get_cmap("coolwarm")
    missing = []
    for ax, g, tag in zip(axes, GEOMETRIES, "ABCDE"):
        _name, ds = chosen[g]
        ax.set_title(f"({tag}) {plotting.GEOMETRY_LABELS[g]}", loc="left", fontsize=7)
        ax.set(xlabel=r"$x/d$", ylabel=plotting.LABEL_Z)
        if ds is None:
            missing.append(plotting.GEOMETRY_LABELS[g])
            plotting.note(ax, "no snapshot\nin the catalog")
            ax.set_axis_off()
            continue
        draw_snapshot(ax, ds, norm, cmap)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=axes, shrink=0.7, label=r"particle $v_x / \max|v_x|$ of the run (1)")
    plotting.list_note(fig, "no snapshot for: ", missing, "slice y = L_y/2; grey: walls")
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw)


if __name__ == "__main__":
    sys.exit(main())
