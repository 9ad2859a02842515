"""Figure 8: N1/P = (sigma_xx - sigma_zz)/P and N2/P = (sigma_zz - sigma_yy)/P against I (A, C)
and against |sigma_xz/sigma_zz| (B, D).

Reads the catalog's planar DEM fields.  Command:
``python fig08_normal_stress_differences.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import paths
import plotting

NAME = "fig08_normal_stress_differences"


def draw(root):
    """The figure from the catalog at ``root``."""
    pts = data.planar_points(root)
    fig, axes = plt.subplots(2, 2, figsize=(6.0, 4.6))
    rows = (("N1_over_P", r"$N_1/P = (\sigma_{xx} - \sigma_{zz})/P$ (1)"),
            ("N2_over_P", r"$N_2/P = (\sigma_{zz} - \sigma_{yy})/P$ (1)"))
    for r, (var, label) in enumerate(rows):
        for c, x in enumerate(("I", "stress_ratio")):
            ax = axes[r, c]
            if plotting.scatter_panel(ax, pts, var, f"({'ABCD'[2 * r + c]})", label, x=x):
                ax.axhline(0.0, color="0.5", lw=0.6, ls=":")
    if pts is not None:  # above the panels: inside (A) it covered the low-I points
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=5,
                   markerscale=2, frameon=False)
    plotting.missing_note(fig, plotting.planar_figure_missing(pts))
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw)


if __name__ == "__main__":
    sys.exit(main())
