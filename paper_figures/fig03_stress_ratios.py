"""Figure 3: normal stress ratios sigma_xx/sigma_zz and sigma_yy/sigma_zz against I.

Reads the catalog's planar DEM fields (pooled, cut as in Section 2.2.1); points coloured by
geometry.  Command: ``python fig03_stress_ratios.py --out out [--catalog ../catalog]``.
Cost: a few seconds (one pooled read of the planar fields).
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import paths
import plotting

NAME = "fig03_stress_ratios"


def draw(root):
    """The figure from the catalog at ``root``."""
    pts = data.planar_points(root)
    fig, axes = plt.subplots(1, 2, figsize=(6.4, 2.6))
    for ax, (var, label, tag) in zip(axes, (
            ("sigma_xx_over_sigma_zz", r"$\sigma_{xx}/\sigma_{zz}$ (1)", "A"),
            ("sigma_yy_over_sigma_zz", r"$\sigma_{yy}/\sigma_{zz}$ (1)", "B"))):
        if plotting.scatter_panel(ax, pts, var, f"({tag})", label):
            ax.axhline(1.0, color="0.5", lw=0.6, ls=":")
    if pts is not None:
        axes[0].legend(loc="upper left", markerscale=2)
    plotting.missing_note(fig, plotting.planar_figure_missing(pts))
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw)


if __name__ == "__main__":
    sys.exit(main())
