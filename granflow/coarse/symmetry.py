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


def mirror_in_place(data: np.ndarray, parity: int, axis: int) -> np.ndarray:
    """Replace ``f`` by ``(f(y) + s f(-y)) / 2`` in a numpy array whose ``axis`` is a symmetric y
    grid, in place (temporaries of half the array).

    Parameters
    ----------
    data : ndarray
        Modified in place and returned.
    parity : {+1, -1}
        ``s``.
    axis : int
        The y axis.

    Notes
    -----
    With ``s^2 = 1`` the mirrored upper half is ``s`` times the mirrored lower half, so each half
    is computed once; the values equal ``(data + s * flip(data)) / 2`` exactly.
    """
    if parity not in (1, -1):
        raise ValueError(f"mirror: parity must be +1 or -1, got {parity}")
    n = data.shape[axis]
    half = n // 2

    def along_y(index):
        return data[(slice(None),) * (axis % data.ndim) + (index,)]

    lower, upper = along_y(slice(0, half)), along_y(slice(n - 1, n - 1 - half, -1))
    new = np.multiply(upper, parity)
    new += lower
    new *= 0.5
    lower[...] = new
    np.multiply(new, parity, out=upper)
    if n % 2:
        centre = along_y(slice(half, half + 1))
        centre[...] = (centre * parity + centre) * 0.5
    return data


def mirror_y(ds: xr.Dataset) -> xr.Dataset:
    """Symmetrise every variable with a ``y`` dim by ``(f(y) + s f(-y)) / 2`` (loads the data).

    Raises
    ------
    ValueError
        If the ``y`` coordinate is not symmetric about 0.
    """
    check_symmetric(ds["y"].values)
    out = ds.copy()
    for name, var in ds.data_vars.items():
        if "y" in var.dims:
            data = np.array(var.values, dtype=float)
            out[name] = var.copy(data=mirror_in_place(data, parity_y(name),
                                                      var.get_axis_num("y")))
    return out
