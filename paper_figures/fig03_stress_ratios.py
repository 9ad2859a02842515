"""Figure 3: normal stress ratios sigma_xx/sigma_zz and sigma_yy/sigma_zz against I.

Reads the catalog's planar DEM fields (pooled, cut as in Section 2.2.1); points coloured by
geometry.  Command: ``python fig03_stress_ratios.py --out out [--catalog ../catalog]``.
Cost: a few seconds (one pooled read of the planar fields).
"""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt
import paths

NAME = "fig03_stress_ratios"


def main(argv=None) -> int:
    args = paths.parse_args(__doc__, argv)
    paths.setup()
    pts = paths.planar_points(args.catalog)
    fig, axes = plt.subplots(1, 2, figsize=(6.4, 2.6))
    for ax, (var, label, tag) in zip(axes, (
            ("sigma_xx_over_sigma_zz", r"$\sigma_{xx}/\sigma_{zz}$ (1)", "A"),
            ("sigma_yy_over_sigma_zz", r"$\sigma_{yy}/\sigma_{zz}$ (1)", "B"))):
        ax.set(xscale="log", xlabel=paths.LABEL_I, ylabel=label)
        ax.set_title(f"({tag})", loc="left")
        if pts is None:
            paths.note(ax, "no planar DEM fields in the catalog")
            continue
        paths.scatter_by_geometry(ax, pts, "I", var)
        ax.axhline(1.0, color="0.5", lw=0.6, ls=":")
    if pts is not None:
        axes[0].legend(loc="upper left", markerscale=2)
    paths.missing_note(fig, paths.planar_figure_missing(pts))
    paths.save(fig, args.out, NAME)
    return 0


if __name__ == "__main__":
    sys.exit(main())
