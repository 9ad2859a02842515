"""The chute's y -> -y mirror symmetry (Section 3.1): average a field with its mirror image.

The chute's geometry and gravity zones are symmetric under ``y -> -y``, so a time-averaged field
``f`` satisfies ``f(y, z) = s f(-y, z)`` with ``s = -1`` for components odd in y (an odd number of
y indices: ``v_y``, ``T_xy``, ``T_yz``, ``sigma_xy``, ``sigma_yz``, contact and kinetic parts
alike) and ``s = +1`` otherwise.  Averaging ``(f(y) + s f(-y)) / 2`` halves the variance of the
noise without biasing the mean.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granflow.coarse.fields import AXES


def parity_y(name: str) -> int:
    """``-1`` for a component odd under ``y -> -y`` (``v_y``, ``T_xy``), ``+1`` otherwise."""
    suffix = name.rsplit("_", 1)[-1]
    if name == suffix or not set(suffix) <= set(AXES):
        return 1
    return -1 if suffix.count("y") % 2 else 1


def check_symmetric(y) -> None:
    """Raise ``ValueError`` unless the ``y`` grid is symmetric about 0."""
    y = np.asarray(y)
    if not np.allclose(y, -y[::-1], atol=1e-9):
        raise ValueError("mirror: the y grid is not symmetric about y = 0")


def mirror_array(data, parity, axis: int) -> np.ndarray:
    """``(f(y) + s f(-y)) / 2`` of a plain array whose ``axis`` is a symmetric y grid.

    ``parity`` (``s``) broadcasts against ``data``: a scalar, or one sign per field.  Works on
    numpy and dask arrays alike (lazily for dask).
    """
    out = np.multiply(np.flip(data, axis=axis), parity)   # one temporary, not three
    out += data
    out *= 0.5
    return out


def mirror_y(ds: xr.Dataset) -> xr.Dataset:
    """Symmetrise every variable with a ``y`` dim by ``(f(y) + s f(-y)) / 2``.

    Raises
    ------
    ValueError
        If the ``y`` coordinate is not symmetric about 0.
    """
    check_symmetric(ds["y"].values)
    out = ds.copy()
    for name, var in ds.data_vars.items():
        if "y" in var.dims:
            out[name] = var.copy(data=mirror_array(var.data, parity_y(name),
                                                   var.get_axis_num("y")))
    return out
