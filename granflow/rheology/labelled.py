"""The xarray layer of the rheology: component variables in, labelled component variables out.

Tensors travel as component variables (``L_xz``, ``sigma_xx``, ...; docs/DATA_MODEL.md section 2).
These functions only map names, dims and attributes onto the array functions of
:mod:`granflow.rheology.model`, :mod:`~granflow.rheology.inversion` and
:mod:`~granflow.rheology.normal_stress`; they work lazily on dask-backed Datasets.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granflow.rheology.inversion import planar_inversion, project_stress
from granflow.rheology.model import second_order_stress
from granflow.rheology.normal_stress import normal_stress_differences, normal_stress_ratios

AXES = "xyz"
SYMMETRIC = ("xx", "yy", "zz", "xy", "xz", "yz")
_REDUCED = "reduced units: lengths in d, densities in rho_s, stresses in rho_s G d or P_wall"

_MU_ATTRS = {
    "mu1": {"long_name": "coefficient of the D' term of Eq. 5", "units": "1"},
    "mu2": {"long_name": "coefficient of the (D^2)' term of Eq. 5", "units": "1"},
    "mu3": {"long_name": "coefficient of the DW - WD term of Eq. 5", "units": "1"},
}


def tensor(ds: xr.Dataset, prefix: str, symmetric: bool) -> xr.DataArray:
    """Stack component variables ``<prefix>_ij`` into a DataArray with trailing dims ``(i, j)``.

    Missing components of a velocity gradient are zero (DATA_MODEL stores the non-zero ones
    only); a symmetric tensor takes ``ji`` from ``ij`` and needs all six of :data:`SYMMETRIC`.
    """
    names = [f"{prefix}_{a}{b}" for a in AXES for b in AXES]
    present = [n for n in names if n in ds]
    if not present:
        raise KeyError(f"no {prefix}_ij component variables in the Dataset")
    template = xr.zeros_like(ds[present[0]])
    rows = []
    for a in AXES:
        row = []
        for b in AXES:
            name = f"{prefix}_{a}{b}" if not symmetric or f"{a}{b}" in SYMMETRIC else f"{prefix}_{b}{a}"
            if symmetric and name not in ds:
                raise KeyError(f"stress component {name} is missing")
            row.append(ds.get(name, template))
        rows.append(xr.concat(row, dim="j"))
    T = xr.concat(rows, dim="i").transpose(..., "i", "j")
    return T if T.chunks is None else T.chunk(i=-1, j=-1)


def _components(T: xr.DataArray, prefix: str, attrs: dict) -> xr.Dataset:
    return xr.Dataset({
        f"{prefix}_{c}": T.isel(i=AXES.index(c[0]), j=AXES.index(c[1]), drop=True).assign_attrs(
            long_name=f"{attrs['long_name']}, {c} component", units="1", comment=_REDUCED)
        for c in SYMMETRIC
    })


def model_stress(ds: xr.Dataset, params, gdot_reg: float = 0.0) -> xr.Dataset:
    """Eq. 5 stress of a field Dataset with ``L_ij``, ``P``, ``I`` and ``Theta``.

    Parameters
    ----------
    ds : xarray.Dataset
        Fields of docs/DATA_MODEL.md section 2.
    params : granflow.rheology.parameters.ParameterFunctions
        ``params.mu(I, Theta) -> (mu1, mu2, mu3)``, Eqs. 16-18.
    gdot_reg : float
        Shear-rate regularisation of :func:`granflow.rheology.model.strain_rate_parts`.

    Returns
    -------
    xarray.Dataset
        ``sigma_ij`` for the six components of :data:`SYMMETRIC`.
    """
    mu = xr.apply_ufunc(lambda I, Th: np.stack(params.mu(I, Th), axis=-1), ds["I"], ds["Theta"],
                        output_core_dims=[["k"]], dask="parallelized",
                        dask_gufunc_kwargs={"output_sizes": {"k": 3}}, output_dtypes=[float])
    sigma = xr.apply_ufunc(
        lambda L, P, m: second_order_stress(L, P, m[..., 0], m[..., 1], m[..., 2], gdot_reg),
        tensor(ds, "L", symmetric=False), ds["P"], mu,
        input_core_dims=[["i", "j"], [], ["k"]], output_core_dims=[["i", "j"]],
        dask="parallelized", output_dtypes=[float])
    out = _components(sigma, "sigma", {"long_name": "stress of the second-order model (Eq. 5)"})
    return out.assign_attrs(parameter_functions=getattr(params, "name", "custom"),
                            gdot_reg=gdot_reg)


def invert_planar(ds: xr.Dataset) -> xr.Dataset:
    """mu1, mu2, mu3 of planar shear fields by Eq. 15 (``sigma_xx, sigma_yy, sigma_zz, sigma_xz, P``)."""
    mus = xr.apply_ufunc(planar_inversion, ds["sigma_xx"], ds["sigma_yy"], ds["sigma_zz"],
                         ds["sigma_xz"], ds["P"], output_core_dims=[[], [], []],
                         dask="parallelized", output_dtypes=[float] * 3)
    return xr.Dataset({n: m.assign_attrs(_MU_ATTRS[n], comment="planar inversion, Eq. 15")
                       for n, m in zip(("mu1", "mu2", "mu3"), mus)})


def invert_general(ds: xr.Dataset, rtol: float = 1e-9) -> xr.Dataset:
    """mu1, mu2, mu3 of a general flow (``sigma_ij``, ``L_ij``) by :func:`project_stress`."""
    out = xr.apply_ufunc(
        lambda s, L: project_stress(s, L, rtol), tensor(ds, "sigma", symmetric=True),
        tensor(ds, "L", symmetric=False), input_core_dims=[["i", "j"], ["i", "j"]],
        output_core_dims=[[]] * 6, dask="parallelized", output_dtypes=[float] * 6)
    attrs = dict(_MU_ATTRS,
                 P={"long_name": "pressure -tr(sigma)/3", "units": "1", "comment": _REDUCED},
                 basis_cos12={"long_name": "cosine between the D' and (D^2)' basis tensors",
                              "units": "1"},
                 residual={"long_name": "share of the deviatoric stress outside the span of Eq. 5",
                           "units": "1"})
    return xr.Dataset({n: v.assign_attrs(attrs[n]) for n, v in zip(attrs, out)})


def normal_stresses(ds: xr.Dataset) -> xr.Dataset:
    """N1, N2, N1 + N2, N1 - N2 and the ratios sigma_xx/sigma_zz, sigma_yy/sigma_zz of planar fields."""
    sxx, syy, szz = ds["sigma_xx"], ds["sigma_yy"], ds["sigma_zz"]
    diffs = xr.apply_ufunc(normal_stress_differences, sxx, syy, szz,
                           output_core_dims=[[]] * 4, dask="parallelized", output_dtypes=[float] * 4)
    ratios = xr.apply_ufunc(normal_stress_ratios, sxx, syy, szz,
                            output_core_dims=[[]] * 2, dask="parallelized", output_dtypes=[float] * 2)
    long = {"N1": "first normal stress difference sigma_xx - sigma_zz",
            "N2": "second normal stress difference sigma_zz - sigma_yy",
            "N1_plus_N2": "N1 + N2 = sigma_xx - sigma_yy",
            "N1_minus_N2": "N1 - N2 = sigma_xx + sigma_yy - 2 sigma_zz"}
    out = {n: v.assign_attrs(long_name=long[n], units="1", comment=_REDUCED)
           for n, v in zip(long, diffs)}
    out["sigma_xx_over_sigma_zz"] = ratios[0].assign_attrs(long_name="sigma_xx / sigma_zz", units="1")
    out["sigma_yy_over_sigma_zz"] = ratios[1].assign_attrs(long_name="sigma_yy / sigma_zz", units="1")
    return xr.Dataset(out)
