"""Figure 14: sigma_xy/P, sigma_xz/P and sigma_yz/P over the chute cross-section, DEM (left)
against the second-order solver (right), tan theta = 0.60.

Reads the catalog's chute ``dem_fields`` at 0.60 and the ``solver`` entry (second_order, 0.60);
the DEM field is cut to the solver's domain; one colour scale per row, symmetric, up to the 98th percentile of |value| (DEM noise in the
creeping zone would otherwise set it).  Skipped (no file,
exit 0) when the catalog has no solver entry.  Command:
``python fig14_shear_stress_ratios.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt
import numpy as np
import paths
from matplotlib.colors import TwoSlopeNorm

NAME = "fig14_shear_stress_ratios"
ANGLE = 0.60
FIELDS = (("sigma_xy", r"$\sigma_{xy}/P$"), ("sigma_xz", r"$\sigma_{xz}/P$"),
          ("sigma_yz", r"$\sigma_{yz}/P$"))


def main(argv=None) -> int:
    args = paths.parse_args(__doc__, argv)
    got = paths.solver_inputs(args.catalog, NAME)
    if got is None:
        return paths.skip(NAME, "the catalog has no solver entry yet")
    sols, dem = got
    paths.setup()
    s = sols.get(("second_order", ANGLE))
    d_full = paths.dem_angle(dem, ANGLE)
    fig, axes = plt.subplots(len(FIELDS), 2, figsize=(4.6, 6.2), squeeze=False)
    if s is None or d_full is None:
        what = [w for w, x in (("DEM fields", d_full), ("solver entry", s)) if x is None]
        for ax in axes.flat:
            ax.set_axis_off()
        paths.note(axes[0, 0], f"no {' or '.join(what)} at " + paths.angle_text(ANGLE))
        paths.save(fig, args.out, NAME)
        return 0
    d = paths.dem_on_solver_domain(d_full, s)
    for row, (name, text) in enumerate(FIELDS):
        parts = [(ds[name] / ds["P"]).transpose("y", "z") if name in ds else None for ds in (d, s)]
        finite = [paths.robust_limit(p.values) for p in parts if p is not None]
        vmax = max([v for v in finite if np.isfinite(v)] or [1.0]) or 1.0
        norm = TwoSlopeNorm(0.0, -vmax, vmax)
        m = None
        for col, (p, who) in enumerate(zip(parts, ("DEM", "second-order solver"))):
            ax = axes[row, col]
            ax.set_title(f"({'ABC'[row]}) {text}, {who}", loc="left", fontsize=6)
            ax.set(xlabel=paths.LABEL_Y, ylabel=paths.LABEL_Z)
            if p is None:
                paths.note(ax, f"{name} not in the {who} data")
                continue
            m = paths.mesh(ax, p, norm=norm)
            ax.set_aspect("equal")
        if m is not None:
            fig.colorbar(m, ax=axes[row, :], shrink=0.8, extend="both", label=text + " (1)")
    paths.missing_note(fig, paths.angle_text(ANGLE))
    paths.save(fig, args.out, NAME)
    return 0


if __name__ == "__main__":
    sys.exit(main())
