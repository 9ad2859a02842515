"""The chute solved with predicted Theta and phi (issue #18) beside the DEM-Theta baseline.

Command::

    .venv/bin/python analysis/theta_chute.py --out theta_chute.md [--angles 0.47 0.5 0.55 0.6]
                                             [--params calibration|paper]
                                             [--base dem theta_I robin]
                                             [--objective profile|balance]

Fits the energy closure (``--objective``: the profile or the equation-error fit of
:func:`granflow.closure.fit_energy`, by default the chute solver's) and phi(I) on the catalog's
planar runs only, then for each chute angle solves the cross-section twice on the same grid and
parameter functions (``--params``: the catalog's calibration, as ``granflow solve`` uses it, or
the paper's): with DEM phi and Theta (the baseline, :func:`granflow.solver.solve_chute`) and
with both predicted (:func:`granflow.closure.chute.solve_predictive`, zero flux on the sides and
the top), once per base condition of ``--base``: ``dem``, Theta held at its DEM value on the base faces;
``theta_I`` and ``robin``, the wall laws of :mod:`granflow.closure.wall` fitted on the planar
runs' walls (no DEM chute field).  It also solves the energy balance alone with the DEM shear
work, P and phi (the closure without the coupling).  Writes, atomically, a markdown table of
v_x and transverse relative L2 errors, vortex centres, pressure errors, the creeping zone's
decay length on the centre plane, the rms ln Theta errors against DEM over all cells and over
the lowest row, the lowest cell's Theta over DEM's at y = 0, and the rms phi error.

Cost: about 2 cpu-minutes per angle and base condition at the default 20 x 40 grid.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from granflow.catalog.views import chute_fields, planar_fields
from granflow.closure import fit_energy, fit_packing, fit_wall, planar_profile, wall_samples
from granflow.closure.chute import (
    base_theta,
    centre_decay_length,
    solve_predictive,
    theta_on_dem_flow,
)
from granflow.closure.energy import CHUTE_OBJECTIVE, OBJECTIVES
from granflow.io import check_writable, write_text
from granflow.solver.api import build_problem, run, sample_inputs
from granflow.solver.metrics import error_metrics
from granflow.solver.settings import SolverSettings
from granflow.workflow import parameter_functions


def _rms_log(a, b) -> float:
    return float(np.sqrt(np.mean(np.log(a / b) ** 2)))


def compare_angle(inputs, angle, closure, law, settings, params, walls) -> dict:
    """Metrics of the baseline and of the predictive solve with each base condition of
    ``walls`` (name to a WallLaw, or None for DEM's base Theta) at one angle."""
    base = build_problem(inputs, angle, settings, params)
    Y, Z = base.grid.points("c")
    dem = sample_inputs(inputs, ("v_x", "v_y", "v_z", "P", "phi", "Theta", "v_x_se"), Y, Z)
    dem["rho"] = dem["phi"]
    alone = theta_on_dem_flow(inputs, base.grid, closure)
    out = {"closure on DEM flow": _rms_log(alone, dem["Theta"]), "outer": {}}
    t0 = time.perf_counter()
    u_base, _ = run(base, settings.solver, settings.initial, **settings.solver_options)
    solves = [("DEM Theta", u_base, base.theta.c, base.rho.c, time.perf_counter() - t0)]
    for name, wall in walls.items():
        bc = base_theta(inputs, base.grid) if wall is None else wall
        t0 = time.perf_counter()
        u, prob, info = solve_predictive(inputs, angle, closure, law, settings, params,
                                         theta_bc=bc)
        solves.append((f"predicted, base {name}", u, prob.theta.c, prob.rho.c,
                       time.perf_counter() - t0))
        out["outer"][solves[-1][0]] = info
    for name, u, theta, phi, wall_s in solves:
        sol = dict(zip(("v_x", "v_y", "v_z", "P"), u))
        m = error_metrics(sol, dem, base.grid.y, base.grid.z, base.grid.hy)
        out[name] = m | {
            "decay_length": centre_decay_length(u[0], phi, base.grid.y, base.grid.z),
            "theta_rms_log": _rms_log(theta, dem["Theta"]),
            "theta_rms_log_lowest": _rms_log(theta[:, 0], dem["Theta"][:, 0]),
            "theta_lowest_centre": float(theta[0, 0] / dem["Theta"][0, 0]),
            "phi_rms": float(np.sqrt(np.mean((phi - dem["phi"]) ** 2))),
            "wall_s": wall_s}
    out["DEM"] = {"decay_length": centre_decay_length(dem["v_x"], dem["phi"], base.grid.y,
                                                      base.grid.z, dem["v_x_se"])}
    return out


def report(results: dict, closure, law, source: str, walls: dict) -> str:
    """The markdown table of ``results`` (angle to :func:`compare_angle`)."""
    lines = ["# Chute with predicted Theta and phi (issue #18)", "",
             f"Parameter functions: {source}.", ""]
    lines += [f"Base wall law {name} (planar walls): {w.as_dict()}." for name, w in walls.items()
              if w is not None]
    lines += ["",
             f"Energy closure fitted on planar runs: a = {tuple(round(float(v), 4) for v in closure.a)}, "
             f"b = {tuple(round(float(v), 4) for v in closure.b)}; phi(I) = {law.c0:.4f} - "
             f"{float(law.coefficients[0]):.4f} I^{float(law.exponents[0]):.4f}.", "",
             "| tan | run | vx rel L2 | transverse rel L2 | vortex (y, z) solver | vortex (y, z) DEM "
             "| vortex dist | P rms/P_bottom | decay length (DEM) | rms ln Theta | rms ln Theta, "
             "lowest row | Theta/DEM lowest cell y=0 | rms phi | s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for angle, res in results.items():
        for name in ("DEM Theta", *res["outer"]):
            m = res[name]
            lines.append(
                f"| {angle:.2f} | {name} | {m['vx_rel_l2_flowing']:.3f} | "
                f"{m['transverse_rel_l2']:.3f} | ({m['vortex_centre_solver'][0]:.1f}, "
                f"{m['vortex_centre_solver'][1]:.1f}) | ({m['vortex_centre_dem'][0]:.1f}, "
                f"{m['vortex_centre_dem'][1]:.1f}) | {m['vortex_centre_distance']:.2f} | "
                f"{m['pressure_rms_rel_bottom']:.4f} | {m['decay_length']:.2f} "
                f"({res['DEM']['decay_length']:.2f}) | {m['theta_rms_log']:.3f} | "
                f"{m['theta_rms_log_lowest']:.3f} | {m['theta_lowest_centre']:.3g} | "
                f"{m['phi_rms']:.4f} | {m['wall_s']:.0f} |")
        for name, o in res["outer"].items():
            lines.append(f"| {angle:.2f} | {name}: outer iterations | {o['outer']} | converged "
                         f"{o['converged']} | last change {o['changes'][-1]:.1e} "
                         "| | | | | | | | | |")
        lines.append(f"| {angle:.2f} | closure on DEM flow | | | | | | | | "
                     f"{res['closure on DEM flow']:.3f} | | | | |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--angles", type=float, nargs="+", default=[0.47, 0.5, 0.55, 0.6])
    parser.add_argument("--params", choices=("calibration", "paper"), default="calibration")
    parser.add_argument("--base", nargs="+", choices=("dem", "theta_I", "robin"),
                        default=["dem"], help="base conditions of the predictive solve")
    parser.add_argument("--objective", choices=OBJECTIVES, default=CHUTE_OBJECTIVE,
                        help="what the energy closure's fit minimises (fit_energy; default "
                             "the chute solver's)")
    args = parser.parse_args(argv)
    check_writable(args.out)
    runs = {n: ds.load() for n, ds in planar_fields().items()}
    profiles = [planar_profile(n, ds) for n, ds in runs.items()]
    closure, law = fit_energy(profiles, objective=args.objective), fit_packing(profiles, "I")
    samples = [s for n, ds in runs.items() for s in wall_samples(n, ds, closure)]
    walls = {b: None if b == "dem" else fit_wall(samples, b) for b in args.base}
    settings, params = SolverSettings(), parameter_functions(args.params)
    chutes = chute_fields(angles=args.angles).load()
    results = {}
    for a in args.angles:  # each angle's table as soon as it is done
        results[a] = compare_angle(chutes.sel(angle=a), a, closure, law, settings, params, walls)
        text = report(results, closure, law, args.params, walls)
        write_text(args.out, text)
    print(text)
    return text


if __name__ == "__main__":
    main()
