"""Figure 7: Theta_xx - Theta_yy against I (A); -mu3 + 0.4 (Theta_xx - Theta_yy)^(1/6) against I
(Eq. 20) with our straight-line fit f3A (B; the paper gives no formula for it).

Reads the catalog's planar DEM fields and its calibration entry.  Points with
Theta_xx <= Theta_yy have no real power and are left out of (B).  Command:
``python fig07_theta_anisotropy.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import numpy as np
import paths
import plotting

NAME = "fig07_theta_anisotropy"


def draw(root):
    """The figure from the catalog at ``root``."""
    pts, cal, origin = data.calibrated_points(root, NAME)
    settings = data.calibration_settings(cal)
    w, q = settings.get("eq20_weight", 0.4), settings.get("theta_power", 1.0 / 6.0)
    fig, axes = plt.subplots(1, 2, figsize=(6.4, 2.6))
    labels = (r"$\Theta_{xx} - \Theta_{yy}$ (1)",
              rf"$-\mu_3 + {w:g}\,(\Theta_{{xx}} - \Theta_{{yy}})^{{{plotting.exponent_text(q)}}}$ (1)")
    for ax, var, label, tag in zip(axes, ("Theta_xx_minus_yy", "f3A_data"), labels, "AB"):
        plotting.scatter_panel(ax, pts, var, f"({tag})", label)
    axes[0].set_yscale("log")
    if pts is not None:
        ours = data.curve(cal, "f3A")
        if ours is not None:
            I = data.i_grid(pts)
            c = np.asarray(cal["f3A_coefficient"])
            axes[1].plot(I, ours(I), color="k", lw=1.0,
                         label=rf"granflow fit ${c[0]:.3g} {c[1]:+.3g}\,I$")
        plotting.legends(axes[0], axes[1], "lower right", "upper left")
        plotting.note_dropped(axes[1], pts, "f3A_data")
    plotting.calibration_note(fig, pts, origin)
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw)


if __name__ == "__main__":
    sys.exit(main())
