"""Figure 8: N1/P = (sigma_xx - sigma_zz)/P and N2/P = (sigma_zz - sigma_yy)/P against I (A, C)
and against |sigma_xz/sigma_zz| (B, D).

Reads the catalog's planar DEM fields.  Command:
``python fig08_normal_stress_differences.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt
import paths

NAME = "fig08_normal_stress_differences"


def main(argv=None) -> int:
    args = paths.parse_args(__doc__, argv)
    paths.setup()
    pts = paths.planar_points(args.catalog)
    fig, axes = plt.subplots(2, 2, figsize=(6.0, 4.6))
    rows = (("N1_over_P", r"$N_1/P = (\sigma_{xx} - \sigma_{zz})/P$ (1)"),
            ("N2_over_P", r"$N_2/P = (\sigma_{zz} - \sigma_{yy})/P$ (1)"))
    for r, (var, label) in enumerate(rows):
        for c, (x, xlabel, xscale) in enumerate((("I", paths.LABEL_I, "log"),
                                                 ("stress_ratio", paths.LABEL_RATIO, "linear"))):
            ax = axes[r, c]
            ax.set(xscale=xscale, xlabel=xlabel, ylabel=label)
            ax.set_title(f"({'ABCD'[2 * r + c]})", loc="left")
            if pts is None:
                paths.note(ax, "no planar DEM fields in the catalog")
                continue
            paths.scatter_by_geometry(ax, pts, x, var)
            ax.axhline(0.0, color="0.5", lw=0.6, ls=":")
    if pts is not None:
        axes[0, 0].legend(loc="lower left", markerscale=2)
    paths.missing_note(fig, paths.planar_figure_missing(pts))
    paths.save(fig, args.out, NAME)
    return 0


if __name__ == "__main__":
    sys.exit(main())
