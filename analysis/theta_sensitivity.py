"""How accurate a predicted Theta must be for the chute's v_x: the DEM-Theta solve with ln Theta
offset (issue #18).

Usage::

    python analysis/theta_sensitivity.py [--angles 0.5 ...] [--offsets 0.05 0.1 0.2 0.4]
                                         [--json TABLE.json]

For each catalog chute angle, with the catalog's own calibration (as ``granflow solve`` uses it),
the flat-top solve under the DEM traction with DEM phi and Theta (the baseline of the
Theta-closure comparison), then the same solve with ``ln Theta`` shifted by ``+-eps`` for each
offset of ``--offsets``, in one region at a time: ``all`` cells, the ``flowing`` layer (DEM
``v_x`` above :data:`granflow.profiles.LAYER_FRACTION` of its largest value, REPORT.md's
flowing layer) or the
``creeping`` zone below it.
Each solve starts from the baseline's solution; one that diverges counts as an infinite error
(and is listed in the row's ``diverged``).  The tolerance of a region and sign is the smallest
``|eps|`` at which the v_x error (``vx_rel_l2_flowing``,
:func:`granflow.solver.metrics.error_metrics`) reaches ``--factor`` times the baseline's (the
issue's goal, 2x), linearly interpolated between the offsets; beyond the largest offset it is
reported as such.  The row also gives the offset of ``all`` with the smallest error: the
baseline's Theta need not be the one that fits DEM's v_x best.  A uniform offset is the
simplest model of a closure's bias (the coupled closure's ln Theta errors are mostly of one
sign, REPORT.md), and under mu1 = f1(I) Theta^(-p1) it multiplies mu1 by exp(-p1 eps) at every
point (mu2 likewise with p2).  ``--json`` writes the rows and the
catalog entries (with sha256) they were computed from, for REPORT.md
(``paper_figures/report_theta_closure.py``).  Cost: about 4 s per solve, 100 s per angle.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from free_surface_chute import provenance

from granflow import catalog
from granflow.io import replaced_atomically
from granflow.profiles import LAYER_FRACTION
from granflow.solver.api import build_problem, run, sample_inputs
from granflow.solver.diagnostics import SolverDivergence
from granflow.solver.metrics import error_metrics
from granflow.solver.problem import Staggered
from granflow.solver.settings import SolverSettings
from granflow.workflow import chute_angles, parameter_functions

REGIONS = ("all", "flowing", "creeping")
OFFSETS = (0.05, 0.1, 0.2, 0.4, 0.8)


def region_masks(inputs, prob, fraction: float = LAYER_FRACTION) -> dict:
    """Per region, a Staggered of 1.0 inside and 0.0 outside (the flowing zone from DEM v_x)."""
    v_x = [sample_inputs(inputs, ("v_x",), *prob.grid.points(w))["v_x"] for w in ("c", "fy", "fz")]
    flowing = Staggered(*((v > fraction * np.max(v_x[0])).astype(float) for v in v_x))
    ones = Staggered(*(np.ones_like(a) for a in (flowing.c, flowing.fy, flowing.fz)))
    creeping = Staggered(*(1.0 - a for a in (flowing.c, flowing.fy, flowing.fz)))
    return {"all": ones, "flowing": flowing, "creeping": creeping}


def offset_theta(prob, mask: Staggered, eps: float):
    """``prob`` with ``ln Theta`` shifted by ``eps`` where ``mask`` is 1."""
    theta = Staggered(*(t * np.exp(eps * m) for t, m in
                        zip((prob.theta.c, prob.theta.fy, prob.theta.fz),
                            (mask.c, mask.fy, mask.fz))))
    return replace(prob, theta=theta)


def tolerance(offsets, errors, limit: float) -> float | None:
    """Smallest ``|eps|`` at which ``errors`` (at increasing ``offsets``, from 0) reach
    ``limit``, interpolated linearly; None if they stay below it."""
    x, e = np.r_[0.0, offsets], np.asarray(errors, dtype=float)
    over = np.nonzero(e >= limit)[0]
    if over.size == 0:
        return None
    k = over[0]
    return float(x[k - 1] + (limit - e[k - 1]) * (x[k] - x[k - 1]) / (e[k] - e[k - 1]))


def solve_angle(inputs, angle: float, params, offsets, factor: float,
                settings: SolverSettings) -> dict:
    """The row of one angle: baseline error, error per region and signed offset, tolerances."""
    prob = build_problem(inputs, angle, settings, params)
    Y, Z = prob.grid.points("c")
    dem = sample_inputs(inputs, ("v_x", "v_y", "v_z", "P", "phi"), Y, Z)
    dem["rho"] = dem["phi"]
    g = prob.grid

    def vx_error(u) -> float:
        sol = dict(zip(("v_x", "v_y", "v_z", "P"), u))
        return float(error_metrics(sol, dem, g.y, g.z, g.hy)["vx_rel_l2_flowing"])

    t0 = time.perf_counter()
    u0, _ = run(prob, settings.solver, settings.initial, **settings.solver_options)
    base = vx_error(u0)
    row = {"angle": angle, "baseline": base, "errors": {}, "tolerance": {}, "diverged": []}
    masks = region_masks(inputs, prob)
    for region in REGIONS:
        for sign in (+1, -1):
            key = f"{region} {'+' if sign > 0 else '-'}"
            errors = [base]
            for eps in offsets:
                try:
                    u, _ = run(offset_theta(prob, masks[region], sign * eps), settings.solver,
                               u0, **settings.solver_options)
                    errors.append(vx_error(u))
                except SolverDivergence as exc:
                    errors.append(np.inf)
                    row["diverged"].append(f"{key}{eps:g}: {exc}")
            row["errors"][key] = errors[1:]
            row["tolerance"][key] = tolerance(offsets, errors, factor * base)
    signed = [(s * eps, e) for s in (+1, -1) for eps, e in
              zip(offsets, row["errors"]["all " + ("+" if s > 0 else "-")])] + [(0.0, base)]
    row["best"] = dict(zip(("offset", "error"), min(signed, key=lambda p: p[1])))
    row["wall_s"] = time.perf_counter() - t0
    return row


def table(rows: list[dict], offsets, factor: float) -> str:
    """Markdown: per angle and region, the tolerance on ln Theta for each sign."""
    fmt = lambda t: f"> {offsets[-1]:g}" if t is None else f"{t:.3f}"
    lines = [f"| tan theta | baseline v_x error | best offset (error) | region | tolerance +eps | "
             f"tolerance -eps | v_x error at eps = {', '.join(f'+-{o:g}' for o in offsets)} |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        for region in REGIONS:
            plus, minus = r["errors"][f"{region} +"], r["errors"][f"{region} -"]
            pairs = ", ".join(f"{p:.3f}/{m:.3f}" for p, m in zip(plus, minus))
            best = f"{r['best']['offset']:+g} ({r['best']['error']:.3f})"
            lines.append(f"| {r['angle']:.2f} | {r['baseline']:.3f} | {best} | {region} | "
                         f"{fmt(r['tolerance'][f'{region} +'])} | "
                         f"{fmt(r['tolerance'][f'{region} -'])} | {pairs} |")
    return "\n".join(lines) + f"\n\nTolerance: |eps| at which the v_x error is {factor:g}x the baseline's.\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--angles", type=float, nargs="+", default=None)
    ap.add_argument("--offsets", type=float, nargs="+", default=list(OFFSETS))
    ap.add_argument("--factor", type=float, default=2.0,
                    help="error over the baseline's that defines the tolerance (issue: 2)")
    ap.add_argument("--json", type=Path, default=None,
                    help="write the rows and inputs here (for the REPORT section)")
    args = ap.parse_args(argv)
    offsets = sorted(args.offsets)
    if not offsets or offsets[0] <= 0:
        ap.error(f"--offsets must be positive, got {args.offsets}")
    if args.factor <= 1:
        ap.error(f"--factor must exceed 1, got {args.factor}")
    angles = args.angles or chute_angles()
    params, settings = parameter_functions("calibration"), SolverSettings()
    rows = []
    for angle in angles:
        inputs = catalog.chute_fields(angles=[angle]).isel(angle=0).load()
        rows.append(solve_angle(inputs, angle, params, offsets, args.factor, settings))
        print(table(rows[-1:], offsets, args.factor), flush=True)
    if args.json is not None:
        record = {"offsets": offsets, "factor": args.factor, "grid": [settings.ny, settings.nz],
                  "p1": params.p1, "p2": params.p2, "layer_fraction": LAYER_FRACTION,
                  "inputs": provenance(angles), "rows": rows}
        with replaced_atomically(args.json) as tmp:
            tmp.write_text(json.dumps(record, indent=1, sort_keys=True))
    print(table(rows, offsets, args.factor))
    return 0


if __name__ == "__main__":
    sys.exit(main())
