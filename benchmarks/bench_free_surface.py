"""Free-surface mode of the steady solver: run time against error of the surface h(y), and its
stability.

Run: ``python -m benchmarks free_surface`` (about 6 cpu-minutes).  Three parts:

- Fluid (:data:`FLUID`): the constant-coefficient second-order fluid in an open channel against
  its first-order theory.
- Chute (:func:`chute_grids`): the catalog's DEM chute at one angle, second order with the
  catalog's calibration, as ``granflow solve --top free_surface`` solves it, on three grids.
- Stability (:func:`stability`): the SYNTHETIC chute of ``granflow.solver.sweep`` over its angle
  range, clean and noisy, under a free surface.
"""

from __future__ import annotations

import os
import time
from dataclasses import replace

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from benchmarks.bench_stability import summary
from granflow import catalog
from granflow.solver import surface
from granflow.solver.api import (
    build_problem,
    dem_metrics,
    free_surface_problem,
    initial_state,
    to_dataset,
)
from granflow.solver.api import run as run_solver
from granflow.solver.problems import second_order_fluid
from granflow.solver.settings import SolverSettings
from granflow.solver.steady import solve_steady
from granflow.solver.sweep import SWEEP_ANGLES, steady_case
from granflow.workflow import parameter_functions

#: The fluid part's problem and measures, as the section states them.
FLUID = """Problem: the constant-coefficient second-order fluid in the open channel of
``granflow.solver.problems.second_order_fluid`` (10 d x 10 d half channel, no-slip wall at
y = 10 d, tan(theta) = 0.5, eta = 5, rho = 0.6) with ``k = alpha2 + 2 alpha3 = +-0.125``,
alpha3 = 0.  ``e_theory``: the part of ``h - mean(h)`` odd in k against the first-order theory
``delta h = -k (a^2/2 - s w) / (rho G cos theta) + c`` (relative to its peak-to-peak), rms and
max over the columns; ``e_fine``: the k = +0.125 surface against the 64 x 64 one, interpolated
linearly onto each grid's columns (rms over the peak-to-peak).  Times are medians of three solves
(one on 64 x 64) from the flat hydrostatic state, beside the flat-top solve of the same fluid."""
K = 0.125
GRIDS = (8, 16, 32, 64)
#: The chute angle and grids of :func:`chute_grids` (the last one the reference).
CHUTE_ANGLE = 0.60
CHUTE_GRIDS = ((10, 20), (20, 40), (40, 80))
#: ``(grid, gdot_reg)`` of the stability sweep, each at every angle, clean and noisy.
STABILITY_CASES = (((10, 20), 1e-3), ((10, 20), 1e-6), ((20, 40), 1e-3))


def _timed(repeats, fn, *args):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn(*args)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def _surface(n, k):
    prob = replace(second_order_fluid.problem(n, n, alpha2=k, alpha3=0.0), free_surface=True)
    x, info = solve_steady(prob, surface.initial_state(prob, initial_state(prob)))
    h = surface.split(x)[1]
    return prob, h - h.mean(), info


def _odd_part_error(prob, h_plus, h_minus) -> np.ndarray:
    """The part of the surface odd in k less the first-order theory, over the theory's
    peak-to-peak, at the columns."""
    theory = second_order_fluid.first_order_surface(prob)
    return (0.5 * (h_plus - h_minus) - theory) / np.ptp(theory)


def _odd_part_rms(n, k):
    """e_theory rms of the surfaces at +-k on an n x n grid."""
    prob, h_plus, _ = _surface(n, k)
    _, h_minus, _ = _surface(n, -k)
    return float(np.sqrt(np.mean(_odd_part_error(prob, h_plus, h_minus) ** 2)))


def _chute_solve(inputs, angle, grid, params):
    """One free-surface solve of the chute as ``granflow solve --top free_surface`` does it."""
    s = SolverSettings(ny=grid[0], nz=grid[1], top="free_surface")
    prob = build_problem(inputs, angle, s, params)
    u, info = run_solver(prob, s.solver, s.initial, s.top)
    fp = free_surface_problem(prob)
    ds = to_dataset(u, fp, info, s.solver, angle)
    h0, h1 = surface.end_heights(info["h"])
    m = dem_metrics(ds, inputs, fp)
    flat_mass = surface.mass(fp, np.full(fp.grid.ny, fp.grid.z_max))
    return {"grid": fp.grid, "u": u, "bulge": h0 - h1, "time": info["wall_time"],
            "start_time": info["start_wall_time"], "iterations": info["iterations"],
            "vx_dem": m["vx_rel_l2_flowing"], "transverse_dem": m["transverse_rel_l2"],
            "mass": abs(surface.mass(fp, info["h"]) / flat_mass - 1.0)}


def _on(fine, coarse_grid, field: int) -> np.ndarray:
    """Field ``field`` of the ``fine`` solution at the cells of ``coarse_grid``, linear in
    (y, zeta): both grids' cells follow their own surfaces."""
    g = fine["grid"]
    interp = RegularGridInterpolator((g.y, g.z), fine["u"][field], bounds_error=False,
                                     fill_value=None)
    Y, Z = coarse_grid.points("c")
    return interp(np.stack([Y, Z], axis=-1))


def chute_grids(angle: float = CHUTE_ANGLE, grids=CHUTE_GRIDS) -> str:
    """Run time against error of the free surface on the catalog's DEM chute at ``angle``."""
    inputs = catalog.chute_fields(angles=[angle]).isel(angle=0).load()
    params = parameter_functions("calibration")
    rows = [_chute_solve(inputs, angle, g, params) for g in grids]
    fine = rows[-1]
    lines = [f"Chute, tan theta = {angle:.2f}: catalog DEM phi and Theta, second order with the "
             "catalog's calibration, gdot_reg 1e-3, the flat top under the DEM traction then the "
             f"free surface (`granflow solve --top free_surface`).  Against the {grids[-1][0]} x "
             f"{grids[-1][1]} solution: the bulge h(0) - h(10 d) and v_x (relative L2 over the "
             "cells, the finer solution interpolated linearly in (y, zeta)); against the DEM: "
             "v_x in the flowing zone and the transverse velocity (the entries' dem_metrics); "
             "mass: |relative change of the cross-section mass| (held by the mass row).", "",
             "| grid | flat-top start (s) | free surface (s) | Newton steps | bulge (d) | "
             "bulge - finest (d) | v_x vs finest | e_vx vs DEM | e_t vs DEM | mass |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for g, r in zip(grids, rows):
        if r is fine:
            against = "reference | reference"
        else:
            ref = _on(fine, r["grid"], 0)
            rel = np.sqrt(np.sum((r["u"][0] - ref) ** 2) / np.sum(ref**2))
            against = f"{r['bulge'] - fine['bulge']:+.3f} | {rel:.2e}"
        lines.append(f"| {g[0]}x{g[1]} | {r['start_time']:.3g} | {r['time'] - r['start_time']:.3g} "
                     f"| {r['iterations']} | {r['bulge']:.3f} | {against} | {r['vx_dem']:.3f} | "
                     f"{r['transverse_dem']:.3f} | {r['mass']:.1e} |")
    return "\n".join(lines) + "\n"


def stability(angles=SWEEP_ANGLES, cases=STABILITY_CASES, noises=(0.0, 0.05)) -> str:
    """The free-surface solve over the stability sweep's angles (SYNTHETIC chute inputs)."""
    rows = [steady_case(a, grid, reg, noise, "hydrostatic", top="free_surface")
            for a in angles for grid, reg in cases for noise in noises]
    return "\n".join([
        "Stability: the SYNTHETIC chute of `granflow.solver.sweep` (paper's parameter functions, "
        "noise: multiplicative), flat top then free surface from the hydrostatic state; the "
        "residual of (v, P, h) re-checked independently (`granflow.solver.sweep.steady_case`). "
        "Iterations and levels: the free-surface solve's (at the target gdot_reg); time: both "
        "solves'.", "", summary(rows)]) + "\n"


def run() -> str:
    load = os.getloadavg()[0]
    rows = {}
    for n in GRIDS:
        repeats = 1 if n == GRIDS[-1] else 3
        t_free, (prob, h_plus, info) = _timed(repeats, _surface, n, K)
        _, h_minus, _ = _surface(n, -K)
        flat = second_order_fluid.problem(n, n, alpha2=K, alpha3=0.0)
        t_flat, _ = _timed(repeats, solve_steady, flat, initial_state(flat))
        odd = _odd_part_error(prob, h_plus, h_minus)
        rows[n] = {"y": prob.grid.y, "h": h_plus, "t_free": t_free, "t_flat": t_flat,
                   "iterations": info["iterations"], "rms": np.sqrt(np.mean(odd**2)),
                   "max": np.max(np.abs(odd))}
    fine = rows[GRIDS[-1]]
    lines = [
        "## Chute solver: free surface, run time against error",
        "",
        FLUID.replace("\n", " "),
        f"Load average at the start: {load:.1f} on {os.cpu_count()} cores (shared with other jobs).",
        "",
        "| grid | free-surface solve (s) | Newton steps | flat-top solve (s) | e_theory rms | "
        "e_theory max | e_fine rms |",
        "|---|---|---|---|---|---|---|",
    ]
    for n, r in rows.items():
        e_fine = (np.sqrt(np.mean((np.interp(r["y"], fine["y"], fine["h"]) - r["h"]) ** 2))
                  / np.ptp(fine["h"]) if n != GRIDS[-1] else None)
        lines.append(f"| {n}x{n} | {r['t_free']:.3g} | {r['iterations']} | {r['t_flat']:.3g} | "
                     f"{r['rms']:.2e} | {r['max']:.2e} | "
                     + (f"{e_fine:.2e} |" if e_fine is not None else "reference |"))
    e = np.array([rows[n]["rms"] for n in GRIDS])
    orders = ", ".join(f"{o:.2f}" for o in np.log2(e[:-1] / e[1:]))
    half = {n: _odd_part_rms(n, K / 2) for n in GRIDS[-2:]}
    lines += ["", f"Observed order of e_theory rms between successive grids: {orders}.  The odd "
              f"part still holds the theory's O(k^3) remainder: with k halved, e_theory rms is "
              + ", ".join(f"{v:.2e} on {n}x{n}" for n, v in half.items())
              + f" (order {np.log2(half[GRIDS[-2]] / half[GRIDS[-1]]):.2f}).", ""]
    lines += [chute_grids(), stability(),
              f"Load average at the end: {os.getloadavg()[0]:.1f}."]
    return "\n".join(lines) + "\n"
