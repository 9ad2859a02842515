"""Coarse-graining: particle trajectories to continuum fields (Section 2.2.1, Eqs. 6-10).

Layers, one module per stage: :mod:`~granflow.coarse.kernels` (fused deposit on plain arrays),
:mod:`~granflow.coarse.fields` (which columns a request needs; Eqs. 6-9 from the sums),
:mod:`~granflow.coarse.request` (the frozen request, checked against the trajectory),
:mod:`~granflow.coarse.graph` (every dask graph: chunk tasks, combine, finalize),
:mod:`~granflow.coarse.averaging` (means, errors and the cuts), :mod:`~granflow.coarse.derived`
(P, T, Theta, L, gdot, I), :mod:`~granflow.coarse.symmetry` (chute mirror),
:mod:`~granflow.coarse.api` (labelled Datasets) and :mod:`~granflow.coarse.files` (file to file);
the standard errors are :mod:`granflow.stats`.
"""

from typing import TYPE_CHECKING

from granflow._lazy import lazy_exports

#: Public names by defining module, imported on first use (so that the grids, say, come
#: without xarray, dask and numba).
_EXPORTS = {
    "granflow.coarse.api": ("coarse_grain", "coarse_grain_average", "time_average"),
    "granflow.coarse.derived": ("flow_state_fields", "shear_rate_field", "velocity_gradient"),
    "granflow.coarse.fields": ("ALL_GROUPS", "GROUPS"),
    "granflow.coarse.files": ("coarse_grain_file", "open_trajectory"),
    "granflow.coarse.grids": ("Box", "CoarseGrid", "LineGrid", "PlaneGrid", "parse_grid"),
    "granflow.coarse.request": ("default_grid",),
    "granflow.coarse.symmetry": ("mirror_y",),
}

if TYPE_CHECKING:
    from granflow.coarse.api import coarse_grain, coarse_grain_average, time_average
    from granflow.coarse.derived import flow_state_fields, shear_rate_field, velocity_gradient
    from granflow.coarse.fields import ALL_GROUPS, GROUPS
    from granflow.coarse.files import coarse_grain_file, open_trajectory
    from granflow.coarse.grids import Box, CoarseGrid, LineGrid, PlaneGrid, parse_grid
    from granflow.coarse.request import default_grid
    from granflow.coarse.symmetry import mirror_y

__all__ = [
    "ALL_GROUPS",
    "Box",
    "CoarseGrid",
    "GROUPS",
    "LineGrid",
    "PlaneGrid",
    "coarse_grain",
    "coarse_grain_average",
    "coarse_grain_file",
    "default_grid",
    "flow_state_fields",
    "mirror_y",
    "open_trajectory",
    "parse_grid",
    "shear_rate_field",
    "time_average",
    "velocity_gradient",
]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
