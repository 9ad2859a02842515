"""Theta closure (issue #18): Theta (A-D) and v_x (E-H) on the chute's centre plane (y = 0)
against the height, per angle: DEM (squares), the second-order solver with Theta and phi
predicted by the energy closure fitted on the planar runs (red, solid) and the DEM-Theta
baseline, which takes DEM Theta and phi (black, dashed; its Theta is DEM's, sampled on the
cells).

Reads the catalog's chute ``dem_fields`` and the ``solver`` entries of variant
``second_order`` with the catalog's calibration: ``theta_source`` ``closure`` (``granflow solve
--theta closure --register``) and the baseline; DEM v_x is drawn where it is resolved (standard
error at most NOISE_RATIO = 0.3 of the value).  An angle without an entry is named at the
bottom.  Command: ``python fig_theta_closure.py --out out [--catalog DIR]``.  Cost: a few
seconds.
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import numpy as np
import paths
import plotting

from granflow.solver.metrics import NOISE_RATIO

NAME = "fig_theta_closure"


def _centre(sol):
    """The entry's first cell column (the one next to y = 0) and its heights."""
    c = sol.isel(y=int(np.argmin(np.abs(sol["y"].values))))
    return c["z"].values, c


def draw(closure: dict, baseline: dict, dem):
    """The figure from the Theta-closure entries ``closure``, the baseline entries
    ``baseline`` (both by ``(variant, tan theta)``) and the DEM chute fields ``dem``."""
    angles = data.PAPER_ANGLES
    fig, axes = plt.subplots(2, len(angles), figsize=(7.4, 4.2), squeeze=False)
    missing = []
    for col, a in enumerate(angles):
        c, b = closure.get(("second_order", a)), baseline.get(("second_order", a))
        d = data.dem_for_solver(dem, a, c if c is not None else b)
        missing += [f"{what} at {a:.2f}" for what, x in (("Theta closure", c), ("baseline", b),
                                                         ("DEM", d)) if x is None]
        for row, (var, label) in enumerate((("Theta", r"$\Theta$ at $y = 0$ (1)"),
                                            ("v_x", r"$v_x/\sqrt{Gd}$ at $y = 0$ (1)"))):
            ax = axes[row, col]
            ax.set_title(f"({'ABCDEFGH'[4 * row + col]}) " + plotting.angle_text(a), loc="left",
                         fontsize=6)
            ax.set(xlabel=plotting.LABEL_Z, ylabel=label if col == 0 else None, yscale="log")
            if d is not None and var in d:
                e = d.sel(y=0.0, method="nearest")
                f, keep = e[var].values, e["phi"].values > 0.2
                if f"{var}_se" in e:
                    keep &= e[f"{var}_se"].values <= NOISE_RATIO * np.abs(f)
                keep &= f > 0
                ax.plot(e["z"].values[keep], f[keep], "s", ms=2.0, mfc="none", color="0.3",
                        label="DEM")
            for sol, style, colour, text in ((b, "--", "k", "DEM Theta, phi (baseline)"),
                                             (c, "-", "tab:red", "Theta closure")):
                if sol is not None and var in sol:
                    z, line = _centre(sol)
                    ax.plot(z, line[var].values, style, color=colour, lw=0.9, label=text)
            if d is None and c is None and b is None:
                plotting.note(ax, "no data at this angle")
    axes[0, 0].legend(loc="best", fontsize=5)
    plotting.list_note(fig, "not in the catalog: ", missing)
    return fig


def inputs(root):
    """The Theta-closure and baseline solver entries (calibration) and the DEM chute fields."""
    dem, _ = data.chute(root)
    if dem is None:
        raise paths.Skip("the catalog has no chute fields")
    return (data.solver_entries(root, "calibration", theta="closure"),
            data.solver_entries(root, "calibration"), dem)


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw, inputs=inputs)


if __name__ == "__main__":
    sys.exit(main())
