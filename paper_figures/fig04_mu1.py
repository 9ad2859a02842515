"""Figure 4: mu1 = |sigma_xz|/P against I (A); mu1 Theta^(1/6) against I with the paper's f1
and ours (B).

Reads the catalog's planar DEM fields and its calibration entry (or calibrates the planar
fields when the catalog has none).  Command: ``python fig04_mu1.py --out out [--catalog DIR]``.
Cost: a few seconds with a calibration entry; add about a minute to calibrate without one.
"""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt
import paths

from granflow.rheology.parameters import PAPER

NAME = "fig04_mu1"


def main(argv=None) -> int:
    args = paths.parse_args(__doc__, argv)
    paths.setup()
    cal, origin = paths.calibration(args.catalog, NAME)
    pts = paths.planar_points(args.catalog, cal)
    fig, axes = plt.subplots(1, 2, figsize=(6.4, 2.6))
    p1 = float(cal["p1"]) if cal is not None else PAPER.p1
    labels = (r"$\mu_1 = |\sigma_{xz}|/P$ (1)", rf"$\mu_1 \Theta^{{{paths.exponent_text(p1)}}}$ (1)")
    for ax, var, label, tag in zip(axes, ("mu1", "mu1_scaled"), labels, "AB"):
        ax.set(xscale="log", xlabel=paths.LABEL_I, ylabel=label)
        ax.set_title(f"({tag})", loc="left")
        if pts is None:
            paths.note(ax, "no planar DEM fields in the catalog")
            continue
        paths.scatter_by_geometry(ax, pts, "I", var)
    if pts is not None:
        I = paths.i_grid(pts)
        axes[1].plot(I, PAPER.f1(I), "k--", label=r"$f_1$, Kim & Kamrin 2023")
        ours = paths.curve(cal, "f1")
        if ours is not None:
            axes[1].plot(I, ours(I), color="k", lw=1.0, label=paths.fit_label(cal, r"$f_1$"))
        axes[0].legend(loc="upper left", markerscale=2)
        paths.legend_lines(axes[1], loc="upper left")
    note = paths.planar_figure_missing(pts)
    paths.missing_note(fig, "; ".join(t for t in (note, f"calibration: {origin}") if t))
    paths.save(fig, args.out, NAME)
    return 0


if __name__ == "__main__":
    sys.exit(main())
