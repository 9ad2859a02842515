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


#: Public names and the modules that define them; imported on first use (PEP 562), so that
#: ``granflow --help`` or ``import granflow.scenes`` does not load scipy, dask and numba.
_EXPORTS = {
    "CalibrationSettings": "granflow.calibrate", "calibrate": "granflow.calibrate",
    "comparison_table": "granflow.calibrate", "pool_planar": "granflow.calibrate",
    "LineGrid": "granflow.coarse", "PlaneGrid": "granflow.coarse",
    "coarse_grain": "granflow.coarse", "coarse_grain_file": "granflow.coarse",
    "time_average": "granflow.coarse", "run_scene": "granflow.dem",
    "Material": "granflow.material", "PAPER": "granflow.rheology",
    "ParameterFunctions": "granflow.rheology", "from_calibration": "granflow.rheology",
    "invert_planar": "granflow.rheology", "model_stress": "granflow.rheology",
    "project": "granflow.rheology", "second_order_stress": "granflow.rheology",
    "SCENE_NAMES": "granflow.scenes", "make_scene": "granflow.scenes",
    "SolverDivergence": "granflow.solver", "solve_angles": "granflow.solver",
    "solve_chute": "granflow.solver",
}
_RENAMED = {"solve_chute": "solve"}

__all__ = ["GranflowWarning", "__version__", *_EXPORTS]


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'granflow' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(_EXPORTS[name]), _RENAMED.get(name, name))
    globals()[name] = value
    return value


def __dir__():
    return sorted(__all__)
