"""The paper's explicit Chorin-type projection method (Section 3.2, Eqs. 22-24).

One step from ``(v^n, P^n)``:

1. ``v* = v^n + dt [ -(v^n . grad) v^n + (1/rho) div sigma'(v^n, P^n) + G ]`` (Eq. 22), with the
   top face carrying ``sigma' = t + P_top z_hat`` and ``P_top`` from DEM sigma_zz and the
   extrapolated velocity gradient (:func:`.equations.top_pressure`).
2. ``P^{n+1}`` from the discrete mass balance of ``v^{n+1}`` (Eq. 24: ``div(rho v^{n+1}) = 0``
   with ``v^{n+1}`` from step 3), including the Rhie-Chow term of :func:`.equations.mass_flux`.
   With ``stabilisation = dt`` and no Rhie-Chow term this is the paper's
   ``lap P = div(rho v*) / dt``; the pressure matrix depends only on ``dt`` and rho and is
   factorised once per time step size.  The bottom condition ``dP/dz = (rho/dt) v*_z`` is implied by
   the no-slip ghost cells.
3. ``v^{n+1} = v* - (dt/rho) grad P^{n+1}`` (Eq. 23).

At a fixed point ``v^{n+1} = v^n`` the steady equations of :mod:`.equations` hold exactly, so the
projection and the steady solver converge to the same discrete solution.

The time step is chosen automatically from the explicit viscous limit
``dt <= rho / (2 (4/3) eta_eff (1/hy^2 + 1/hz^2))`` with ``eta_eff = c1/2 + (|c2| + |c3|) gdot/2``
(the secant viscosity of Eq. 5) and the advective limits ``dt <= h/|v|`` and ``dt <= 2 nu/|v|^2``,
times a safety factor, and re-evaluated every ``check_every`` steps.  A user ``dt`` above the
limit is reduced (with a :class:`granflow.GranflowWarning`) or refused.  The march stops when
``max |v^{n+1} - v^n| / (dt G) < tol`` (the steady momentum residual over rho G).
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import scipy.sparse.linalg as spla

from granflow import GranflowWarning
from granflow.solver.diagnostics import History, SolverDivergence, worst
from granflow.solver.equations import (
    continuity,
    momentum_parts,
    pressure_gradient,
    residual,
    residual_scales,
    state_at,
)
from granflow.solver.grid import RULES, pad
from granflow.solver.jacobian import ColouredJacobian
from granflow.solver.problem import Problem


def stable_dt(u: np.ndarray, prob: Problem, safety: float = 0.5, cfl: float = 0.5) -> float:
    """Largest stable explicit time step at state ``u`` (module docstring)."""
    g = prob.grid
    inv_h2 = 1.0 / g.hy**2 + 1.0 / g.hz**2
    nu_min, dt = np.inf, np.inf
    for where in ("fy", "fz"):
        s = state_at(u, prob, where)
        c1, c2, c3 = (np.broadcast_to(c, s.gdot.shape)
                      for c in prob.law.coefficients(s.gdot, s.P, getattr(prob.theta, where)))
        eta = 0.5 * np.abs(c1) + 0.5 * (np.abs(c2) + np.abs(c3)) * s.gdot
        nu = eta / getattr(prob.rho, where)
        dt = min(dt, float(np.min(1.0 / (2.0 * (4.0 / 3.0) * nu * inv_h2))))
        nu_min = min(nu_min, float(np.min(nu)))
    vmax = float(np.max(np.abs(u[1:3]))) if np.all(np.isfinite(u)) else np.inf
    if vmax > 0:
        dt = min(dt, cfl * min(g.hy, g.hz) / vmax, 2.0 * nu_min / vmax**2)
    return safety * dt


class _Pressure:
    """Factorised pressure matrix of step 2 for one ``dt``."""

    def __init__(self, prob: Problem, dt: float):
        g = prob.grid
        self.prob, self.dt = prob, dt

        def fun(p):
            v = -dt / prob.rho.c * pressure_gradient(pad(p[0], RULES[prob.side][3]), prob, 0.0)
            return continuity(np.concatenate([v, p]), prob)[None]

        M = ColouredJacobian(1, 1, g.ny, g.nz, radius=3)(fun, np.zeros((1,) + g.shape), step=np.ones(1))
        self.lu = spla.splu(M)

    def solve(self, vstar: np.ndarray, p_top) -> np.ndarray:
        prob, dt = self.prob, self.dt
        g = prob.grid
        v = vstar - dt / prob.rho.c * pressure_gradient(np.zeros((g.ny + 2, g.nz + 2)), prob, p_top)
        b = continuity(np.concatenate([v, np.zeros((1,) + g.shape)]), prob)
        return self.lu.solve(-b.ravel()).reshape(g.shape)


def solve_projection(prob: Problem, u0: np.ndarray, dt: float | None = None,
                     dt_policy: str = "reduce", tol: float = 1e-6, safety: float = 0.5,
                     check_every: int = 50, max_steps: int = 10_000_000,
                     max_wall_time: float = 3600.0, v_limit: float = 1e3, callback=None):
    """March Eqs. 22-24 to steady state.

    Parameters
    ----------
    prob : Problem
    u0 : ndarray, shape (4, ny, nz)
    dt : float, optional
        User time step; default automatic (:func:`stable_dt`, re-evaluated as the flow develops).
    dt_policy : {'reduce', 'refuse'}
        What to do with a user ``dt`` above the stable limit.
    tol : float
        Steady-state criterion ``max |dv/dt| / G < tol``.
    check_every : int
        Steps between convergence checks and time-step re-evaluation.
    max_steps, max_wall_time : int, float
        Budget; exceeding it raises :class:`SolverDivergence` (``exc.state`` holds the last state).
    v_limit : float
        Speed (units sqrt(G d)) taken as a blow-up.
    callback : callable, optional
        ``callback(step, u, elapsed_s) -> bool`` at every check; ``True`` stops the march as
        converged on the caller's criterion (benchmarks: time to a given error).

    Returns
    -------
    u : ndarray
    info : dict
        ``history``, ``iterations`` (time steps), ``wall_time``, ``converged``, ``criterion``,
        ``dt`` (last), ``dt_reduced`` (bool), ``time`` (physical time marched).
    """
    if dt_policy not in ("reduce", "refuse"):
        raise ValueError(f"dt_policy must be 'reduce' or 'refuse', got {dt_policy!r}")
    if prob.free_surface:
        raise ValueError("free_surface: the projection solver has a flat top only; solve a "
                         "free-surface problem with the steady solver")
    t0 = time.perf_counter()
    G = float(np.linalg.norm(prob.gravity))
    scale = residual_scales(prob)[:, None, None]
    u = u0.copy()
    auto = dt is None
    dt_lim = stable_dt(u, prob, safety)
    dt_reduced = False
    if auto:
        dt = dt_lim
    elif dt > dt_lim:
        if dt_policy == "refuse":
            raise ValueError(f"dt = {dt:g} exceeds the stable limit {dt_lim:g} (advective and "
                             "viscous, module docstring of granflow.solver.projection)")
        warnings.warn(f"dt = {dt:g} exceeds the stable limit {dt_lim:g}; reduced to it",
                      GranflowWarning, stacklevel=2)
        dt, dt_reduced = dt_lim, True
    pressure = _Pressure(prob, dt)
    with np.errstate(over="ignore", invalid="ignore"):  # a blow-up is diagnosed below
        return _march(prob, u, dt, auto, dt_reduced, pressure, tol, safety, check_every,
                      max_steps, max_wall_time, v_limit, callback, G, scale, t0)


def _march(prob, u, dt, auto, dt_reduced, pressure, tol, safety, check_every, max_steps,
           max_wall_time, v_limit, callback, G, scale, t0):
    history = History()
    rho = prob.rho.c
    n, t_phys = 0, 0.0
    while True:
        A, _, p_top = momentum_parts(u, prob, None)
        vstar = u[:3] + dt * A / rho
        P = pressure.solve(vstar, p_top)
        v = vstar - dt / rho * pressure_gradient(pad(P, RULES[prob.side][3]), prob, p_top)
        n += 1
        t_phys += dt
        if n % check_every and n < max_steps:
            u[:3], u[3] = v, P
            continue
        rate = np.max(np.abs(v - u[:3])) / (dt * G) if np.all(np.isfinite(v)) else np.inf
        u[:3], u[3] = v, P
        history.add(iteration=n, time=t_phys, dt=dt, rate=rate, mean_vx=float(np.mean(v[0])))
        if not np.isfinite(rate) or np.max(np.abs(v)) > v_limit:
            r = residual(u, prob) / scale
            raise SolverDivergence(f"projection blew up at step {n} (dt = {dt:g}): "
                                   f"{worst(r, prob.grid)}", {"iteration": n, "dt": dt,
                                                              **worst(r, prob.grid)})
        stop = callback is not None and callback(n, u, time.perf_counter() - t0)
        if rate < tol or stop:
            return u, {"history": history, "iterations": n, "wall_time": time.perf_counter() - t0,
                       "converged": True, "dt": dt, "dt_reduced": dt_reduced, "time": t_phys,
                       "criterion": "caller's callback" if stop and rate >= tol
                       else f"max|dv/dt|/G < {tol:g}"}
        if n >= max_steps or time.perf_counter() - t0 > max_wall_time:
            r = residual(u, prob) / scale
            exc = SolverDivergence(
                f"projection not steady after {n} steps ({time.perf_counter() - t0:.0f} s): "
                f"max|dv/dt|/G = {rate:.3g} > {tol:g}",
                {"iteration": n, "dt": dt, "rate": rate, **worst(r, prob.grid)})
            exc.state = u
            raise exc
        dt_lim = stable_dt(u, prob, safety)
        if dt > dt_lim or (auto and dt < 0.5 * dt_lim):
            dt = dt_lim if auto else min(dt, dt_lim)
            dt_reduced = dt_reduced or not auto
            pressure = _Pressure(prob, dt)
