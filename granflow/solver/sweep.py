"""Numerical-stability sweep of the chute solver: every case must end converged, with
its residual re-checked independently, or stopped with a diagnostic; never a silent NaN."""

from __future__ import annotations

import itertools
import time

import numpy as np

from granflow.solver import surface
from granflow.solver.api import build_problem, free_surface_problem, initial_state, run
from granflow.solver.diagnostics import SolverDivergence
from granflow.solver.equations import residual, residual_scales
from granflow.solver.problems.synthetic_chute import synthetic_chute
from granflow.solver.projection import solve_projection, stable_dt
from granflow.solver.settings import SolverSettings


def steady_case(angle_tan: float, grid: tuple[int, int], gdot_reg: float, noise: float,
                initial: str, tol: float = 1e-9, top: str = "traction") -> dict:
    """One steady solve of the synthetic chute; the outcome and its evidence as a row.

    Under ``top = 'free_surface'`` the flat top's solve is followed by the free surface's
    (:func:`granflow.solver.api.run`), whose residual (:func:`.surface.residual`, with ``h``) is
    the one re-checked; the detail adds the bulge ``h(0) - h(y_max)``."""
    row = {"solver": "steady", "angle_tan": angle_tan, "grid": f"{grid[0]}x{grid[1]}",
           "gdot_reg": gdot_reg, "noise": noise, "initial": initial, "top": top}
    prob = build_problem(synthetic_chute(angle_tan, noise=noise, seed=7), angle_tan,
                         SolverSettings(ny=grid[0], nz=grid[1], gdot_reg=gdot_reg))
    t0 = time.perf_counter()
    try:
        u, info = run(prob, "steady", initial, top, tol=tol)
    except SolverDivergence as exc:
        return {**row, "outcome": "diagnosed", "time_s": time.perf_counter() - t0,
                "iterations": exc.info.get("iteration"), "detail": str(exc)}
    detail = ""
    if top == "free_surface":
        prob = free_surface_problem(prob)
        x = surface.initial_state(prob, u, info["h"])
        r = surface.residual(x, prob) / surface.scales(prob)[:, None, None]
        h0, h1 = surface.end_heights(info["h"])
        detail, u = f", bulge {h0 - h1:.3g}", x
    else:
        r = residual(u, prob) / residual_scales(prob)[:, None, None]
    finite = bool(np.all(np.isfinite(u)))
    ok = finite and float(np.max(np.abs(r))) < tol
    return {**row, "outcome": "converged" if ok else "GARBAGE", "time_s": info["wall_time"],
            "iterations": info["iterations"], "residual": float(np.max(np.abs(r))),
            "detail": f"levels {len(info['levels'])}, max v_x {np.max(u[0]):.3g}, "
                      f"max transverse speed {np.max(np.hypot(u[1], u[2])):.3g}" + detail}


def projection_dt_cases(angle_tan: float = 0.6, grid=(10, 20), gdot_reg: float = 0.1,
                        factor: float = 100.0) -> list[dict]:
    """A user time step ``factor`` times the stable limit: refused, or reduced and marched."""
    prob = build_problem(synthetic_chute(angle_tan), angle_tan,
                         SolverSettings(ny=grid[0], nz=grid[1], gdot_reg=gdot_reg))
    u0 = initial_state(prob)
    dt = factor * stable_dt(u0, prob)
    rows = []
    base = {"solver": "projection", "angle_tan": angle_tan, "grid": f"{grid[0]}x{grid[1]}",
            "gdot_reg": gdot_reg, "noise": 0.0, "initial": "hydrostatic"}
    try:
        solve_projection(prob, u0, dt=dt, dt_policy="refuse", max_steps=10)
        rows.append({**base, "outcome": "GARBAGE", "detail": "accepted an unstable dt"})
    except ValueError as exc:
        rows.append({**base, "outcome": "refused", "detail": str(exc)})
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            u, info = solve_projection(prob, u0, dt=dt, max_steps=2000, check_every=100)
            outcome = "converged"
        except SolverDivergence as exc:
            u, info = exc.state, {"dt": exc.info["dt"]}
            outcome = "reduced, budget reached" if np.all(np.isfinite(u)) else "GARBAGE"
    rows.append({**base, "outcome": outcome,
                 "detail": f"dt {dt:.3g} -> {info['dt']:.3g}; warning: {len(caught) > 0}; "
                           f"fields finite: {bool(np.all(np.isfinite(u)))}"})
    return rows


#: Angles of the stability sweep: the paper's range and beyond it on both sides.
SWEEP_ANGLES = (0.40, 0.47, 0.55, 0.60, 0.70)


def full_sweep_cases() -> list[tuple]:
    """``(angle_tan, grid, gdot_reg, noise, initial)`` of the full stability sweep.

    One continuation down to gdot_reg = 1e-6 per case: on its way it solves at 1e-2 and 1e-4
    exactly as a case stopping there would (the levels 0.1, 0.01, ... do not depend on the
    target, and a failing level stops the case with its diagnostic), so one case covers the three
    regularisations.  Every grid up to 40 x 80 runs all four combinations of clean or noisy
    inputs and hydrostatic or zero initial guess; 80 x 160 (about 6 minutes a case) the hardest
    one only (noisy, zero).
    """
    small = itertools.product(SWEEP_ANGLES, ((10, 20), (20, 40), (40, 80)), (1e-6,),
                              (0.0, 0.05), ("hydrostatic", "zero"))
    large = itertools.product(SWEEP_ANGLES, ((80, 160),), (1e-6,), (0.05,), ("zero",))
    return [*small, *large]
