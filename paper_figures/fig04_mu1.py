"""Figure 4: mu1 = |sigma_xz|/P against I (A); mu1 Theta^(1/6) against I with the paper's f1
and ours (B).

Reads the catalog's planar DEM fields and its calibration entry (``granflow calibrate
--register`` makes one).  Command: ``python fig04_mu1.py --out out [--catalog DIR]``.
Cost: a few seconds.
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import paths
import plotting

from granflow.rheology.parameters import PAPER

NAME = "fig04_mu1"


def draw(root):
    """The figure from the catalog at ``root``."""
    pts, cal, origin = data.calibrated_points(root, NAME)
    fig, axes = plt.subplots(1, 2, figsize=(6.4, 2.6))
    p1 = float(cal["p1"]) if cal is not None else PAPER.p1
    labels = (r"$\mu_1 = |\sigma_{xz}|/P$ (1)", rf"$\mu_1 \Theta^{{{plotting.exponent_text(p1)}}}$ (1)")
    for ax, var, label, tag in zip(axes, ("mu1", "mu1_scaled"), labels, "AB"):
        plotting.scatter_panel(ax, pts, var, f"({tag})", label)
    if pts is not None:
        plotting.plot_master_curve(axes[1], pts, cal, "f1")
        plotting.legends(axes[0], axes[1], "upper left", "upper left")
    plotting.calibration_note(fig, pts, origin)
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw)


if __name__ == "__main__":
    sys.exit(main())
