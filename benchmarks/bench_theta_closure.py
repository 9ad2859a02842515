"""The predictive chute of issue #18 (Theta and phi from the energy closure, coupled with the
momentum balance by an outer fixed-point iteration): run time against error on three grids at
one catalog angle, and its stability over the angles of the solver's stability sweep; each
under both tops of :data:`TOPS`, the flat top under the DEM traction and the free surface (the
fully predictive chute of issue #19).

1. tan theta = :data:`ANGLE` of the catalog's DEM chute, the closure and phi(I) fitted on the
   catalog's planar runs, the catalog's calibration: grids :data:`GRIDS`; wall time, outer
   iterations, v_x and transverse relative L2 errors against DEM, rms ln Theta against DEM,
   and the v_x difference from the finest grid's (at the coarse cells, interpolated in y and
   the normalised height zeta, which under a free surface the cells keep).
2. The SYNTHETIC chute of ``granflow.solver.problems.synthetic_chute`` at every angle of
   :data:`granflow.solver.sweep.SWEEP_ANGLES`, clean and with 5 % noise, on 10 x 20 cells,
   with the same closure and the paper's parameter functions: every case must end converged
   (the fields finite, and re-checked: the stored Theta the closure's fixed point on the
   stored flow, :func:`granflow.closure.chute.fixed_point_gap` at most the outer tolerance),
   unconverged and flagged so, or stopped with a diagnostic; GARBAGE is anything else.

Run: ``python -m benchmarks theta_closure`` (about 11 cpu-minutes, 6 of them the free surface).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from granflow import catalog
from granflow.closure.chute import base_theta, fixed_point_gap, solve_predictive
from granflow.rheology.parameters import PAPER
from granflow.solver.api import build_problem, dem_metrics, sample_inputs, to_dataset
from granflow.solver.diagnostics import SolverDivergence
from granflow.solver.problems.synthetic_chute import synthetic_chute
from granflow.solver.settings import SolverSettings
from granflow.solver.sweep import SWEEP_ANGLES
from granflow.workflow import fit_theta_closure, parameter_functions

#: Catalog angle of the run-time-against-error study, and its grids (ny, nz).
ANGLE = 0.55
GRIDS = ((10, 20), (20, 40), (30, 60))
#: Outer tolerance of :func:`solve_predictive` (its default).
TOL = 1e-3
#: Top boundaries of both parts.
TOPS = ("traction", "free_surface")


def _solve(inputs, angle, closure, law, settings, params):
    """One predictive solve: ``(u, prob, info, wall_s, theta_bc)``."""
    bc = base_theta(inputs, build_problem(inputs, angle, settings, params).grid)
    t0 = time.perf_counter()
    u, prob, info = solve_predictive(inputs, angle, closure, law, settings, params,
                                     theta_bc=bc, tol=TOL)
    return u, prob, info, time.perf_counter() - t0, bc


def grid_rows(closure, law) -> list[dict]:
    """Part 1 (module doc)."""
    inputs = catalog.chute_fields(angles=[ANGLE]).isel(angle=0).load()
    params = parameter_functions("calibration")
    rows = []
    for top in TOPS:
        solved = []
        for ny, nz in GRIDS:
            s = SolverSettings(ny=ny, nz=nz, top=top)
            u, prob, info, wall, _ = _solve(inputs, ANGLE, closure, law, s, params)
            ds = to_dataset(u, prob, info["momentum"], s.solver, ANGLE)
            m = dem_metrics(ds, inputs, prob)
            Y = prob.grid.points("c")[0]
            Z = np.broadcast_to(ds["z"].values, Y.shape)  # under a surface z (y, zeta)
            dem_theta = sample_inputs(inputs, ("Theta",), Y, Z)["Theta"]
            solved.append((prob.grid, u[0], {
                "top": top, "grid": f"{ny} x {nz}", "wall_s": wall, "outer": info["outer"],
                "converged": info["converged"], "vx": m["vx_rel_l2_flowing"],
                "transverse": m["transverse_rel_l2"],
                "theta_rms_log": float(np.sqrt(np.mean(np.log(prob.theta.c / dem_theta) ** 2)))}))
        fine_grid, fine_vx, _ = solved[-1]
        fine = RegularGridInterpolator((fine_grid.y, _zeta(fine_grid)), fine_vx,
                                       bounds_error=False, fill_value=None)
        for grid, vx, row in solved:
            Y, zeta = np.meshgrid(grid.y, _zeta(grid), indexing="ij")
            ref = fine(np.stack([Y, zeta], -1))
            row["vs_finest"] = float(np.linalg.norm(vx - ref) / np.linalg.norm(ref))
            rows.append(row)
    return rows


def _zeta(grid) -> np.ndarray:
    """Normalised heights of the cell centres, (z - z_min) / (z_max - z_min)."""
    return (grid.z - grid.z_min) / (grid.z_max - grid.z_min)


def stability_row(angle, noise, closure, law, top="traction") -> dict:
    """Part 2, one case (module doc)."""
    row = {"angle": angle, "noise": noise, "top": top}
    s = SolverSettings(ny=10, nz=20, top=top)
    inputs = synthetic_chute(angle, noise=noise, seed=7)
    t0 = time.perf_counter()
    try:
        u, prob, info, wall, bc = _solve(inputs, angle, closure, law, s, PAPER)
    except (SolverDivergence, RuntimeError) as exc:
        return row | {"outcome": "diagnosed", "wall_s": time.perf_counter() - t0,
                      "detail": str(exc)[:160]}
    finite = bool(np.all(np.isfinite(u)) and np.all(np.isfinite(prob.theta.c)))
    gap = (fixed_point_gap(u, prob, closure, law, bc, s.p_floor, h=info["momentum"].get("h"))
           if finite else np.nan)
    if not finite or (info["converged"] and not gap <= TOL):
        outcome = "GARBAGE"
    else:
        outcome = "converged" if info["converged"] else "not converged, flagged"
    return row | {"outcome": outcome, "wall_s": wall, "outer": info["outer"], "gap": gap,
                  "detail": f"last change {info['changes'][-1]:.1e}, Theta "
                            f"{prob.theta.c.min():.2g}-{prob.theta.c.max():.2g}, max v_x "
                            f"{u[0].max():.3g}"}


def run() -> str:
    t0 = time.perf_counter()
    closure, law = fit_theta_closure()
    grids = grid_rows(closure, law)
    cases = [stability_row(a, n, closure, law, top) for top in TOPS for a in SWEEP_ANGLES
             for n in (0.0, 0.05)]
    counts = {}
    for r in cases:
        counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
    lines = ["## Predictive chute (issues #18, #19): Theta closure, run time against error", "",
             (f"Catalog DEM chute at tan theta = {ANGLE}, second order, the catalog's "
              "calibration, Theta and phi from the energy closure and phi(I) fitted on the "
              "catalog's planar runs, Theta held at DEM's on the base; outer fixed point to "
              f"max |d ln Theta| < {TOL:g}.  Top: the flat top under the DEM traction, or the "
              "free surface (the fully predictive chute: no DEM traction, DEM's cross-section "
              "mass).  Errors against DEM on the cells (v_x: flowing zone); 'v_x vs finest': "
              "relative L2 difference from the finest grid's v_x of the same top."),
             "", "| top | grid | wall time (s) | outer iterations | converged | v_x rel L2 | "
             "(v_y, v_z) rel L2 | rms ln Theta | v_x vs finest |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in grids:
        lines.append(f"| {r['top']} | {r['grid']} | {r['wall_s']:.3g} | {r['outer']} | "
                     f"{r['converged']} | "
                     f"{r['vx']:.3f} | {r['transverse']:.3f} | {r['theta_rms_log']:.3f} | "
                     f"{r['vs_finest']:.3g} |")
    lines += ["", ("Stability over the sweep's angles: SYNTHETIC chute (granflow.solver.problems."
                   "synthetic_chute, seed 7), 10 x 20 cells, paper's parameter functions, the "
                   "same closure.  Outcomes: " + ", ".join(f"{k} {v}" for k, v in
                                                          sorted(counts.items()))
                   + " (GARBAGE: fields not finite, or converged but the stored Theta not the "
                   f"closure's fixed point within {TOL:g}; none is allowed)."), "",
              "| top | tan theta | noise | outcome | outer iterations | fixed-point gap | "
              "wall time (s) | detail |", "|---|---|---|---|---|---|---|---|"]
    for r in cases:
        lines.append(f"| {r['top']} | {r['angle']:.2f} | {r['noise']:g} | {r['outcome']} | "
                     f"{r.get('outer', '')} | {r.get('gap', float('nan')):.2g} | "
                     f"{r['wall_s']:.3g} | {r['detail']} |")
    lines += ["", f"Wall time {time.perf_counter() - t0:.0f} s, one process."]
    return "\n".join(lines)
