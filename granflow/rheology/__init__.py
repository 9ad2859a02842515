"""The second-order non-local constitutive law (Eqs. 3-5), its inversion (Eq. 15), normal stress
differences and the parameter functions (Section 2.3).

Array functions: :func:`second_order_stress`, :func:`strain_rate_parts`, :func:`shear_rate`,
:func:`planar_inversion`, :func:`project_stress`, :func:`basis_tensors`,
:func:`normal_stress_differences`, :func:`normal_stress_ratios`.  The xarray layer (component
variables of docs/DATA_MODEL.md): :func:`model_stress`, :func:`invert_planar`,
:func:`invert_general`, :func:`normal_stresses`.
"""

from typing import TYPE_CHECKING

from granflow._lazy import lazy_exports

#: Public names by defining module, imported on first use.
_EXPORTS = {
    "granflow.rheology.inversion": ("basis_tensors", "planar_inversion", "project_stress"),
    "granflow.rheology.labelled": ("invert_general", "invert_planar", "model_stress",
                                    "normal_stresses"),
    "granflow.rheology.model": ("second_order_stress", "shear_rate", "strain_rate_parts"),
    "granflow.rheology.normal_stress": ("normal_stress_differences", "normal_stress_ratios"),
    "granflow.rheology.parameters": ("PAPER", "ParameterFunctions", "PowerSum", "from_calibration"),
}

if TYPE_CHECKING:
    from granflow.rheology.inversion import basis_tensors, planar_inversion, project_stress
    from granflow.rheology.labelled import (
        invert_general,
        invert_planar,
        model_stress,
        normal_stresses,
    )
    from granflow.rheology.model import second_order_stress, shear_rate, strain_rate_parts
    from granflow.rheology.normal_stress import normal_stress_differences, normal_stress_ratios
    from granflow.rheology.parameters import PAPER, ParameterFunctions, PowerSum, from_calibration

__all__ = [
    "PAPER", "ParameterFunctions", "PowerSum", "basis_tensors", "from_calibration",
    "invert_general", "invert_planar", "model_stress", "normal_stress_differences",
    "normal_stress_ratios", "normal_stresses", "planar_inversion", "project_stress",
    "second_order_stress",
    "shear_rate", "strain_rate_parts",
]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
