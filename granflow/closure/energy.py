"""Candidate 1: a steady fluctuation-energy balance for T (issue #18).

``0 = d/dz (k dT/dz) + sigma : D - Gamma`` in a planar flow, the 1-d form of
``0 = -div q + sigma : D - Gamma`` with ``q = -k grad T``, closed dimensionally after kinetic
theory, each with a power of Theta and (for the dissipation) an exponential in phi:

``Gamma = rho_s T^(3/2) / d * exp(a0 + a1 ln Theta + a2 (phi - PHI_REF))``,
``k = rho_s d T^(1/2) * exp(b0 + b1 ln Theta)``, ``Theta = rho_s T / P``.

:func:`fit_energy` regresses the measured terms plane by plane (the flux divergence from the
measured T profile on a one-diameter stencil: ``objective="balance"``, an equation-error fit);
:func:`solve_energy` then integrates the balance on a run's planes for T with the measured shear
work, P and phi, and T held at its measured values on the first and last plane clear of the
walls.  ``objective="profile"`` (an output-error fit) chooses the coefficients for the ln T
error of those solved profiles instead, started from the balance fit: the balance fit is
dominated by the flowing planes, where the terms are large, and says little about how far T
reaches into a creeping zone, which the ratio of conduction to dissipation at small Theta
sets.  ``diffusion=False`` drops the flux (k = 0): the local closure ``sigma : D = Gamma``,
solved by :func:`local_temperature`.

Reduced units rho_s = d = 1.  The shear work is clipped at zero: sigma : D is non-negative in
a steady flow, and the measured value is negative only by noise in the creeping zones.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_banded
from scipy.optimize import least_squares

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


#: What :func:`fit_energy` minimises (module doc).
OBJECTIVES = ("balance", "profile")
#: The fit of the closure the predictive chute uses (``granflow solve --theta closure``): the
#: profile fit, the better of the two on the planar runs left out one geometry at a time
#: (lower rms ln Theta in 4 of 5 geometries and on their mean, 0.199 against 0.216).
CHUTE_OBJECTIVE = "profile"


def fit_energy(profiles: Sequence[Profile], diffusion: bool = True, step: int = STEP,
               objective: str = "balance") -> EnergyClosure:
    """Fit the coefficients of :class:`EnergyClosure` to measured planar runs.

    Parameters
    ----------
    profiles : sequence of Profile
        Training runs.  Every plane with a flux stencil takes part, valid or not: the balance
        holds in the creeping zones too, and there it is what fixes k.
    diffusion : bool
        Fit k as well (True) or the local closure k = 0 (False; ``"balance"`` only).
    step : int
        Stencil of the measured flux divergence in planes (the balance fit).
    objective : {"balance", "profile"}
        ``"balance"``: the relative balance residual on the measured T (soft-L1 loss).
        ``"profile"``: the ln T error of :func:`solve_energy`'s profiles on the interior planes,
        plain least squares (a robust loss would discount the large creeping-zone errors this
        fit is for), started from the balance fit.

    Returns
    -------
    EnergyClosure
        The fitted coefficients, each geometry weighted equally.

    Raises
    ------
    ValueError
        No runs, an unknown objective, or ``"profile"`` without diffusion.
    RuntimeError
        When the balance cannot be solved on a run during the profile fit (naming the run).
    """
    if not profiles:
        raise ValueError("no training runs for the energy closure")
    if objective not in OBJECTIVES:
        raise ValueError(f"unknown objective {objective!r}; expected one of {OBJECTIVES}")
    if objective == "profile" and not diffusion:
        raise ValueError("the profile objective needs the flux (diffusion=True): the local "
                         "closure's profile is its balance plane by plane")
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
    if objective == "balance":
        return unpack(sol.x)
    return _fit_profiles(profiles, weights, unpack(sol.x))


#: ln T error counted on every plane of a trial step whose balance cannot be solved on some
#: run: far above any solvable step's, so that the trust region shrinks away from it.
UNSOLVED = 1e3


def _fit_profiles(profiles: Sequence[Profile], weights, start: EnergyClosure) -> EnergyClosure:
    """The output-error fit of :func:`fit_energy` from ``start``: trust-region least squares on
    the weighted ln T residuals of the solved profiles, their Jacobian from the implicit
    function theorem (``du/dx = -(dG/du)^-1 dG/dx`` of the balance G, :func:`_terms`), each
    run's solve warm started from its last one.  A trial step that some run cannot solve
    counts :data:`UNSOLVED` (the start must solve: else the RuntimeError naming the run)."""
    last: dict = {}
    guesses = [None] * len(profiles)

    def solve_all(x):
        if last.get("x") is not None and np.array_equal(last["x"], x):
            return last["r"], last["J"]
        c = EnergyClosure(a=tuple(x[:3]), b=tuple(x[3:]))
        r, J = [], []
        try:
            for i, (p, w) in enumerate(zip(profiles, weights)):
                try:
                    T, jac_u, jac_x = _newton(c, p, guesses[i])
                except RuntimeError:  # a warm start far off: from the linear guess again
                    if guesses[i] is None:
                        raise
                    T, jac_u, jac_x = _newton(c, p)
                guesses[i] = T
                r.append(w[1:-1] * np.log(T / p.T)[1:-1])
                J.append(-w[1:-1, None] * solve_banded((1, 1), jac_u, jac_x))
        except RuntimeError:
            if not last:
                raise
            size = last["r"].size
            last.update(x=np.array(x), r=np.full(size, UNSOLVED), J=None)
            return last["r"], last["J"]
        last.update(x=np.array(x), r=np.concatenate(r), J=np.concatenate(J))
        return last["r"], last["J"]

    x0 = np.array([*start.a, *start.b])
    sol = least_squares(lambda x: solve_all(x)[0], x0, jac=lambda x: solve_all(x)[1],
                        method="trf", x_scale=1.0)
    return EnergyClosure(a=tuple(sol.x[:3]), b=tuple(sol.x[3:]))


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
    where the wall's own T is not part of the model), by damped Newton (:func:`_newton`) from
    ln T interpolated linearly between the ends, so that no DEM bulk T enters.  Raises if the
    solve does not converge.
    """
    if closure.b is None:
        return local_temperature(closure, p.work, p.P, p.phi)
    return _newton(closure, p)[0]


#: Newton's tolerance on the relative balance residual of every plane (:func:`_relative`).
NEWTON_TOL = 1e-10
#: Largest change of ln T on a plane in one Newton step.
NEWTON_STEP = 2.0


def _terms(closure: EnergyClosure, p: Profile, T):
    """The balance ``G = work + d/dz(k dT/dz) - Gamma`` on the interior planes of ``p`` at
    ``T``, its tridiagonal Jacobian in ln T (banded storage of
    :func:`scipy.linalg.solve_banded`) and its Jacobian in the coefficients
    ``(a0, a1, a2, b0, b1)``, all analytic (each coefficient enters through an exponent);
    also the scale ``work + |div| + Gamma`` of :func:`_relative` on those planes."""
    a1, b1 = closure.a[1], closure.b[1]
    work, h, lt = np.maximum(p.work, 0.0), p.h, np.log(T / p.P)
    k, gamma = closure.conductivity(T, p.P), closure.dissipation(T, p.P, p.phi)
    div = flux_divergence(k, T, h, 1)
    dT, kf = np.diff(T) / h, 0.5 * (k[1:] + k[:-1])
    # d(face flux)/d ln T of its lower (A) and upper (B) plane; dk/d ln T = (1/2 + b1) k
    A = (0.25 + 0.5 * b1) * k[:-1] * dT - kf * T[:-1] / h
    B = (0.25 + 0.5 * b1) * k[1:] * dT + kf * T[1:] / h
    jac_u = np.zeros((3, T.size - 2))
    jac_u[0, 1:] = B[1:-1] / h
    jac_u[1] = (A[1:] - B[:-1]) / h - (1.5 + a1) * gamma[1:-1]
    jac_u[2, :-1] = -A[1:-1] / h
    s = slice(1, -1)
    jac_x = np.stack([-gamma[s], -gamma[s] * lt[s], -gamma[s] * (p.phi[s] - PHI_REF), div[s],
                      flux_divergence(k * lt, T, h, 1)[s]], axis=1)
    G = (work + div - gamma)[s]
    return G, jac_u, jac_x, (work + np.abs(div) + gamma)[s]


def _newton(closure: EnergyClosure, p: Profile, guess=None, max_iter: int = 200):
    """Damped Newton for ln T on the interior planes of ``p`` (:func:`solve_energy`), the ends
    held at the measured T: steps capped at :data:`NEWTON_STEP` in ln T, halved until the
    scaled residual falls.  Returns T on all planes and the Jacobians of :func:`_terms` there.

    Raises
    ------
    RuntimeError
        Naming the run, when the end T are not positive and finite or the relative residual
        is not below :data:`NEWTON_TOL` after ``max_iter`` steps.
    """
    if not np.all(np.isfinite(p.T[[0, -1]]) & (p.T[[0, -1]] > 0)):
        raise RuntimeError(f"run {p.name!r}: the end planes' T {p.T[[0, -1]]} are not positive "
                           "and finite, the energy balance has no boundary values")
    ends = np.log(p.T[[0, -1]])
    u = (np.interp(p.z, p.z[[0, -1]], ends) if guess is None
         else np.log(np.asarray(guess, dtype=float)))
    u[[0, -1]] = ends
    G, jac_u, jac_x, scale = _terms(closure, p, np.exp(u))
    for _ in range(max_iter):
        if np.all(np.abs(G) < NEWTON_TOL * scale):
            return np.exp(u), jac_u, jac_x
        if not (np.all(np.isfinite(G)) and np.all(np.isfinite(jac_u))):
            break
        with np.errstate(all="ignore"):
            du = -solve_banded((1, 1), jac_u, G)
        if not np.all(np.isfinite(du)):
            break
        merit = np.sum((G / scale) ** 2)
        lam = min(1.0, NEWTON_STEP / np.max(np.abs(du)))
        while lam > 1e-8:
            trial = u.copy()
            trial[1:-1] += lam * du
            with np.errstate(all="ignore"):
                new = _terms(closure, p, np.exp(trial))
            # the merit at this iterate's scale, so that a step cannot win by raising it
            if np.all(np.isfinite(new[0])) and (np.sum((new[0] / scale) ** 2)
                                                < (1 - 1e-4 * lam) * merit):
                break
            lam *= 0.5
        else:
            break
        u, (G, jac_u, jac_x, scale) = trial, new
    raise RuntimeError(f"run {p.name!r}: the energy balance did not converge (max relative "
                       f"residual {np.max(np.abs(G / scale)):.2e} after Newton's steps)")
