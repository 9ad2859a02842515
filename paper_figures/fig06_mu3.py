"""Figure 6: mu3 = (sigma_xx - sigma_zz)/(4P) against I, every planar geometry (A) and without
the vertical and tilted chutes (B), with the paper's f3 and ours (fitted without the chutes).

Reads the catalog's planar DEM fields and its calibration entry.  Command:
``python fig06_mu3.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import paths
import plotting

from granflow.calibrate import CHUTES
from granflow.scenes.planar import GEOMETRIES

NAME = "fig06_mu3"


def draw(root):
    """The figure from the catalog at ``root``."""
    pts, cal, origin = data.calibrated_points(root, NAME)
    fig, axes = plt.subplots(1, 2, figsize=(6.4, 2.6), sharey=True)
    no_chutes = tuple(g for g in GEOMETRIES if g not in CHUTES)
    for ax, geos, tag, title in ((axes[0], GEOMETRIES, "A", "all planar flows"),
                                 (axes[1], no_chutes, "B", "without the chute flows")):
        if plotting.scatter_panel(ax, pts, "mu3", f"({tag}) {title}", geometries=geos):
            ax.axhline(0.0, color="0.5", lw=0.6, ls=":")
    axes[0].set_ylabel(r"$\mu_3 = (\sigma_{xx} - \sigma_{zz})/4P$ (1)")
    if pts is not None:
        plotting.plot_master_curve(axes[1], pts, cal, "f3")
        plotting.legends(axes[0], axes[1], "lower left", "lower left")
    plotting.calibration_note(fig, pts, origin)
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw)


if __name__ == "__main__":
    sys.exit(main())
