"""Supplementary figure S1 (not one of the paper's 14): transverse velocity (v_y, v_z) at the
four angles (columns) in DEM (top row) and in the solver's variants (rows): the second-order
model, mu2 = 0, mu3 = 0 and the first-order model (mu2 = mu3 = 0), the comparison the paper
defers to its Supplementary Material.

Reads the catalog's chute ``dem_fields`` and its ``solver`` entries (attributes
``variant``, ``angle_tan``); each title gives the variant's relative L2 error of (v_y, v_z) from
its ``dem_metrics``.  Skipped (no file, exit 0) when the catalog has no solver entry.  Command:
``python figS1_transverse_variants.py --out out [--catalog DIR]``.  Cost: a few seconds.
"""

from __future__ import annotations

import sys

import data
import matplotlib.pyplot as plt
import paths
import plotting
from fig11_transverse_velocity import transverse_panels

from granflow.solver.variants import GRANULAR_VARIANTS

NAME = "figS1_transverse_variants"


def draw(sols: dict, dem):
    """The figure from the solver entries ``sols`` and the DEM chute fields ``dem``."""
    angles = data.PAPER_ANGLES
    fig, axes = plt.subplots(len(GRANULAR_VARIANTS) + 1, len(angles), figsize=(7.4, 10.4),
                             squeeze=False)
    missing = transverse_panels(fig, axes, sols, dem,
                                [[(v, a) for v in GRANULAR_VARIANTS] for a in angles])
    plotting.list_note(fig, "not in the catalog: ", missing, "black: DEM; red: solver variants")
    return fig


def main(argv=None) -> int:
    return paths.run_figure(__doc__, argv, NAME, draw, inputs=data.solver_inputs)


if __name__ == "__main__":
    sys.exit(main())
