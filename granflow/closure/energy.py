"""Candidate 1: a steady fluctuation-energy balance for T (issue #18).

``0 = d/dz (k dT/dz) + sigma : D - Gamma`` in a planar flow, the 1-d form of
``0 = -div q + sigma : D - Gamma`` with ``q = -k grad T``, closed dimensionally after kinetic
theory, each with a power of Theta and (for the dissipation) an exponential in phi:

``Gamma = rho_s T^(3/2) / d * exp(a0 + a1 ln Theta + a2 (phi - PHI_REF))``,
``k = rho_s d T^(1/2) * exp(b0 + b1 ln Theta)``, ``Theta = rho_s T / P``.

:func:`fit_energy` regresses the measured terms plane by plane (the flux divergence from the
measured T profile on a one-diameter stencil); :func:`solve_energy` then integrates the balance
on a run's planes for T with the measured shear work, P and phi, and T held at its measured
values on the first and last plane clear of the walls.  ``diffusion=False`` drops the flux
(k = 0): the local closure ``sigma : D = Gamma``, solved by :func:`local_temperature`.

Reduced units rho_s = d = 1.  The shear work is clipped at zero: sigma : D is non-negative in
a steady flow, and the measured value is negative only by noise in the creeping zones.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import diags

from granflow.closure.terms import PHI_REF, Profile, flux_divergence

#: Stencil of the measured flux divergence in planes (4 x 0.25 d = 1 d).
STEP = 4


@dataclass(frozen=True)
class EnergyClosure:
    """Coefficients of Gamma and k (module doc); ``b`` is None for the local closure."""

    a: tuple[float, float, float]
    b: tuple[float, float] | None = None

    def dissipation(self, T, P, phi):
        """Gamma of the module doc."""
        a0, a1, a2 = self.a
        return T**1.5 * np.exp(a0 + a1 * np.log(T / P) + a2 * (phi - PHI_REF))

    def conductivity(self, T, P):
        """k of the module doc (zero for the local closure)."""
        if self.b is None:
            return np.zeros_like(np.asarray(T, dtype=float))
        b0, b1 = self.b
        return np.sqrt(T) * np.exp(b0 + b1 * np.log(T / P))


def _relative(work, div, gamma):
    """Balance residual ``work + div - gamma`` over its scale ``work + |div| + gamma``."""
    return (work + div - gamma) / (work + np.abs(div) + gamma)


def _balance(closure: EnergyClosure, p: Profile, T, step: int):
    work = np.maximum(p.work, 0.0)
    div = flux_divergence(closure.conductivity(T, p.P), T, p.h, step)
    return _relative(work, div, closure.dissipation(T, p.P, p.phi))


def fit_energy(profiles: Sequence[Profile], diffusion: bool = True,
               step: int = STEP) -> EnergyClosure:
    """Fit the coefficients of :class:`EnergyClosure` to measured planar terms.

    Parameters
    ----------
    profiles : sequence of Profile
        Training runs.  Every plane with a flux stencil takes part, valid or not: the balance
        holds in the creeping zones too, and there it is what fixes k.
    diffusion : bool
        Fit k as well (True) or the local closure k = 0 (False).
    step : int
        Stencil of the measured flux divergence in planes.

    Returns
    -------
    EnergyClosure
        Least-squares coefficients (soft-L1 loss on the relative residual, each geometry
        weighted equally).
    """
    if not profiles:
        raise ValueError("no training runs for the energy closure")
    per_geo: dict[str, int] = {}
    for p in profiles:
        per_geo[p.geometry] = per_geo.get(p.geometry, 0) + p.z.size
    weights = [np.full(p.z.size, 1.0 / np.sqrt(per_geo[p.geometry])) for p in profiles]

    def unpack(x) -> EnergyClosure:
        return EnergyClosure(a=tuple(x[:3]), b=tuple(x[3:]) if diffusion else None)

    def residual(x):
        c = unpack(x)
        r = [w * _balance(c, p, p.T, step) for p, w in zip(profiles, weights)]
        r = np.concatenate(r)
        return r[np.isfinite(r)]

    x0 = np.array([5.0, -0.5, 0.0] + ([5.0, 0.0] if diffusion else []))
    sol = least_squares(residual, x0, loss="soft_l1", f_scale=0.1, x_scale=1.0)
    return unpack(sol.x)


def local_temperature(closure: EnergyClosure, work, P, phi):
    """T solving ``sigma : D = Gamma`` plane by plane (closed form), NaN where the work is
    not positive."""
    a0, a1, a2 = closure.a
    work = np.where(np.asarray(work) > 0, work, np.nan)
    return (work * P**a1 * np.exp(-a0 - a2 * (phi - PHI_REF))) ** (1.0 / (1.5 + a1))


def solve_energy(closure: EnergyClosure, p: Profile) -> np.ndarray:
    """T on the planes of ``p`` from the closure, the measured work, P and phi.

    The local closure is :func:`local_temperature`.  With diffusion, the balance is solved
    for ln T on the interior planes (conservative 3-point stencil, spacing ``p.h``) with T held
    at its measured values on the two end planes (Dirichlet: the ends sit 3 d from the walls,
    where the wall's own T is not part of the model).  The initial guess interpolates ln T
    linearly between the ends, so no DEM bulk T enters; each plane's residual is scaled by the
    work plus the dissipation at that guess.  Raises if the solve does not converge.
    """
    if closure.b is None:
        return local_temperature(closure, p.work, p.P, p.phi)
    ends = np.log(p.T[[0, -1]])
    guess = np.interp(p.z, p.z[[0, -1]], ends)
    work = np.maximum(p.work, 0.0)
    scale = (work + closure.dissipation(np.exp(guess), p.P, p.phi))[1:-1]

    def full(u):
        return np.exp(np.concatenate([[ends[0]], u, [ends[1]]]))

    def residual(u):
        T = full(u)
        div = flux_divergence(closure.conductivity(T, p.P), T, p.h, 1)
        return ((work + div - closure.dissipation(T, p.P, p.phi))[1:-1]) / scale

    n = p.z.size - 2
    sparsity = diags([1.0, 1.0, 1.0], [-1, 0, 1], shape=(n, n))
    sol = least_squares(residual, guess[1:-1], jac_sparsity=sparsity, method="trf",
                        xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000)
    if not sol.success or np.max(np.abs(sol.fun)) > 1e-6:
        raise RuntimeError(f"run {p.name!r}: the energy balance did not converge "
                           f"(max scaled residual {np.max(np.abs(sol.fun)):.2e}, {sol.message})")
    return full(sol.x)
