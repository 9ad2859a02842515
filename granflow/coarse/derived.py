"""Fields derived from the coarse-grained stress, temperature and velocity (Section 2.2.1, Eq. 5).

Free functions on a Dataset of the fields of :mod:`granflow.coarse.fields` (instantaneous,
time-averaged, or one value per averaging block): they compute and label dims, metadata is added
by :mod:`granflow.coarse.metadata`.  Later stages (calibration, solver comparison) reuse them.

Velocity gradient stencil: ``L_ij = dv_i/dx_j`` on the grid's nodes, second-order centred
differences at interior nodes and second-order one-sided differences at the first and last node
(``np.gradient(..., edge_order=2)`` along the grid's coordinates, what
:meth:`xarray.DataArray.differentiate` computes); a NaN velocity (a node no particle reaches)
makes the gradient at its neighbours NaN.  Derivatives along x, and along y on planes, are zero by
symmetry (flows invariant in those directions).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granflow.coarse.fields import AXES, TENSOR
from granflow.rheology.model import shear_rate, shear_rate_of_components


def pressure(ds) -> xr.DataArray | xr.Variable:
    """``P = -tr(sigma)/3`` of the total stress (``ds``: a Dataset, or a mapping of names to
    Variables, as every function here)."""
    return -(ds["sigma_xx"] + ds["sigma_yy"] + ds["sigma_zz"]) / 3.0


def scalar_temperature(ds) -> xr.DataArray | xr.Variable:
    """The paper's granular temperature ``T = (T_yy + T_zz)/2`` (Section 2.2.1)."""
    return 0.5 * (ds["T_yy"] + ds["T_zz"])


def gradient_axes(ds: xr.Dataset) -> tuple[str, ...]:
    """Grid directions along which fields vary: ``("z",)`` on planes, ``("y", "z")`` on lines."""
    return tuple(a for a in ("y", "z") if a in ds.dims)


def nonzero_gradient_components(ds: xr.Dataset) -> list[tuple[str, str]]:
    """The ``(i, j)`` components of ``L`` that can be non-zero on this grid."""
    return [(i, j) for i in AXES for j in gradient_axes(ds)]


def _gradient_components(ds: xr.Dataset) -> dict[tuple[str, str], xr.Variable]:
    """The non-zero components ``L_ij = dv_i/dx_j`` (the module's stencil: what
    :meth:`xarray.DataArray.differentiate` computes, without its alignment)."""
    out = {}
    for i, j in nonzero_gradient_components(ds):
        v = ds[f"v_{i}"].variable
        out[i, j] = xr.Variable(v.dims, np.gradient(v.values, ds[j].values,
                                                    axis=v.get_axis_num(j), edge_order=2))
    return out


def velocity_gradient(ds: xr.Dataset) -> xr.DataArray:
    """``L_ij = dv_i/dx_j`` of the velocity field, dims (..., i, j) with i, j in (x, y, z).

    Components along directions in which the grid does not extend are zero.
    """
    v = ds.v_x
    L = np.zeros(v.shape + (3, 3))
    for (i, j), grad in _gradient_components(ds).items():
        L[..., AXES.index(i), AXES.index(j)] = grad.values
    return xr.DataArray(L, dims=v.dims + ("i", "j"),
                        coords={**v.coords, "i": list(AXES), "j": list(AXES)})


def shear_rate_field(L: xr.DataArray) -> xr.DataArray:
    """``gdot = sqrt(2 D':D')`` of ``L``: labelled wrapper of
    :func:`granflow.rheology.model.shear_rate`."""
    return xr.apply_ufunc(shear_rate, L, input_core_dims=[["i", "j"]])


def inertial_number(gdot, d_bar, P, rho_s: float):
    """``I = gdot d_bar / sqrt(P / rho_s)`` with the local mean diameter; NaN where ``P <= 0``."""
    return gdot * d_bar / np.sqrt(P.where(P > 0) / rho_s)


def flow_state_fields(ds: xr.Dataset, rho_s: float) -> xr.Dataset:
    """Every derived field the inputs allow: ``P``, ``T``, ``Theta``, ``Theta_ij``, ``L_ij``,
    ``gdot`` and ``I``.

    Computed on the fields' Variables (the labelled dims, without index alignment, which
    dominated the cost on a grid of averaging blocks) and returned with ``ds``'s coordinates.

    Parameters
    ----------
    ds : Dataset
        Fields named as in ``docs/DATA_MODEL.md`` section 2 (``sigma_ij``, ``T_ij``, ``v_i``,
        ``d_bar``).
    rho_s : float
        Solid density.
    """
    fields = {n: v.variable for n, v in ds.data_vars.items()}
    out = {}
    if "sigma_xx" in fields:
        out["P"] = pressure(fields)
    if "T_xx" in fields:
        out["T"] = scalar_temperature(fields)
    if "P" in out and "T" in out:
        P = out["P"].where(out["P"] > 0)
        out["Theta"] = rho_s * out["T"] / P
        for c in TENSOR:
            out[f"Theta_{c}"] = rho_s * fields[f"T_{c}"] / P
    if "v_x" in fields:
        L = _gradient_components(ds)
        out.update({f"L_{i}{j}": grad for (i, j), grad in L.items()})
        gdot = shear_rate_of_components([[L[i, j].values if (i, j) in L else 0.0 for j in AXES]
                                         for i in AXES])
        out["gdot"] = xr.Variable(fields["v_x"].dims, gdot)
        if "P" in out:
            out["I"] = inertial_number(out["gdot"], fields["d_bar"], out["P"], rho_s)
    coords = {k: c for k, c in ds.coords.items()
              if set(c.dims) <= {d for v in out.values() for d in v.dims}}
    return xr.Dataset(out, coords=coords)
