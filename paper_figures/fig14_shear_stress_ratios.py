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

import data
import paths
import plotting

NAME = "fig14_shear_stress_ratios"
ANGLE = 0.60
FIELDS = (("sigma_xy", r"$\sigma_{xy}/P$"), ("sigma_xz", r"$\sigma_{xz}/P$"),
          ("sigma_yz", r"$\sigma_{yz}/P$"))


def draw(sols: dict, dem):
    """The figure from the solver entries ``sols`` and the DEM chute fields ``dem``."""
    fig, axes, pair = plotting.pair_figure(sols, dem, ANGLE, len(FIELDS), (4.6, 6.2))
    if pair is None:
        return fig
    d, s = pair
    for row, (name, text) in enumerate(FIELDS):
        parts = [(ds[name] / ds["P"]).transpose("y", "z") if name in ds else None for ds in (d, s)]
        plotting.dem_solver_row(fig, axes[row, :], name, parts, f"({'ABC'[row]}) {text}",
                              text + " (1)")
    plotting.missing_note(fig, plotting.angle_text(ANGLE))
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw, inputs=data.solver_inputs)


if __name__ == "__main__":
    sys.exit(main())
