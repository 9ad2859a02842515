"""Candidate 2: non-local granular fluidity with Zhang & Kamrin's fluidity-fluctuation link.

Henann & Kamrin (2013): the fluidity ``g = gdot / mu`` obeys
``xi^2 d^2g/dz^2 = g - g_loc`` with ``g_loc = sqrt(P / (rho_s d^2)) (mu - mu_s) / (b mu)`` for
``mu > mu_s`` (zero otherwise) and ``xi = A d / sqrt(|mu - mu_s|)``; ``mu_s`` and ``b`` are
those of the local law ``mu = mu_s + b I`` (:func:`fit_local_law`).  Zhang & Kamrin (2017):
``g d / sqrt(T) = F(phi)``, so ``Theta = rho_s (g d / F(phi))^2 / P``, with
``ln F = c0 + c1 (phi - PHI_REF) + c2 (phi - PHI_REF)^2`` (:func:`fit_fluctuation_link`).

:func:`solve_fluidity` integrates the g equation on a run's planes with the measured mu and P
and g held at its measured values on the two end planes; :func:`fit_fluidity` chooses A by
minimising the rms log error of the solved g over the training runs (a one-parameter scan),
Henann & Kamrin's A = 0.48 (glass beads) being one value in that range.  ``|mu - mu_s|`` is floored
at :data:`MU_GAP` so that xi stays finite where mu crosses mu_s.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_banded
from scipy.optimize import minimize_scalar

from granflow.calibrate.regression import weighted_lstsq
from granflow.closure.terms import PHI_REF, Profile

#: Floor of |mu - mu_s| in xi.
MU_GAP = 1e-3
#: Smallest I of the planes that calibrate the local law.
I_LOCAL = 1e-2
#: Range of the non-local amplitude A scanned by :func:`fit_fluidity`.
A_RANGE = (0.05, 3.0)
#: Smallest mu at which g = gdot/mu is taken as measured (mu vanishes where sigma_xz changes
#: sign, e.g. the centre of the vertical chute, and g is 0/0 there).
MU_MIN = 0.05


@dataclass(frozen=True)
class FluidityClosure:
    """Coefficients of the fluidity closure (module doc)."""

    mu_s: float
    b: float
    A: float
    c: tuple[float, float, float]

    def fluctuation_link(self, phi):
        """``F(phi) = g d / sqrt(T)``."""
        x = np.asarray(phi) - PHI_REF
        return np.exp(self.c[0] + self.c[1] * x + self.c[2] * x**2)


def measured_fluidity(p: Profile) -> np.ndarray:
    """``g = gdot / mu`` where ``mu >= MU_MIN`` and gdot exceeds twice its SE, else NaN."""
    ok = (p.mu >= MU_MIN) & (p.gdot > 2 * p.gdot_se)
    return np.where(ok, p.gdot / np.where(ok, p.mu, 1.0), np.nan)


def fit_local_law(profiles: Sequence[Profile]) -> tuple[float, float]:
    """``(mu_s, b)`` of ``mu = mu_s + b I``: least squares on the valid planes with
    ``I >= I_LOCAL`` (slower planes are creeping, where mu falls below mu_s non-locally)."""
    keep = [p.valid & (p.I >= I_LOCAL) for p in profiles]
    I = np.concatenate([p.I[k] for p, k in zip(profiles, keep)])
    mu = np.concatenate([p.mu[k] for p, k in zip(profiles, keep)])
    if I.size < 3:
        raise ValueError("fewer than 3 valid planes for the local law mu = mu_s + b I")
    beta, _ = weighted_lstsq(np.stack([np.ones_like(I), I], -1), mu, np.ones_like(I))
    return float(beta[0]), float(beta[1])


def solve_fluidity(p: Profile, mu_s: float, b: float, A: float) -> np.ndarray:
    """g on the planes of ``p`` (module doc); the end values are the measured ``gdot/mu``.

    Second-order central differences, a tridiagonal linear system for the interior planes.
    """
    g_end = p.gdot[[0, -1]] / p.mu[[0, -1]]
    if not np.all(np.isfinite(g_end) & (g_end > 0)):
        raise ValueError(f"run {p.name!r}: no positive measured fluidity on an end plane")
    gap = np.maximum(np.abs(p.mu - mu_s), MU_GAP)
    xi2 = (A**2 / gap)[1:-1] / p.h**2
    g_loc = np.where(p.mu > mu_s, np.sqrt(p.P) * (p.mu - mu_s) / (b * np.maximum(p.mu, MU_GAP)),
                     0.0)[1:-1]
    n = p.z.size - 2
    ab = np.zeros((3, n))
    ab[0, 1:] = xi2[:-1]
    ab[1] = -2 * xi2 - 1
    ab[2, :-1] = xi2[1:]
    rhs = -g_loc.copy()
    rhs[0] -= xi2[0] * g_end[0]
    rhs[-1] -= xi2[-1] * g_end[1]
    return np.concatenate([[g_end[0]], solve_banded((1, 1), ab, rhs), [g_end[1]]])


def fit_fluctuation_link(profiles: Sequence[Profile]) -> tuple[float, float, float]:
    """Coefficients of ln F(phi) by least squares of ``ln(g d / sqrt T)`` on the planes with a
    measured g (:func:`measured_fluidity`)."""
    g = np.concatenate([measured_fluidity(p) for p in profiles])
    T = np.concatenate([p.T for p in profiles])
    x = np.concatenate([p.phi for p in profiles]) - PHI_REF
    y = np.log(g / np.sqrt(T))
    ok = np.isfinite(y)
    if ok.sum() < 4:
        raise ValueError("fewer than 4 planes with a measured fluidity for F(phi)")
    beta, _ = weighted_lstsq(np.stack([np.ones_like(x), x, x**2], -1), y, ok.astype(float))
    return tuple(float(v) for v in beta)


def _log_error(profiles, mu_s, b, A) -> float:
    err = []
    for p in profiles:
        g = measured_fluidity(p)
        ok = np.isfinite(g)
        err.append(np.log(solve_fluidity(p, mu_s, b, A)[ok] / g[ok]))
    e = np.concatenate(err)
    return float(np.sqrt(np.mean(e[np.isfinite(e)] ** 2)))


def fit_fluidity(profiles: Sequence[Profile]) -> FluidityClosure:
    """The :class:`FluidityClosure` fitted on ``profiles`` (module doc)."""
    if not profiles:
        raise ValueError("no training runs for the fluidity closure")
    mu_s, b = fit_local_law(profiles)
    best = minimize_scalar(lambda A: _log_error(profiles, mu_s, b, A), bounds=A_RANGE,
                           method="bounded", options={"xatol": 1e-3})
    return FluidityClosure(mu_s=mu_s, b=b, A=float(best.x), c=fit_fluctuation_link(profiles))


def fluidity_theta(closure: FluidityClosure, p: Profile, phi=None) -> np.ndarray:
    """Theta on the planes of ``p``: solved g, then Zhang & Kamrin's link with ``phi`` (the
    measured phi if None)."""
    g = solve_fluidity(p, closure.mu_s, closure.b, closure.A)
    phi = p.phi if phi is None else phi
    return (g / closure.fluctuation_link(phi)) ** 2 / p.P
