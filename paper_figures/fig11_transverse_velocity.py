"""Figure 11: transverse velocity (v_y, v_z) over the chute cross-section, DEM (top row) against
the second-order solver (bottom row), for the four angles.

Reads the catalog's chute ``dem_fields`` and its ``solver`` entries of variant ``second_order``
(attributes ``variant`` and ``angle_tan``); the DEM field is cut to the solver's domain
(0 <= y <= 10 d, z_min <= z <= z_max).  Arrows 1 d apart in DEM and solver alike; those of
one column share a scale, set by the DEM: its 95th-percentile speed is 1 d long (the arrow key,
in sqrt(G d)); the title gives the solver's relative L2 error of (v_y, v_z) from its
``dem_metrics``.
Skipped (no file, exit 0) when the catalog has no solver entry.  Command:
``python fig11_transverse_velocity.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import numpy as np
import paths
import plotting

NAME = "fig11_transverse_velocity"


#: Spacing of the arrows, DEM and solver alike (d).
ARROW_SPACING = 1.0


def arrow_step(ds) -> int:
    """Every how many grid points an arrow is drawn, so that arrows are ARROW_SPACING apart."""
    if ds.sizes["y"] < 2:
        return 1
    return max(1, round(ARROW_SPACING / float(np.diff(ds["y"].values[:2])[0])))


def transverse_panels(fig, axes, sols: dict, dem, keys) -> list[str]:
    """DEM on ``axes[0]``, the solutions of ``keys`` (variant, angle) on ``axes[1:]`` per column;
    panels lettered row by row."""
    missing = []
    ncol = len(keys)

    def tag(row, col):
        return "(" + chr(ord("A") + row * ncol + col) + ")"

    for col, key_list in enumerate(keys):
        angle = key_list[0][1]
        present = [sols.get(k) for k in key_list]
        ref = next((s for s in present if s is not None), None)
        d = data.dem_for_solver(dem, angle, ref)
        # one arrow scale per column, set by the DEM (the reference) where present: its 95th
        # percentile speed is drawn 1 d long, so an outlier does not shrink every other arrow
        base = d if d is not None else ref
        speed = np.hypot(base["v_y"].values, base["v_z"].values) if base is not None else np.array([])
        speed = speed[np.isfinite(speed)]
        vref = float(np.percentile(speed, 95)) if speed.size else 0.0
        vref = vref if vref > 0 else 1.0
        scale = vref  # speed per d of arrow length
        ax = axes[0][col]
        ax.set_title(f"{tag(0, col)} DEM, " + plotting.angle_text(angle), loc="left", fontsize=7)
        if d is None:
            missing.append(f"DEM at {angle:.2f}")
            plotting.note(ax, "no DEM fields at this angle")
            ax.set_axis_off()
        else:
            q = plotting.quiver(ax, d["y"].values, d["z"].values, d["v_y"].values, d["v_z"].values,
                                scale, "k", arrow_step(d))
            # inside the panel, over the slow creeping zone, clear of the title
            ax.quiverkey(q, 0.55, 0.06, vref, rf"${vref:.2g}\sqrt{{Gd}}$", labelpos="E",
                         coordinates="axes", fontproperties={"size": 6})
        for row, (k, s) in enumerate(zip(key_list, present), start=1):
            ax = axes[row][col]
            label = f"{tag(row, col)} " + plotting.VARIANT_LABELS.get(k[0], k[0])
            if s is None:
                missing.append(f"{k[0]} at {angle:.2f}")
                plotting.note(ax, "no solver entry")
                ax.set_axis_off()
                ax.set_title(label, loc="left", fontsize=7)
                continue
            err = data.metrics(s).get("transverse_rel_l2")
            tail = f"\nrel. L2 error {err:.2f}" if err is not None else ""
            ax.set_title(f"{label}{tail}", loc="left", fontsize=6)
            plotting.quiver(ax, s["y"].values, s["z"].values, s["v_y"].transpose("y", "z").values,
                            s["v_z"].transpose("y", "z").values, scale, "tab:red", arrow_step(s))
        for row in range(len(axes)):
            ax = axes[row][col]
            ax.set(xlabel=plotting.LABEL_Y, ylabel=plotting.LABEL_Z)
            lim = ref if ref is not None else d
            if lim is not None:
                ax.set_xlim(float(lim["y"].min()) - 0.5, float(lim["y"].max()) + 0.5)
                ax.set_ylim(float(lim["z"].min()) - 0.5, float(lim["z"].max()) + 0.5)
            ax.set_aspect("equal")
    return missing


def draw(sols: dict, dem):
    """The figure from the solver entries ``sols`` and the DEM chute fields ``dem``."""
    angles = data.PAPER_ANGLES
    fig, axes = plt.subplots(2, len(angles), figsize=(7.4, 4.6), squeeze=False)
    missing = transverse_panels(fig, axes, sols, dem, [[("second_order", a)] for a in angles])
    plotting.list_note(fig, "not in the catalog: ", missing, "black: DEM; red: second-order solver")
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw, inputs=data.solver_inputs)


if __name__ == "__main__":
    sys.exit(main())
