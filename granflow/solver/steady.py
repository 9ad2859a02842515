"""Direct steady solver: damped Newton with sparse LU, continuation in the gdot regularisation.

The steady equations of :mod:`.equations` (Eq. 21 without the time derivative, and
div(rho v) = 0) are solved for ``(v, P)`` together.  Each Newton step assembles the exact sparse
Jacobian by coloured differences (:mod:`.jacobian`, 100 residual evaluations on any grid) and
solves it with SuperLU; a backtracking line search on the scaled residual norm globalises it.
Because the effective viscosity ``mu1 P / gdot`` is unbounded as ``gdot -> 0``, the solve starts
at a large regularisation and lowers it geometrically to the requested one, each level starting
from the previous solution; a level that fails is bisected (in log gdot_reg) before giving up.
If the first level fails from the given guess (a poor one such as v = P = 0, where the law has
no strength), the solve restarts once from the Stokes solution of a Newtonian fluid with the same
inputs and boundary conditions (one linear solve).  A free-surface problem
(``Problem.free_surface``) takes the state of :mod:`.surface`, ``(v, P)`` and the surface
``h``, through the same iteration.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import scipy.sparse.linalg as spla

from granflow.solver import surface
from granflow.solver.diagnostics import History, SolverDivergence, worst
from granflow.solver.equations import residual, residual_scales
from granflow.solver.jacobian import ColouredJacobian
from granflow.solver.model import make_law
from granflow.solver.problem import Problem


def continuation_levels(target: float, start: float, factor: float = 10.0) -> list[float]:
    """Regularisations from ``start`` down to ``target`` (geometric, ratio ``factor``)."""
    if target <= 0.0 or target >= start:
        return [float(target)]
    n = int(np.ceil(np.log(start / target) / np.log(factor) - 1e-9))
    return [float(v) for v in np.geomspace(start, target, n + 1)]


def newton(prob: Problem, u0: np.ndarray, tol: float = 1e-9, max_iter: int = 40,
           history: History | None = None, jac: ColouredJacobian | None = None) -> np.ndarray:
    """Damped Newton iteration on one problem (fixed regularisation).

    Converged when ``max |R| / scale < tol`` in every row (scales of
    :func:`.equations.residual_scales`).  Raises :class:`SolverDivergence` otherwise.
    """
    g = prob.grid
    fun, scale = _system(prob)
    jac = jac or jacobian(prob)
    history = history if history is not None else History()
    u = u0.copy()
    r = fun(u)
    norm = _norm(r, scale)
    for it in range(max_iter + 1):
        rinf = np.max(np.abs(r / scale)) if np.all(np.isfinite(r)) else np.inf
        history.add(gdot_reg=prob.gdot_reg, iteration=it, residual_max=rinf, residual_l2=norm)
        if rinf < tol:
            return u
        if it == max_iter or not np.isfinite(rinf):
            break
        J = jac(fun, u, r)
        try:
            du = spla.splu(J, permc_spec="MMD_ATA").solve(-r.ravel()).reshape(u.shape)
        except RuntimeError as exc:  # singular factor
            raise SolverDivergence(f"singular Newton matrix at gdot_reg={prob.gdot_reg:g}, "
                                   f"iteration {it}: {exc}",
                                   {"iteration": it, "gdot_reg": prob.gdot_reg,
                                    **worst(r / scale, g)}) from exc
        step = _line_search(fun, u, du, norm, scale)
        if step is None:
            break
        u, r, norm = step
    info = {"iteration": it, "gdot_reg": prob.gdot_reg, **worst(r / scale, g)}
    raise SolverDivergence(
        f"Newton stopped at gdot_reg={prob.gdot_reg:g}, iteration {it}: worst residual "
        f"{info['residual']} = {info['value']:.3g} (scaled) at y={info['y']:.3g}, z={info['z']:.3g}",
        info)


def _system(prob: Problem):
    """Residual function and row scales (broadcastable to the state) of the steady equations."""
    if prob.free_surface:
        surface.check(prob)
        return (lambda x: surface.residual(x, prob)), surface.scales(prob)[:, None, None]
    return (lambda x: residual(x, prob)), residual_scales(prob)[:, None, None]


def jacobian(prob: Problem):
    """The Jacobian assembler of the problem's steady equations."""
    if prob.free_surface:
        return surface.SurfaceJacobian(prob)
    return ColouredJacobian(4, 4, prob.grid.ny, prob.grid.nz)


_SIGMA_START = 10.0  # first pseudo-transient shift (1 / pseudo time step, units sqrt(G/d))
_SIGMA_NEWTON = 1e-6  # shift (1/time, units sqrt(G/d)) below which PTC hands back to Newton


def _line_search(fun, u, du, norm, scale):
    """Backtracking on the scaled residual norm; ``(u, r, norm)`` or None when it stalls."""
    lam = 1.0
    while lam > 1e-4:
        un = u + lam * du
        rn = fun(un)
        nn = _norm(rn, scale)
        if np.isfinite(nn) and nn < (1.0 - 1e-4 * lam) * norm:
            return un, rn, nn
        lam *= 0.5
    return None


def _norm(r, scale):
    return float(np.sqrt(np.mean((r / scale) ** 2)))


def solve_steady(prob: Problem, u0: np.ndarray, reg_start: float = 0.1, factor: float = 10.0,
                 tol: float = 1e-9, max_iter: int = 40, max_bisections: int = 4,
                 level_callback=None, stokes_viscosity: float = 10.0):
    """Steady solution at ``prob.gdot_reg`` by continuation from ``reg_start``.

    Parameters
    ----------
    prob : Problem
    u0 : ndarray, shape (4, ny, nz)
        Initial guess ``(v_x, v_y, v_z, P)``; for a free-surface problem, shape (5, ny, nz)
        from :func:`.surface.initial_state`.
    reg_start : float
        First regularisation of the continuation (not above the target's order of magnitude: the
        target is always the last level).
    tol : float
        Scaled residual tolerance of every level.
    stokes_viscosity : float
        Viscosity (units rho_s sqrt(G d^3)) of the Newtonian restart.
    level_callback : callable, optional
        ``level_callback(gdot_reg, u, elapsed_s)`` after each converged level (convergence studies
        in the regularisation take all levels from one continuation).

    Returns
    -------
    u : ndarray
    info : dict
        ``history`` (:class:`History`), ``iterations`` (Newton steps in all), ``levels``,
        ``wall_time`` (s), ``converged``.
    """
    t0 = time.perf_counter()
    jac = jacobian(prob)
    history = History()
    levels = continuation_levels(prob.gdot_reg, reg_start, factor)
    done = []
    u = u0.copy()
    pending = list(levels)
    bisections, restarted = 0, False
    while pending:
        reg = pending[0]
        try:
            u = newton(prob.with_reg(reg), u, tol, max_iter, history, jac)
            done.append(pending.pop(0))
            if level_callback is not None:
                level_callback(reg, u, time.perf_counter() - t0)
        except SolverDivergence:
            if not done and not restarted:
                restarted = True
                stokes = replace(prob, law=make_law("newtonian", eta=stokes_viscosity))
                u = newton(stokes, u0, tol, max_iter, history, jac)
                continue
            if not done or bisections >= max_bisections:
                raise
            bisections += 1
            pending.insert(0, float(np.sqrt(done[-1] * reg)))
    iters = int(np.sum(np.diff(history.column("iteration")) > 0))
    return u, {"history": history, "iterations": iters, "levels": done, "stokes_restart": restarted,
               "wall_time": time.perf_counter() - t0, "converged": True,
               "criterion": f"max scaled steady residual < {tol:g} at every level"}
