"""Measured terms of the Theta closures, plane by plane, from one planar run (issue #18).

A :class:`Profile` holds, on the planes of a time-averaged planar run that lie clear of both walls
(``mask_wall`` false, ``phi > 0``), the fields every candidate closure needs as plain arrays:
the scalar temperature ``T = (T_yy + T_zz)/2`` and ``Theta = rho_s T / P`` (Section 2.2.1), the
packing fraction, the pressure, the shear work ``sigma : D`` (the source of fluctuation energy;
with L_ij = dv_i/dx_j and only z-gradients, ``sigma : D = sigma_xz L_xz + sigma_yz L_yz +
sigma_zz L_zz``), ``gdot``, ``I``, ``mu = |sigma_xz| / P`` and their standard errors.  The
regressions and the forward solves take these arrays; nothing here knows a catalog entry.

Reduced units: rho_s = 1 and the nominal mean diameter d = 1 (PHYSICS.md section 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

#: Reference packing fraction of the closures' phi dependences (Gamma of :mod:`.energy`, ln F
#: of :mod:`.fluidity`).
PHI_REF = 0.6
#: Fields a planar run must hold for :func:`planar_profile`.
REQUIRED = ("z", "phi", "phi_se", "P", "T", "T_se", "Theta", "Theta_se", "sigma_xz", "sigma_yz",
            "sigma_zz", "L_xz", "L_yz", "L_zz", "gdot", "gdot_se", "I", "mask_wall", "valid")


@dataclass(frozen=True)
class Profile:
    """One planar run's fields on its planes clear of the walls (module doc); 1-d arrays along
    z, ``valid`` the cuts of Section 2.2.1 (enough accumulated shear)."""

    name: str
    geometry: str
    z: np.ndarray
    T: np.ndarray
    T_se: np.ndarray
    Theta: np.ndarray
    Theta_se: np.ndarray
    phi: np.ndarray
    phi_se: np.ndarray
    P: np.ndarray
    work: np.ndarray
    gdot: np.ndarray
    gdot_se: np.ndarray
    I: np.ndarray
    mu: np.ndarray
    valid: np.ndarray

    @property
    def h(self) -> float:
        """The plane spacing (uniform, checked by :func:`planar_profile`)."""
        return float(self.z[1] - self.z[0])


def planar_profile(name: str, ds: xr.Dataset, geometry: str | None = None) -> Profile:
    """The :class:`Profile` of run ``name`` from its time-averaged planar fields ``ds``.

    Parameters
    ----------
    name : str
        Run name (for messages and tables).
    ds : xarray.Dataset
        Time-averaged planar fields of dims ``(z,)`` (docs/DATA_MODEL.md section 2) with the
        fields :data:`REQUIRED`.
    geometry : str, optional
        The run's geometry; otherwise its ``geometry`` coordinate or attribute, or ``scene``.

    Returns
    -------
    Profile
        The fields on the contiguous planes clear of both walls.
    """
    missing = [v for v in REQUIRED if v not in ds.variables]
    if missing:
        raise ValueError(f"run {name!r} lacks the fields {missing}")
    geo = geometry
    if geo is None and "geometry" in ds.variables:
        geo = str(ds["geometry"].values)
    geo = geo or ds.attrs.get("geometry") or ds.attrs.get("scene")
    if not geo:
        raise ValueError(f"run {name!r}: no geometry (give geometry= or a geometry attribute)")
    a = {v: np.asarray(ds[v].values) for v in REQUIRED}
    keep = ~a["mask_wall"].astype(bool) & (a["phi"] > 0) & np.isfinite(a["T"]) & (a["P"] > 0)
    idx = np.flatnonzero(keep)
    if idx.size < 8:
        raise ValueError(f"run {name!r}: only {idx.size} planes clear of the walls")
    sl = slice(idx[0], idx[-1] + 1)
    if not keep[sl].all():
        raise ValueError(f"run {name!r}: the planes clear of the walls are not contiguous")
    z = a["z"][sl]
    if not np.allclose(np.diff(z), z[1] - z[0], rtol=1e-6):
        raise ValueError(f"run {name!r}: planes are not uniformly spaced")
    work = (a["sigma_xz"] * a["L_xz"] + a["sigma_yz"] * a["L_yz"] + a["sigma_zz"] * a["L_zz"])
    P = a["P"][sl]
    return Profile(name=name, geometry=str(geo), z=z, T=a["T"][sl], T_se=a["T_se"][sl],
                   Theta=a["Theta"][sl], Theta_se=a["Theta_se"][sl], phi=a["phi"][sl],
                   phi_se=a["phi_se"][sl], P=P, work=work[sl], gdot=a["gdot"][sl],
                   gdot_se=a["gdot_se"][sl], I=a["I"][sl],
                   mu=np.abs(a["sigma_xz"][sl]) / P, valid=a["valid"][sl].astype(bool))


def flux_divergence(k: np.ndarray, T: np.ndarray, h: float, step: int = 1) -> np.ndarray:
    """``d/dz (k dT/dz)`` at the planes, conservative 3-point stencil of spacing ``step * h``.

    Face values of ``k`` are the means of the two planes; the flux at face ``j + step/2`` is
    ``k_face (T[j + step] - T[j]) / (step h)``.  The ``step`` planes at each end have no stencil
    and are NaN.  A wider stencil (``step`` > 1) averages out the plane-to-plane noise of a
    measured profile, whose planes are correlated over about one diameter anyway.
    """
    k, T = np.asarray(k, dtype=float), np.asarray(T, dtype=float)
    H = step * h
    flux = 0.5 * (k[step:] + k[:-step]) * (T[step:] - T[:-step]) / H
    out = np.full(T.shape, np.nan)
    out[step:-step] = (flux[step:] - flux[:-step]) / H
    return out
