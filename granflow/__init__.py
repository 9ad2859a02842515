"""granflow: DEM, coarse-graining, calibration and a continuum solver for the second-order
non-local granular rheology of Kim & Kamrin (2023), doi:10.3389/fphy.2023.1092233.

The pipeline, stage by stage (every stage hands the next a labelled xarray Dataset):

1. :func:`make_scene` and :func:`run_scene`: LAMMPS runs of the paper's flows;
2. :func:`coarse_grain_file` (:func:`coarse_grain`, :func:`time_average`): continuum fields;
3. :func:`granflow.calibrate.calibrate` on :func:`granflow.workflow.pool_catalog_planar`: mu1,
   mu2, mu3 against I and Theta;
4. :func:`solve_chute` with :class:`SolverSettings` (:mod:`granflow.solver`): the chute
   cross-section, steady or projection;
5. :mod:`granflow.catalog`: the shared netCDF data the figures read.
"""

from typing import TYPE_CHECKING

from granflow._lazy import lazy_exports

__version__ = "0.1.0"


class GranflowWarning(UserWarning):
    """Warnings raised by granflow itself (tests turn them into errors)."""


#: Public names by defining module; imported on first use (PEP 562), so that ``granflow --help``
#: or ``import granflow.scenes`` does not load scipy, dask and numba.  The calibration function
#: is not among them: ``granflow.calibrate`` is the subpackage, which replaces any attribute of
#: that name as soon as anything imports it.
_EXPORTS = {
    "granflow.calibrate": ("CalibrationSettings", "comparison_table", "pool_planar"),
    "granflow.coarse": (
        "LineGrid", "PlaneGrid", "coarse_grain", "coarse_grain_file", "time_average",
    ),
    "granflow.dem": ("run_scene",),
    "granflow.material": ("Material",),
    "granflow.rheology": (
        "PAPER", "ParameterFunctions", "from_calibration", "invert_general", "invert_planar",
        "model_stress", "second_order_stress",
    ),
    "granflow.scenes": ("SCENE_NAMES", "make_scene"),
    "granflow.solver": ("SolverDivergence", "SolverSettings", "solve_angles", "solve_chute"),
}

if TYPE_CHECKING:
    from granflow.calibrate import CalibrationSettings, comparison_table, pool_planar
    from granflow.coarse import LineGrid, PlaneGrid, coarse_grain, coarse_grain_file, time_average
    from granflow.dem import run_scene
    from granflow.material import Material
    from granflow.rheology import (
        PAPER,
        ParameterFunctions,
        from_calibration,
        invert_general,
        invert_planar,
        model_stress,
        second_order_stress,
    )
    from granflow.scenes import SCENE_NAMES, make_scene
    from granflow.solver import SolverDivergence, SolverSettings, solve_angles, solve_chute

__all__ = [
    "CalibrationSettings", "GranflowWarning", "LineGrid", "Material", "PAPER",
    "ParameterFunctions", "PlaneGrid", "SCENE_NAMES", "SolverDivergence", "SolverSettings",
    "__version__",
    "coarse_grain", "coarse_grain_file", "comparison_table", "from_calibration",
    "invert_general", "invert_planar", "make_scene", "model_stress", "pool_planar", "run_scene",
    "second_order_stress", "solve_angles", "solve_chute", "time_average",
]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
