"""Which ingredient sets the free-surface bulge of the second-order chute: one change at a time.

Usage::

    python analysis/free_surface_ingredients.py [--angles 0.55 0.6] [--only ROW ...]
                                                [--json OUT.json]

For each catalog chute angle, the second-order free-surface solve of
``analysis/free_surface_chute.py`` (catalog calibration, DEM phi carried with the columns, DEM
Theta, 20 x 40 cells) is the reference row; every other row changes one ingredient and reports
the bulge ``h(0) - h(10 d)`` (:func:`granflow.solver.surface.end_heights`) beside the DEM's, and the
surface's drop over the outermost 2 d, ``h(8 d) - h(10 d)``, beside the DEM's (interpolated to
those points from the columns, and on the DEM's 0.25 d grid), and the DEM's mass bulge
and how much of its secondary flow crosses its surface (:func:`dem_shape`).  ``--json`` writes the rows and
the catalog entries (with sha256) they come from.  The rows:

- ``grid 40x80``: twice the cells in y and z;
- ``uniform phi``: rho averaged over y at each height (:func:`free_surface_chute.uniform_density`);
- ``paper f1 f2 f3``: the paper's parameter functions instead of the calibration's;
- ``f2 x 1.5``: mu2 scaled by 1.5 (its magnitude; N2 = -(mu2 + 2 mu3) P);
- ``f2, f3 x 0.5``, ``f2, f3 x 1.5``: mu2 and mu3 scaled together, so N2 at a given flow (the
  bulge's scaling with N2 in the chute, :data:`N2_FACTORS`), and the same under uniform phi
  (where N2 = 0, the first-order model, is exactly flat);
- ``f2, f3 not held``: the calibration's f2 and f3 extrapolated above the largest I they were
  fitted to, instead of held there (the surface layer reaches I of order 1);
- ``Theta x 2``, ``Theta x 0.5``: the DEM Theta input scaled (mu1 and mu2 scale as
  Theta^(-p1), Theta^(-p2));
- ``I_max 10``: the law's cap of the inertial number at the surface (:class:`GranularLaw`)
  raised from 3 to 10.

Cost: about 10-20 s a row on 2 shared cores (the 40 x 80 row 35-65 s), 6 minutes for two
angles.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
from free_surface_chute import provenance, uniform_density

from granflow import catalog
from granflow.io import replaced_atomically
from granflow.profiles import free_surface
from granflow.rheology.parameters import PAPER, PowerSum
from granflow.solver.api import (
    build_problem,
    chute_bounds,
    free_surface_problem,
    initial_state,
    solve_free_surface,
)
from granflow.solver.diagnostics import SolverDivergence
from granflow.solver.metrics import vortex_measure
from granflow.solver.problem import Staggered
from granflow.solver.settings import SolverSettings
from granflow.solver.steady import solve_steady
from granflow.solver.surface import end_heights
from granflow.workflow import parameter_functions

#: Where the drop over the outer part of the half-width is measured (d).
OUTER = 8.0
#: Factors on mu2 and mu3 together, so on N2 = -(mu2 + 2 mu3) P at a given flow.
N2_FACTORS = (0.5, 1.5)


def _scaled(f: PowerSum, factor: float) -> PowerSum:
    return replace(f, coefficients=tuple(factor * c for c in f.coefficients))


def _n2_scaled(params, factor: float):
    return replace(params, f2=_scaled(params.f2, factor), f3=_scaled(params.f3, factor))


def _theta(prob, factor: float):
    t = prob.theta
    return replace(prob, theta=Staggered(factor * t.c, factor * t.fy, factor * t.fz))


def changes(params) -> dict:
    """Name -> ``(grid, params, change(prob) -> prob)`` of every row (module docstring)."""
    base = (SolverSettings.ny, SolverSettings.nz)
    same = lambda p: p  # noqa: E731
    return {
        "reference": (base, params, same),
        "grid 40x80": ((2 * base[0], 2 * base[1]), params, same),
        "uniform phi": (base, params, uniform_density),
        "paper f1 f2 f3": (base, PAPER, same),
        "f2 x 1.5": (base, replace(params, f2=_scaled(params.f2, 1.5)), same),
        **{f"f2, f3 x {c:g}": (base, _n2_scaled(params, c), same) for c in N2_FACTORS},
        **{f"uniform phi, f2, f3 x {c:g}": (base, _n2_scaled(params, c), uniform_density)
           for c in N2_FACTORS},
        "f2, f3 not held": (base, replace(params, f2=replace(params.f2, I_max=np.inf),
                                          f3=replace(params.f3, I_max=np.inf)), same),
        "Theta x 2": (base, params, lambda p: _theta(p, 2.0)),
        "Theta x 0.5": (base, params, lambda p: _theta(p, 0.5)),
        "I_max 10": (base, params, lambda p: replace(p, law=replace(p.law, I_max=10.0))),
    }


def dem_shape(inputs) -> dict:
    """The DEM surface's bulge and its drop over ``y in [OUTER, 10]`` (phi = 0.3 contour), and
    its mass bulge: the difference of the columns' masses above z_min, ``int phi dz``, between
    y = 0 and 10 d over the mean phi of the solver's rectangle (the bulge of a surface that
    moves mass but does not dilate; the solver's own with uniform phi)."""
    h = free_surface(inputs)
    at = lambda y: float(h.sel(y=y, method="nearest"))  # noqa: E731
    z_min, z_max = chute_bounds(inputs)
    phi = inputs["phi"].where(inputs["z"] >= z_min).fillna(0.0)
    column = phi.sum("z") * float(inputs["z"].diff("z").mean())
    bulk = float(inputs["phi"].sel(y=slice(0.0, 10.0), z=slice(z_min, z_max)).mean())
    mass = float(column.sel(y=0.0, method="nearest") - column.sel(y=10.0, method="nearest"))
    return {"bulge": at(0.0) - at(10.0), "outer_drop": at(OUTER) - at(10.0),
            "mass_bulge": mass / bulk, **surface_flux(inputs.sel(y=slice(0.0, 10.0)), z_min)}


def surface_flux(half, z_min: float) -> dict:
    """How much of the DEM's secondary flow crosses its surface: the mass flux
    ``phi (v_z - h' v_y)`` through the phi = 0.3 contour ``h(y)`` (at its grid points, ``h'`` by
    centred differences), integrated over ``y in [0, 10]`` where it rises
    (``flux_up``) and where it sinks (``flux_down``), beside the extremum of the streamfunction of
    the transverse mass flux above z_min (:func:`granflow.solver.metrics.vortex_measure`).  A
    material surface, as the solver's, has both fluxes zero."""
    h = free_surface(half).values
    y, z = half["y"].values, half["z"].values
    cell = np.abs(z[None, :] - h[:, None]).argmin(axis=1)
    at = lambda k: half[k].transpose("y", "z").values[np.arange(y.size), cell]  # noqa: E731
    flux = at("phi") * (at("v_z") - np.gradient(h, y) * at("v_y"))
    weights = np.gradient(y) * np.where((y == y[0]) | (y == y[-1]), 0.5, 1.0)
    dense = half.sel(z=slice(z_min, None)).fillna(0.0)
    vortex = vortex_measure(*(dense[k].transpose("y", "z").values for k in ("phi", "v_z")),
                            dense["y"].values, dense["z"].values)
    return {"flux_up": float(np.sum(np.clip(flux, 0.0, None) * weights)),
            "flux_down": float(np.sum(np.clip(flux, None, 0.0) * weights)),
            "psi_extremum": vortex["psi_extremum"]}


def solve_row(inputs, angle: float, grid, params, change) -> dict:
    """Bulge, outer drop and cost of one second-order free-surface solve."""
    settings = SolverSettings(ny=grid[0], nz=grid[1])
    prob = change(build_problem(inputs, angle, settings, params))
    flat, start = solve_steady(prob, initial_state(prob))
    fp = free_surface_problem(prob)
    _, h, info = solve_free_surface(fp, flat)
    h0, h1 = end_heights(h)
    y = fp.grid.y
    outer = float(np.interp(OUTER, y, h)) - h1
    return {"bulge": h0 - h1, "outer_drop": outer,
            "wall_time_s": start["wall_time"] + info["wall_time"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--angles", type=float, nargs="+", default=[0.55, 0.6])
    ap.add_argument("--only", nargs="+", default=None, help="rows to run (default all)")
    ap.add_argument("--json", type=Path, default=None, help="write the rows here")
    args = ap.parse_args(argv)
    params = parameter_functions("calibration")
    out = {"inputs": provenance(args.angles), "angles": {}}
    for angle in args.angles:
        inputs = catalog.chute_fields(angles=[angle]).isel(angle=0).load()
        dem = dem_shape(inputs)
        rows = {}
        print(f"tan theta {angle:.2f}: DEM bulge {dem['bulge']:.2f} d, "
              f"h({OUTER:g}) - h(10) {dem['outer_drop']:.2f} d, mass bulge "
              f"{dem['mass_bulge']:.2f} d; through its surface {dem['flux_up']:+.4f} / "
              f"{dem['flux_down']:+.4f} of psi {dem['psi_extremum']:+.4f}", flush=True)
        for name, (grid, p, change) in changes(params).items():
            if args.only and name not in args.only:
                continue
            try:
                rows[name] = solve_row(inputs, angle, grid, p, change)
            except SolverDivergence as exc:
                rows[name] = {"error": str(exc)}
                print(f"  {name:<18} diverged: {exc}", flush=True)
                continue
            r = rows[name]
            print(f"  {name:<18} bulge {r['bulge']:.2f} d, h({OUTER:g}) - h(10) "
                  f"{r['outer_drop']:.2f} d, {r['wall_time_s']:.1f} s", flush=True)
        out["angles"][f"{angle:.2f}"] = {"dem": dem, "rows": rows}
    if args.json is not None:
        with replaced_atomically(args.json) as tmp:
            tmp.write_text(json.dumps(out, indent=1))  # rows in the order of changes()
    return 0


if __name__ == "__main__":
    sys.exit(main())
