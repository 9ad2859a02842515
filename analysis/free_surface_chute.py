"""The chute with a predicted free surface: h(y) and its bulge per angle and variant, against the
DEM surface and beside the DEM-traction baseline.

Usage::

    python analysis/free_surface_chute.py [--angles 0.6 ...] [--variants second_order ...]
                                          [--ny 20 --nz 40] [--out TABLE.md] [--json TABLE.json]

For each catalog chute angle and model variant, with the catalog's own calibration (as
``granflow solve`` uses it): the flat-top solve with the DEM top traction (the baseline), then
the free-surface solve (:mod:`granflow.solver.surface`, traction-free, no DEM traction), started
from the baseline, for two density models: ``dem``, rho = phi of the DEM sampled on the solver
rectangle and carried with each column as the surface moves; ``uniform``, its mean over y at
each height of the rectangle (the same cross-section mass), under which a first-order fluid has
a flat steady surface.  Theta is the DEM's in both.  Bulge: ``h(0) - h(10 d)``; the solver's
from its cell columns by the even (mirror-plane) fit ``h(y) = A + B y^2`` at each end; the DEM's
from :func:`granflow.profiles.free_surface_bulge` (the highest grid point with phi > 0.3,
resolved to the 0.25 d grid), with the range given by the contours of phi -+ 2 phi_se.  Errors: the
solver's ``vx_rel_l2_flowing`` and ``transverse_rel_l2``
(:func:`granflow.solver.metrics.error_metrics`) against the DEM at the solver's cell centres
(under the free surface, their mapped positions).  ``--json`` writes the rows, the grid and the
catalog entries (with sha256) they were computed from, for the REPORT section
(``paper_figures/report_free_surface.py``).  Cost: about 30 s per angle and variant on 2 shared
cores, 8 minutes for the catalog's four angles and four variants.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from granflow import catalog
from granflow.io import replaced_atomically
from granflow.profiles import free_surface_bulge
from granflow.solver.api import (
    build_problem,
    free_surface_problem,
    initial_state,
    sample_inputs,
    solve_free_surface,
)
from granflow.solver.diagnostics import SolverDivergence
from granflow.solver.metrics import error_metrics
from granflow.solver.problem import Staggered
from granflow.solver.settings import SolverSettings
from granflow.solver.steady import solve_steady
from granflow.solver.surface import end_heights
from granflow.solver.variants import GRANULAR_VARIANTS
from granflow.workflow import calibration_entry, chute_angles, dem_entry, parameter_functions

DENSITIES = ("dem", "uniform")


def uniform_density(prob):
    """rho averaged over y at each height of the rectangle (the same total mass)."""
    mean = lambda a: np.broadcast_to(a.mean(axis=0, keepdims=True), a.shape).copy()
    return replace(prob, rho=Staggered(mean(prob.rho.c), mean(prob.rho.fy), mean(prob.rho.fz)))


def velocity_errors(inputs, u, prob, Y, Z) -> dict:
    dem = sample_inputs(inputs, ("v_x", "v_y", "v_z", "P"), Y, Z)
    dem["rho"] = prob.rho.c
    sol = dict(zip(("v_x", "v_y", "v_z", "P"), u))
    m = error_metrics(sol, dem, prob.grid.y, prob.grid.z, prob.grid.hy)
    return {"vx": m["vx_rel_l2_flowing"], "transverse": m["transverse_rel_l2"]}


def solve_angle(inputs, angle: float, variant: str, params,
                grid=(SolverSettings.ny, SolverSettings.nz)) -> list[dict]:
    """Rows of the table for one angle's DEM ``inputs`` and one variant (module docstring)."""
    settings = SolverSettings(variant=variant, ny=grid[0], nz=grid[1])
    prob = build_problem(inputs, angle, settings, params)
    flat, info = solve_steady(prob, initial_state(prob))
    g = prob.grid
    base = velocity_errors(inputs, flat, prob, *g.points("c"))
    bulge, low, high = free_surface_bulge(inputs)
    rows = []
    for density in DENSITIES:
        fp = free_surface_problem(prob)
        fp = uniform_density(fp) if density == "uniform" else fp
        row = {"angle": angle, "variant": variant, "density": density, "dem_bulge": bulge,
               "dem_low": low, "dem_high": high, "base": base, "base_time": info["wall_time"]}
        try:
            u, h, fs = solve_free_surface(fp, flat)
        except SolverDivergence as exc:
            rows.append(row | {"error": str(exc)})
            continue
        Y, zeta = g.points("c")
        Z = g.z_min + (zeta - g.z_min) * (h - g.z_min)[:, None] / (g.z_max - g.z_min)
        h0, h1 = end_heights(h)
        rows.append(row | {"h": h.tolist(), "bulge": h0 - h1, "time": fs["wall_time"],
                           "free": velocity_errors(inputs, u, fp, Y, Z),
                           "transverse_max": float(np.max(np.hypot(u[1], u[2])))})
    return rows


def table(rows: list[dict]) -> str:
    lines = ["| tan theta | variant | density | bulge solver (d) | bulge DEM (d) [phi -+ 2se] | "
             "e_vx free / DEM-traction | e_t free / DEM-traction | time free (s) |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        dem = f"{r['dem_bulge']:.2f} [{r['dem_low']:.2f}, {r['dem_high']:.2f}]"
        if "error" in r:
            lines.append(f"| {r['angle']:.2f} | {r['variant']} | {r['density']} | diverged | "
                         f"{dem} | - | - | - |")
            continue
        lines.append(f"| {r['angle']:.2f} | {r['variant']} | {r['density']} | {r['bulge']:.2f} | "
                     f"{dem} | {r['free']['vx']:.3f} / {r['base']['vx']:.3f} | "
                     f"{r['free']['transverse']:.3f} / {r['base']['transverse']:.3f} | "
                     f"{r['time']:.3g} |")
    return "\n".join(lines) + "\n"


def provenance(angles) -> dict:
    """The catalog entries (name, sha256) the rows of ``angles`` are computed from."""
    cal = calibration_entry()
    return {"calibration": {"entry": cal.name, "sha256": cal.sha256},
            "dem": {f"{a:.2f}": {"entry": (e := dem_entry(a)).name, "sha256": e.sha256}
                    for a in angles}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--angles", type=float, nargs="+", default=None)
    ap.add_argument("--variants", nargs="+", choices=tuple(GRANULAR_VARIANTS),
                    default=list(GRANULAR_VARIANTS))
    ap.add_argument("--ny", type=int, default=SolverSettings.ny)
    ap.add_argument("--nz", type=int, default=SolverSettings.nz)
    ap.add_argument("--out", type=Path, default=None, help="write the Markdown table here too")
    ap.add_argument("--json", type=Path, default=None,
                    help="write the rows, grid and inputs here (for the REPORT section)")
    args = ap.parse_args(argv)
    angles = args.angles or sorted(set(chute_angles()))
    params = parameter_functions("calibration")
    rows = []
    for angle in angles:
        inputs = catalog.chute_fields(angles=[angle]).isel(angle=0).load()
        for variant in args.variants:
            rows += solve_angle(inputs, angle, variant, params, (args.ny, args.nz))
            print(table(rows[-len(DENSITIES):]), flush=True)
    text = table(rows)
    print(text)
    if args.out is not None:
        with replaced_atomically(args.out) as tmp:
            tmp.write_text(text)
    if args.json is not None:
        record = {"grid": [args.ny, args.nz], "densities": list(DENSITIES),
                  "inputs": provenance(angles), "rows": rows}
        with replaced_atomically(args.json) as tmp:
            tmp.write_text(json.dumps(record, indent=1, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
