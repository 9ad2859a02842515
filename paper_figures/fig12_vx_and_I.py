"""Figure 12: contours of v_x/sqrt(G d) (A-D) and log10 I (E-H) over the chute cross-section,
DEM (black dashed) against the second-order solver (red), for the four angles; centre-plane
(y = 0) profiles of v_x (I) and I (J), DEM squares and solver lines: with granflow's own
calibration (solid, the result; also the contours) and with the paper's f1, f2, f3 (dotted, the
reference).

Reads the catalog's chute ``dem_fields`` and ``solver`` entries of variant ``second_order``;
the DEM field is cut to the solver's domain and drawn only where it is resolved (standard error
at most NOISE_RATIO = 0.3 of the value; the creeping zone's I is mostly noise), so that noise is
not drawn as structure.  Contour levels are every half decade over the DEM range.  Skipped (no
file, exit 0) when the catalog has no solver entry.  Command:
``python fig12_vx_and_I.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import numpy as np
import paths
import plotting

from granflow.solver.metrics import NOISE_RATIO

NAME = "fig12_vx_and_I"


def log_levels(values) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    if v.size == 0:
        return np.array([])
    lo, hi = np.floor(2 * np.log10(v.min())) / 2, np.ceil(2 * np.log10(v.max())) / 2
    return np.arange(lo, hi + 0.25, 0.5)


def contour_pair(ax, d, s, var: str) -> None:
    levels = log_levels(np.concatenate([ds[var].values.ravel() for ds in (d, s) if ds is not None]))
    if levels.size < 1:
        return
    for ds, style in ((d, {"colors": "k", "linestyles": "--", "linewidths": 0.7}),
                      (s, {"colors": "tab:red", "linestyles": "-", "linewidths": 0.8})):
        if ds is None:
            continue
        f = ds[var].transpose("y", "z")
        if "phi" in ds:  # DEM: blank outside the material and where noise dominates the field
            f = f.where(ds["phi"].transpose("y", "z") > 0.2)
            if f"{var}_se" in ds:
                f = f.where(ds[f"{var}_se"].transpose("y", "z") <= NOISE_RATIO * np.abs(f))
        val = np.log10(np.where(f.values > 0, f.values, np.nan))
        if np.isfinite(val).sum() > 3:
            cs = ax.contour(f["y"].values, f["z"].values, val.T, levels=levels, **style)
            if ds is s:
                ax.clabel(cs, fontsize=6, fmt="%.1f", inline_spacing=2)


def draw(sols: dict, dem, paper: dict | None = None):
    """The figure from the solver entries ``sols`` (own calibration), the DEM chute fields
    ``dem`` and, for the profiles, the solver entries with the paper's parameters ``paper``."""
    angles = data.PAPER_ANGLES
    colours = plotting.angle_colours(angles)
    fig = plt.figure(figsize=(7.4, 7.4))
    grid = fig.add_gridspec(3, 4)
    missing = []
    prof_v = fig.add_subplot(grid[2, 0:2])
    prof_i = fig.add_subplot(grid[2, 2:4])
    for col, a in enumerate(angles):
        s = sols.get(("second_order", a))
        d = data.dem_for_solver(dem, a, s)
        if s is None:
            missing.append(f"solver at {a:.2f}")
        if d is None:
            missing.append(f"DEM at {a:.2f}")
        for row, (var, text) in enumerate((("v_x", r"$\log_{10}(v_x/\sqrt{Gd})$"),
                                           ("I", r"$\log_{10} I$"))):
            ax = fig.add_subplot(grid[row, col])
            ax.set_title(f"({'ABCDEFGH'[4 * row + col]}) {text}, " + plotting.angle_text(a),
                         loc="left", fontsize=6)
            ax.set(xlabel=plotting.LABEL_Y, ylabel=plotting.LABEL_Z)
            if s is None and d is None:
                plotting.note(ax, "no data at this angle")
                ax.set_axis_off()
                continue
            contour_pair(ax, d, s, var)
            lim = s if s is not None else d
            ax.set_xlim(float(lim["y"].min()), float(lim["y"].max()))
            ax.set_ylim(float(lim["z"].min()), float(lim["z"].max()))
            ax.set_aspect("equal")
        for ax, var in ((prof_v, "v_x"), (prof_i, "I")):
            if d is not None:
                c = d.sel(y=0.0, method="nearest")
                ok = c[var].values > 0
                ax.plot(c["z"].values[ok], c[var].values[ok], "s", ms=2.5, mfc="none",
                        color=colours[a])
            for sol, style, label in ((s, "-", plotting.angle_text(a)),
                                      ((paper or {}).get(("second_order", a)), ":", None)):
                if sol is not None:
                    c = sol.isel(y=int(np.argmin(np.abs(sol["y"].values))))
                    ax.plot(c["z"].values, c[var].values, style, color=colours[a], label=label)
    prof_v.set(yscale="log", xlabel=plotting.LABEL_Z, ylabel=r"$v_x/\sqrt{Gd}$ at $y = 0$ (1)")
    prof_i.set(yscale="log", xlabel=plotting.LABEL_Z, ylabel=r"inertial number $I$ at $y = 0$ (1)")
    prof_v.set_title("(I) squares: DEM; solver with our calibration (solid), the paper's "
                     "f1-f3 (dotted)", loc="left", fontsize=6)
    prof_i.set_title("(J)", loc="left", fontsize=6)
    prof_v.legend(loc="lower right")
    plotting.list_note(fig, "not in the catalog: ", missing,
                     "black dashed: DEM; red: second-order solver")
    return fig


def inputs(root):
    """The solver figures' inputs and the paper-parameter solver entries."""
    return (*data.solver_inputs(root), data.solver_entries(root, "paper"))


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw, inputs=inputs)


if __name__ == "__main__":
    sys.exit(main())
