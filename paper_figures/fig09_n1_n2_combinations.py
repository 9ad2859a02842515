"""Figure 9: (N1 + N2)/P and (N1 - N2)/P against I (A, C) and |sigma_xz/sigma_zz| (B, D);
(N1 - N2)/P - 1.6 (Theta_xx - Theta_yy)^(1/6) against I (E).

Reads the catalog's planar DEM fields (and the calibration's settings for the 1.6 and 1/6 of E,
the paper's values by default).  Command:
``python fig09_n1_n2_combinations.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import paths
import plotting

NAME = "fig09_n1_n2_combinations"


def draw(root):
    """The figure from the catalog at ``root``."""
    pts, cal, _origin = data.calibrated_points(root, NAME)
    settings = data.calibration_settings(cal)
    w, q = settings.get("fig9e_weight", 1.6), settings.get("theta_power", 1.0 / 6.0)
    fig = plt.figure(figsize=(6.0, 6.6))
    grid = fig.add_gridspec(3, 2)
    axes = [fig.add_subplot(grid[i // 2, i % 2]) for i in range(4)] + [fig.add_subplot(grid[2, 0])]
    rows = (("N1_plus_N2_over_P", r"$(N_1 + N_2)/P$ (1)"), ("N1_minus_N2_over_P", r"$(N_1 - N_2)/P$ (1)"))
    panels = [(var, label, x) for var, label in rows for x in ("I", "stress_ratio")]
    panels.append(("N1_minus_N2_corrected",
                   rf"$(N_1 - N_2)/P - {w:g}\,(\Theta_{{xx}} - \Theta_{{yy}})^{{{plotting.exponent_text(q)}}}$ (1)",
                   "I"))
    for k, (ax, (var, label, x)) in enumerate(zip(axes, panels)):
        plotting.scatter_panel(ax, pts, var, f"({'ABCDE'[k]})", label, x=x)
    if pts is not None:
        axes[0].legend(loc="lower left", markerscale=2)
        plotting.note_dropped(axes[4], pts, "N1_minus_N2_corrected")
    plotting.missing_note(fig, plotting.planar_figure_missing(pts))
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw)


if __name__ == "__main__":
    sys.exit(main())
