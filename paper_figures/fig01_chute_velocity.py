"""Figure 1: the inclined chute in DEM: contours of log10 v_x/sqrt(G d) over the cross-section,
with the transverse flow (v_y, v_z) as streamlines (A), and the centre-plane profile v_x(z) at
y = 0 on a log scale, which shows the creeping zone's exponential decay (B).

Reads the catalog's chute ``dem_fields`` (tan theta = 0.60 when present, else the steepest angle
the catalog holds).  Points where phi < 0.2 (outside the material) are blank; the colours span five decades below
the largest v_x.  Command:
``python fig01_chute_velocity.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import numpy as np
import paths
import plotting

NAME = "fig01_chute_velocity"
PHI_MIN = 0.2
#: Decades of v_x the colour scale spans below its maximum (lower values share the last colour).
DECADES = 5.0


def draw(root):
    """The figure from the catalog at ``root``."""
    ds, missing = data.chute(root)
    fig, axes = plt.subplots(1, 2, figsize=(6.8, 2.9), width_ratios=(1.6, 1))
    axes[0].set(xlabel=plotting.LABEL_Y, ylabel=plotting.LABEL_Z)
    axes[1].set(yscale="log", xlabel=plotting.LABEL_Z, ylabel=r"$v_x/\sqrt{Gd}$ at $y = 0$ (1)")
    axes[0].set_title("(A)", loc="left")
    axes[1].set_title("(B) centre plane; bars: standard errors", loc="left")
    if ds is None:
        for ax in axes:
            plotting.note(ax, "no chute DEM fields in the catalog")
        return fig
    angles = [round(float(a), 2) for a in ds["angle"].values]
    angle = 0.60 if 0.60 in angles else max(angles)
    d = ds.sel(angle=angle, method="nearest").load().transpose("y", "z")
    inside = d["phi"] > PHI_MIN
    y, z = d["y"].values, d["z"].values
    vx = d["v_x"].where(inside & (d["v_x"] > 0))
    logv = np.log10(vx.values).T
    hi = np.nanmax(logv) if np.isfinite(logv).any() else 0.0
    lo = max(np.nanpercentile(logv, 1), hi - DECADES) if np.isfinite(logv).any() else hi - 1
    levels = np.arange(np.floor(lo * 2) / 2, hi + 0.5, 0.5)
    cs = axes[0].contourf(y, z, logv, levels=levels, cmap="viridis", extend="min")
    fig.colorbar(cs, ax=axes[0], label=r"$\log_{10}(v_x/\sqrt{Gd})$")
    vy = d["v_y"].where(inside).fillna(0.0).values.T
    vz = d["v_z"].where(inside).fillna(0.0).values.T
    speed = np.hypot(vy, vz)
    if np.any(speed > 0):
        axes[0].streamplot(y, z, vy, vz, density=1.0, color="k", linewidth=0.4, arrowsize=0.5,
                           broken_streamlines=False)
    axes[0].set_aspect("equal")
    axes[0].set_xlim(y.min(), y.max())
    axes[0].set_ylim(z.min(), z.max())
    axes[0].set_title("(A) DEM, " + plotting.angle_text(angle) + r"; lines: $(v_y, v_z)$", loc="left")
    centre = d.sel(y=0.0, method="nearest")
    ok = (centre["phi"] > PHI_MIN) & (centre["v_x"] > 0)
    zc, vc = centre["z"].values[ok.values], centre["v_x"].values[ok.values]
    if "v_x_se" in centre:
        axes[1].errorbar(zc, vc, yerr=centre["v_x_se"].values[ok.values], fmt="s", ms=2.5,
                         color="k", mfc="none", elinewidth=0.5, capsize=0)
    else:
        axes[1].plot(zc, vc, "s", ms=2.5, color="k", mfc="none")
    plotting.list_note(fig, "angles not in the catalog: ", [f"{a:.2f}" for a in missing])
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw)


if __name__ == "__main__":
    sys.exit(main())
