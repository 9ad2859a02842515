"""Figure 7: Theta_xx - Theta_yy against I (A); -mu3 + 0.4 (Theta_xx - Theta_yy)^(1/6) against I
(Eq. 20) with our straight-line fit f3A (B; the paper gives no formula for it).

Reads the catalog's planar DEM fields and its calibration entry.  Points with
Theta_xx <= Theta_yy have no real power and are left out of (B).  Command:
``python fig07_theta_anisotropy.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import json
import sys

import matplotlib.pyplot as plt
import numpy as np
import paths

NAME = "fig07_theta_anisotropy"


def main(argv=None) -> int:
    args = paths.parse_args(__doc__, argv)
    paths.setup()
    cal, origin = paths.calibration(args.catalog, NAME)
    pts = paths.planar_points(args.catalog, cal)
    settings = json.loads(cal.attrs.get("settings", "{}")) if cal is not None else {}
    w, q = settings.get("eq20_weight", 0.4), settings.get("theta_power", 1.0 / 6.0)
    fig, axes = plt.subplots(1, 2, figsize=(6.4, 2.6))
    labels = (r"$\Theta_{xx} - \Theta_{yy}$ (1)",
              rf"$-\mu_3 + {w:g}\,(\Theta_{{xx}} - \Theta_{{yy}})^{{{paths.exponent_text(q)}}}$ (1)")
    for ax, var, label, tag in zip(axes, ("Theta_xx_minus_yy", "f3A_data"), labels, "AB"):
        ax.set(xscale="log", xlabel=paths.LABEL_I, ylabel=label)
        ax.set_title(f"({tag})", loc="left")
        if pts is None:
            paths.note(ax, "no planar DEM fields in the catalog")
            continue
        paths.scatter_by_geometry(ax, pts, "I", var)
    axes[0].set_yscale("log")
    if pts is not None:
        ours = paths.curve(cal, "f3A")
        if ours is not None:
            I = paths.i_grid(pts)
            c = np.asarray(cal["f3A_coefficient"])
            axes[1].plot(I, ours(I), color="k", lw=1.0,
                         label=rf"granflow fit ${c[0]:.3g} {c[1]:+.3g}\,I$")
        axes[0].legend(loc="lower right", markerscale=2)
        paths.legend_lines(axes[1], loc="upper left")
        dropped = int((~np.isfinite(pts["f3A_data"].values)).sum())
        if dropped:
            axes[1].text(0.98, 0.02, rf"{dropped} points with $\Theta_{{xx}} \leq \Theta_{{yy}}$ left out",
                         transform=axes[1].transAxes, ha="right", va="bottom", fontsize=6)
    note = paths.planar_figure_missing(pts)
    paths.missing_note(fig, "; ".join(t for t in (note, f"calibration: {origin}") if t))
    paths.save(fig, args.out, NAME)
    return 0


if __name__ == "__main__":
    sys.exit(main())
