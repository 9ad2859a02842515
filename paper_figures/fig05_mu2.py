"""Figure 5: mu2 against I (A); mu2 Theta^(p2) against I with the paper's f2 and ours (B); the
five-panel regression of log mu2 on log Theta with one shared slope -p2 (C).

Reads the catalog's planar DEM fields and its calibration entry (``granflow calibrate
--register`` makes one): panel slope ``p2_panel`` with its standard errors and the per-panel
intercepts ``p2_panel_intercept`` (log f2(I*)).  Command:
``python fig05_mu2.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import numpy as np
import paths
import plotting

from granflow.calibrate.compare import PAPER_P2_PANEL
from granflow.calibrate.exponents import PANEL_I_STAR, panel_index
from granflow.rheology.parameters import PAPER
from granflow.scenes.planar import GEOMETRIES

NAME = "fig05_mu2"


def panel_plot(ax, pts, cal) -> None:
    """Points of each I* panel (marker per panel, colour per geometry) and, when the calibration
    has the panel regression, its lines of shared slope -p2."""
    ax.set(xscale="log", yscale="log", xlabel=r"dimensionless temperature $\Theta$ (1)",
           ylabel=r"$\mu_2$ (1)")
    fitted = cal is not None and "p2_panel" in cal
    I_star = cal["I_star"].values if fitted else np.asarray(PANEL_I_STAR)
    width = float(data.calibration_settings(cal).get("panel_half_width", 0.1))
    panel = panel_index(pts["I"], I_star, width).values
    mu2, theta = pts["mu2"].values, pts["Theta"].values
    colours = plotting.geometry_colours()
    geo = pts["geometry"].values.astype(str)
    markers = "osD^v"
    slope = float(cal["p2_panel"]) if fitted else np.nan
    for k, Is in enumerate(I_star):
        sel = (panel == k) & (mu2 > 0) & np.isfinite(theta)
        for g in GEOMETRIES:
            s = sel & (geo == g)
            if s.any():
                ax.scatter(theta[s], mu2[s], s=8, marker=markers[k % 5], color=colours[g],
                           linewidths=0, alpha=0.8)
        ax.scatter([], [], marker=markers[k % 5], color="0.4", s=8,
                   label=rf"$I^* = {Is:.2g}$ ({int(sel.sum())} points)")
        intercept = float(cal["p2_panel_intercept"].values[k]) if fitted else np.nan
        if sel.any() and np.isfinite(intercept):
            t = np.array([theta[sel].min(), theta[sel].max()])
            ax.plot(t, np.exp(intercept) * t ** (-slope), "k--", lw=0.8)
    if fitted:
        se = float(cal["p2_panel_se"])
        boot = float(cal["p2_panel_boot_se"]) if "p2_panel_boot_se" in cal else np.nan
        err = f"± {se:.2g}" + (f" (runs: ± {boot:.2g})" if np.isfinite(boot) else "")
        ax.plot([], [], "k--", lw=0.8, label=rf"slope $-p_2$, $p_2 = {slope:.3f}$ {err}")
    else:
        plotting.note(ax, "no panel regression: no calibration")
    ax.plot([], [], " ", label=rf"paper: $p_2 = {PAPER_P2_PANEL[0]}$ ± {PAPER_P2_PANEL[1]}")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=6)


def draw(root):
    """The figure from the catalog at ``root``."""
    pts, cal, origin = data.calibrated_points(root, NAME)
    p2 = float(cal["p2"]) if cal is not None else PAPER.p2
    fig, axes = plt.subplots(1, 3, figsize=(8.4, 2.5))
    labels = (r"$\mu_2$ (1)", rf"$\mu_2 \Theta^{{{plotting.exponent_text(p2)}}}$ (1)")
    for ax, var, label, tag in zip(axes[:2], ("mu2", "mu2_scaled"), labels, "AB"):
        plotting.scatter_panel(ax, pts, var, f"({tag})", label)
    axes[2].set_title("(C)", loc="left")
    if pts is not None:
        plotting.plot_master_curve(axes[1], pts, cal, "f2")
        plotting.legends(axes[0], axes[1], "upper left", "upper left")
        panel_plot(axes[2], pts, cal)
    else:
        plotting.note(axes[2], "no planar DEM fields in the catalog")
    plotting.calibration_note(fig, pts, origin)
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw)


if __name__ == "__main__":
    sys.exit(main())
