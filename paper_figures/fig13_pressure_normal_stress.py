"""Figure 13: P and |sigma_xx|, |sigma_yy|, |sigma_zz| minus a lithostatic reference
rho_bar G_z (H - z): DEM (left), the DEM smoothed with a Gaussian of 1 d (middle; the DEM's
creeping-zone stresses are dominated by frozen force-chain noise) and the second-order solver
(right), tan theta = 0.60.

The reference is fitted, as in the paper, to the raw DEM |sigma_yy| on the solver's domain
(least squares of a line in z; G_z = G cos theta with G = 1), so rho_bar and H are ours,
printed in the figure; one colour scale per row (the rows' ranges differ, as the paper's
sigma_yy row is narrower), symmetric, up to the 98th percentile of |value| of the smoothed DEM
and the solver (the raw DEM's noise saturates it); the solver panel's
title gives its rms difference to each DEM panel.  The smoothing (``data.smoothed``, REPORT.md's
smoothed metric) runs on the DEM's whole grid before the cut to the solver's domain.  Stresses
in rho_s G d.  Reads the catalog's chute ``dem_fields`` at 0.60 and the ``solver`` entry
(second_order, 0.60); skipped (no file, exit 0) when the catalog has no solver entry.
Command: ``python fig13_pressure_normal_stress.py --out out [--catalog DIR]``.  Cost: a few
seconds.
"""

from __future__ import annotations

import sys

import data
import numpy as np
import paths
import plotting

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


def draw(sols: dict, dem):
    """The figure from the solver entries ``sols`` and the DEM chute fields ``dem``."""
    fig, axes, pair = plotting.pair_figure(sols, dem, ANGLE, len(FIELDS), (6.6, 8.0), ncols=3)
    if pair is None:
        return fig
    d, s = pair
    whole = data.dem_angle(dem, ANGLE)
    smooth = data.dem_on_solver_domain(
        data.smoothed(whole, [n for n, _ in FIELDS if n in whole]), s)
    rho_bar, H = lithostatic(d, ANGLE)
    gz = np.cos(np.arctan(ANGLE))
    for row, (name, text) in enumerate(FIELDS):
        parts = []
        for ds in (d, smooth, s):
            if name not in ds:
                parts.append(None)
                continue
            ref = rho_bar * gz * (H - ds["z"])
            parts.append((magnitude(ds, name) - ref).transpose("y", "z"))
        plotting.dem_solver_row(fig, axes[row, :], name, parts,
                                f"({'ABCD'[row]}) {text}" + r"$ - \bar\rho G_z (H - z)$",
                                r"stress ($\rho_s G d$)",
                                who=("DEM", f"DEM, Gaussian {data.SMOOTHING_WIDTH:g} d",
                                     "second-order solver"), scale_from=(1, 2))
    plotting.missing_note(fig, plotting.angle_text(ANGLE) + rf"; reference fitted to DEM $|\sigma_{{yy}}|$: "
                       rf"$\bar\rho = {rho_bar:.3f}\rho_s$, $H = {H:.2f}d$")
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw, inputs=data.solver_inputs)


if __name__ == "__main__":
    sys.exit(main())
