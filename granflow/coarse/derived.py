"""Fields derived from the coarse-grained stress, temperature and velocity (Section 2.2.1, Eq. 5).

Free functions on a Dataset of the fields of :mod:`granflow.coarse.fields` (instantaneous,
time-averaged, or one value per averaging block): they compute and label dims, metadata is added
by :mod:`granflow.coarse.metadata`.  Later stages (calibration, solver comparison) reuse them.

Velocity gradient stencil: ``L_ij = dv_i/dx_j`` on the grid's nodes, second-order centred
differences at interior nodes and second-order one-sided differences at the first and last node
(``np.gradient(..., edge_order=2)`` through :meth:`xarray.DataArray.differentiate`); a NaN
velocity (a node no particle reaches) makes the gradient at its neighbours NaN.  Derivatives along
x, and along y on planes, are zero by symmetry (flows invariant in those directions).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granflow.coarse.fields import AXES, TENSOR
from granflow.rheology.model import shear_rate


def pressure(ds: xr.Dataset) -> xr.DataArray:
    """``P = -tr(sigma)/3`` of the total stress."""
    return -(ds.sigma_xx + ds.sigma_yy + ds.sigma_zz) / 3.0


def scalar_temperature(ds: xr.Dataset) -> xr.DataArray:
    """The paper's granular temperature ``T = (T_yy + T_zz)/2`` (Section 2.2.1)."""
    return 0.5 * (ds.T_yy + ds.T_zz)


def gradient_axes(ds: xr.Dataset) -> tuple[str, ...]:
    """Grid directions along which fields vary: ``("z",)`` on planes, ``("y", "z")`` on lines."""
    return tuple(a for a in ("y", "z") if a in ds.dims)


def velocity_gradient(ds: xr.Dataset) -> xr.DataArray:
    """``L_ij = dv_i/dx_j`` of the velocity field, dims (..., i, j) with i, j in (x, y, z).

    Components along directions in which the grid does not extend are zero.
    """
    v = ds.v_x
    L = np.zeros((3, 3) + v.shape)  # components outermost: whole-grid loops in shear_rate
    for i, comp in enumerate(AXES):
        for j, axis in enumerate(AXES):
            if axis in ds.dims:
                L[i, j] = ds[f"v_{comp}"].differentiate(axis, edge_order=2).values
    return xr.DataArray(np.moveaxis(L, (0, 1), (-2, -1)), dims=v.dims + ("i", "j"),
                        coords={**v.coords, "i": list(AXES), "j": list(AXES)})


def nonzero_gradient_components(ds: xr.Dataset) -> list[tuple[str, str]]:
    """The ``(i, j)`` components of ``L`` that can be non-zero on this grid."""
    return [(i, j) for i in AXES for j in gradient_axes(ds)]


def shear_rate_field(L: xr.DataArray) -> xr.DataArray:
    """``gdot = sqrt(2 D':D')`` of ``L``: labelled wrapper of
    :func:`granflow.rheology.model.shear_rate`."""
    return xr.apply_ufunc(shear_rate, L, input_core_dims=[["i", "j"]])


def inertial_number(gdot: xr.DataArray, d_bar: xr.DataArray, P: xr.DataArray,
                    rho_s: float) -> xr.DataArray:
    """``I = gdot d_bar / sqrt(P / rho_s)`` with the local mean diameter; NaN where ``P <= 0``."""
    return gdot * d_bar / np.sqrt(P.where(P > 0) / rho_s)


def derived_fields(ds: xr.Dataset, rho_s: float) -> xr.Dataset:
    """Every derived field the inputs allow: ``P``, ``T``, ``Theta``, ``Theta_ij``, ``L_ij``,
    ``gdot`` and ``I``.

    Parameters
    ----------
    ds : Dataset
        Fields named as in ``docs/DATA_MODEL.md`` section 2 (``sigma_ij``, ``T_ij``, ``v_i``,
        ``d_bar``).
    rho_s : float
        Solid density.
    """
    out = {}
    if "sigma_xx" in ds:
        out["P"] = pressure(ds)
    if "T_xx" in ds:
        out["T"] = scalar_temperature(ds)
    if "P" in out and "T" in out:
        P = out["P"].where(out["P"] > 0)
        out["Theta"] = rho_s * out["T"] / P
        for c in TENSOR:
            out[f"Theta_{c}"] = rho_s * ds[f"T_{c}"] / P
    if "v_x" in ds:
        L = velocity_gradient(ds)
        for i, j in nonzero_gradient_components(ds):
            out[f"L_{i}{j}"] = L.sel(i=i, j=j, drop=True)
        out["gdot"] = shear_rate_field(L)
        if "P" in out:
            out["I"] = inertial_number(out["gdot"], ds.d_bar, out["P"], rho_s)
    return xr.Dataset(out)

