"""Calibration of the second-order model from planar shear data (Section 2.3).

Pipeline: :func:`pool_planar` stacks the runs' profiles along ``point``; :func:`apply_cuts` keeps
the points that pass Section 2.2.1's cuts; :func:`calibrate` fits the exponents (panel method and
a global fit), the master curves with bootstrap-over-runs errors and bins the data behind
Figures 3-9; :func:`comparison_table` sets the result beside the paper's values.
"""

from typing import TYPE_CHECKING

from granflow._lazy import lazy_exports

#: Public names by defining module, imported on first use.
_EXPORTS = {
    "granflow.calibrate.compare": ("comparison_table",),
    "granflow.calibrate.cuts": ("apply_cuts",),
    "granflow.calibrate.exponents": ("PANEL_I_STAR", "global_exponent", "panel_exponent"),
    "granflow.calibrate.master": ("binned", "fit_master_curve", "power_sum_fit"),
    "granflow.calibrate.pipeline": ("CalibrationSettings", "calibrate"),
    "granflow.calibrate.pool": ("CHUTES", "pool_planar"),
    "granflow.calibrate.regression": ("panel_regression", "weighted_lstsq"),
}

if TYPE_CHECKING:
    from granflow.calibrate.compare import comparison_table
    from granflow.calibrate.cuts import apply_cuts
    from granflow.calibrate.exponents import PANEL_I_STAR, global_exponent, panel_exponent
    from granflow.calibrate.master import binned, fit_master_curve, power_sum_fit
    from granflow.calibrate.pipeline import CalibrationSettings, calibrate
    from granflow.calibrate.pool import CHUTES, pool_planar
    from granflow.calibrate.regression import panel_regression, weighted_lstsq

__all__ = [
    "CHUTES", "PANEL_I_STAR", "CalibrationSettings", "apply_cuts", "binned",
    "calibrate", "comparison_table", "fit_master_curve", "global_exponent", "panel_exponent",
    "panel_regression", "pool_planar", "power_sum_fit", "weighted_lstsq",
]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
