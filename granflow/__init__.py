"""granflow: DEM, coarse-graining, calibration and a continuum solver for the second-order
non-local granular rheology of Kim & Kamrin (2023), doi:10.3389/fphy.2023.1092233.

The pipeline, stage by stage (every stage hands the next a labelled xarray Dataset):

1. :func:`make_scene` and :func:`run_scene`: LAMMPS runs of the paper's flows;
2. :func:`coarse_grain_file` (:func:`coarse_grain`, :func:`time_average`): continuum fields;
3. :func:`calibrate` on :func:`granflow.catalog.pooled_planar`: mu1, mu2, mu3 against I and Theta;
4. :func:`solve_chute` (:mod:`granflow.solver`): the chute cross-section, steady or projection;
5. :mod:`granflow.catalog`: the shared netCDF data the figures read.
"""

__version__ = "0.1.0"


class GranflowWarning(UserWarning):
    """Warnings raised by granflow itself (tests turn them into errors)."""


from granflow.calibrate import CalibrationSettings, calibrate, comparison_table, pool_planar  # noqa: E402
from granflow.coarse import LineGrid, PlaneGrid, coarse_grain, coarse_grain_file, time_average  # noqa: E402
from granflow.dem import run_scene  # noqa: E402
from granflow.material import Material  # noqa: E402
from granflow.rheology import (  # noqa: E402
    PAPER,
    ParameterFunctions,
    from_calibration,
    invert_planar,
    model_stress,
    project,
    second_order_stress,
)
from granflow.scenes import SCENE_NAMES, make_scene  # noqa: E402
from granflow.solver import SolverDivergence, solve_angles  # noqa: E402
from granflow.solver import solve as solve_chute  # noqa: E402

__all__ = [
    "CalibrationSettings", "GranflowWarning", "LineGrid", "Material", "PAPER",
    "ParameterFunctions", "PlaneGrid", "SCENE_NAMES", "__version__", "calibrate",
    "coarse_grain", "coarse_grain_file", "comparison_table", "from_calibration",
    "invert_planar", "make_scene", "model_stress", "pool_planar", "project", "run_scene",
    "SolverDivergence", "second_order_stress", "solve_angles", "solve_chute", "time_average",
]
