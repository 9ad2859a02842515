"""Figure 13: P and |sigma_xx|, |sigma_yy|, |sigma_zz| minus a lithostatic reference
rho_bar G_z (H - z), DEM (left) against the second-order solver (right), tan theta = 0.60.

The reference is fitted, as in the paper, to the DEM |sigma_yy| on the solver's domain (least
squares of a line in z; G_z = G cos theta with G = 1), so rho_bar and H are ours, printed in the
figure; one colour scale per row, symmetric, up to the 98th percentile of |value|.  Stresses
in rho_s G d.  Reads the catalog's chute ``dem_fields`` at 0.60 and the ``solver`` entry
(second_order, 0.60); skipped (no file, exit 0) when the catalog has no solver entry.
Command: ``python fig13_pressure_normal_stress.py --out out [--catalog DIR]``.  Cost: a few
seconds.
"""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt
import numpy as np
import paths
from matplotlib.colors import TwoSlopeNorm

NAME = "fig13_pressure_normal_stress"
ANGLE = 0.60
FIELDS = (("P", r"$P$"), ("sigma_xx", r"$|\sigma_{xx}|$"), ("sigma_yy", r"$|\sigma_{yy}|$"),
          ("sigma_zz", r"$|\sigma_{zz}|$"))


def lithostatic(d, angle: float):
    """``(rho_bar, H)`` of the line ``rho_bar G cos(theta) (H - z)`` fitted to DEM |sigma_yy|."""
    f = np.abs(d["sigma_yy"].transpose("y", "z").values)
    Z = np.broadcast_to(d["z"].values[None, :], f.shape)
    ok = np.isfinite(f)
    if "phi" in d:
        ok &= d["phi"].transpose("y", "z").values > 0.2
    if ok.sum() < 2:
        return np.nan, np.nan
    slope, intercept = np.polyfit(Z[ok], f[ok], 1)
    gz = np.cos(np.arctan(angle))
    return -slope / gz, intercept / -slope


def magnitude(ds, name):
    return ds[name] if name == "P" else np.abs(ds[name])


def main(argv=None) -> int:
    args = paths.parse_args(__doc__, argv)
    got = paths.solver_inputs(args.catalog, NAME)
    if got is None:
        return paths.skip(NAME, "the catalog has no solver entry yet")
    sols, dem = got
    paths.setup()
    s = sols.get(("second_order", ANGLE))
    d_full = paths.dem_angle(dem, ANGLE)
    fig, axes = plt.subplots(len(FIELDS), 2, figsize=(4.6, 8.0), squeeze=False)
    if s is None or d_full is None:
        what = [w for w, x in (("DEM fields", d_full), ("solver entry", s)) if x is None]
        for ax in axes.flat:
            ax.set_axis_off()
        paths.note(axes[0, 0], f"no {' or '.join(what)} at " + paths.angle_text(ANGLE))
        paths.save(fig, args.out, NAME)
        return 0
    d = paths.dem_on_solver_domain(d_full, s)
    rho_bar, H = lithostatic(d, ANGLE)
    gz = np.cos(np.arctan(ANGLE))
    for row, (name, text) in enumerate(FIELDS):
        parts = []
        for ds in (d, s):
            if name not in ds:
                parts.append(None)
                continue
            ref = rho_bar * gz * (H - ds["z"])
            parts.append((magnitude(ds, name) - ref).transpose("y", "z"))
        finite = [paths.robust_limit(p.values) for p in parts if p is not None]
        vmax = max([v for v in finite if np.isfinite(v)] or [1.0]) or 1.0
        norm = TwoSlopeNorm(0.0, -vmax, vmax)
        m = None
        for col, (p, who) in enumerate(zip(parts, ("DEM", "second-order solver"))):
            ax = axes[row, col]
            ax.set_title(f"({'ABCD'[row]}) {text}" + r"$ - \bar\rho G_z (H - z)$" + f", {who}",
                         loc="left", fontsize=6)
            ax.set(xlabel=paths.LABEL_Y, ylabel=paths.LABEL_Z)
            if p is None:
                paths.note(ax, f"{name} not in the {who} data")
                continue
            m = paths.mesh(ax, p, norm=norm)
            ax.set_aspect("equal")
        if m is not None:
            fig.colorbar(m, ax=axes[row, :], shrink=0.8, extend="both", label=r"stress ($\rho_s G d$)")
    paths.missing_note(fig, paths.angle_text(ANGLE) + rf"; reference fitted to DEM $|\sigma_{{yy}}|$: "
                       rf"$\bar\rho = {rho_bar:.3f}\rho_s$, $H = {H:.2f}d$")
    paths.save(fig, args.out, NAME)
    return 0


if __name__ == "__main__":
    sys.exit(main())
