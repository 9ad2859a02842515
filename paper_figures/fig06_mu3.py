"""Figure 6: mu3 = (sigma_xx - sigma_zz)/(4P) against I, every planar geometry (A) and without
the vertical and tilted chutes (B), with the paper's f3 and ours (fitted without the chutes).

Reads the catalog's planar DEM fields and its calibration entry.  Command:
``python fig06_mu3.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt
import paths

from granflow.calibrate import CHUTES
from granflow.rheology.parameters import PAPER

NAME = "fig06_mu3"


def main(argv=None) -> int:
    args = paths.parse_args(__doc__, argv)
    paths.setup()
    cal, origin = paths.calibration(args.catalog, NAME)
    pts = paths.planar_points(args.catalog, cal)
    fig, axes = plt.subplots(1, 2, figsize=(6.4, 2.6), sharey=True)
    no_chutes = tuple(g for g in paths.GEOMETRIES if g not in CHUTES)
    for ax, geos, tag, title in ((axes[0], paths.GEOMETRIES, "A", "all planar flows"),
                                 (axes[1], no_chutes, "B", "without the chute flows")):
        ax.set(xscale="log", xlabel=paths.LABEL_I)
        ax.set_title(f"({tag}) {title}", loc="left")
        if pts is None:
            paths.note(ax, "no planar DEM fields in the catalog")
            continue
        paths.scatter_by_geometry(ax, pts, "I", "mu3", geometries=geos)
        ax.axhline(0.0, color="0.5", lw=0.6, ls=":")
    axes[0].set_ylabel(r"$\mu_3 = (\sigma_{xx} - \sigma_{zz})/4P$ (1)")
    if pts is not None:
        I = paths.i_grid(pts)
        axes[1].plot(I, PAPER.f3(I), "k--", label=r"$f_3$, Kim & Kamrin 2023")
        ours = paths.curve(cal, "f3")
        if ours is not None:
            axes[1].plot(I, ours(I), color="k", lw=1.0, label=paths.fit_label(cal, r"$f_3$"))
        axes[0].legend(loc="lower left", markerscale=2)
        paths.legend_lines(axes[1], loc="lower left")
    note = paths.planar_figure_missing(pts)
    paths.missing_note(fig, "; ".join(t for t in (note, f"calibration: {origin}") if t))
    paths.save(fig, args.out, NAME)
    return 0


if __name__ == "__main__":
    sys.exit(main())
