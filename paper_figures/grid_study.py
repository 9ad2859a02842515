"""Grid convergence of the solver's vortex, for REPORT.md: ``<out>/grid_study.json``.

For every second-order solver entry with granflow's own calibration, the measure of
:func:`granflow.solver.metrics.vortex_measure` (the extremum of the streamfunction of the
transverse mass flux and its centre) and the largest transverse speed |(v_y, v_z)|, on the
entry's own grid (read from the entry) and on the grids 2 and 4 times finer in y and z (the case
solved again with the entry's settings, the grid alone changed).  The file records the entries
and catalog files it was computed from, so the report can tell a study of other inputs.

Command: ``python grid_study.py --out out [--catalog DIR]``.  Cost: the solves; a 40 x 80 solve
takes about 3 times the entry's own 20 x 40 solve, an 80 x 160 one about 50 times (many minutes
per angle).
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import data
import numpy as np
import paths

from granflow.io import replaced_atomically

NAME = "grid_study"
#: Refinements of the entries' grid (cells in y and in z multiplied by each).
REFINEMENTS = (1, 2, 4)


def vortex_row(ds) -> dict:
    """The vortex measure, the largest transverse speed and the solve's cost of one solution."""
    from granflow.solver.metrics import vortex_measure

    get = {k: ds[k].transpose("y", "z").values for k in ("rho", "v_y", "v_z")}
    row = vortex_measure(get["rho"], get["v_z"], ds["y"].values, ds["z"].values)
    return row | {"grid": f"{ds.sizes['y']}x{ds.sizes['z']}",
                  "transverse_speed_max": float(np.max(np.hypot(get["v_y"], get["v_z"]))),
                  "wall_time_s": float(ds.attrs.get("wall_time_s", np.nan)),
                  "converged": int(ds.attrs.get("converged", 0))}


def study(root: Path, refinements=REFINEMENTS, log=print) -> dict:
    """The grid study of every own-calibration second-order entry of the catalog at ``root``."""
    from granflow import catalog
    from granflow.solver.settings import SolverSettings
    from granflow.workflow import solve_case

    index = catalog.load_index(root)
    out = {"refinements": list(refinements), "angles": {}}
    for (variant, angle), sol in sorted(data.solver_entries(root, "calibration").items()):
        if variant != "second_order":
            continue
        inputs = {sol.attrs[f"{k}_entry"]: sol.attrs.get(f"{k}_sha256")
                  for k in ("dem", "calibration") if f"{k}_entry" in sol.attrs}
        stale = [n for n, sha in inputs.items() if n not in index or index[n].sha256 != sha]
        if "settings" not in sol.attrs:
            log(f"[{NAME}] tan theta {angle:.2f}: the solver entry records no settings: left out")
            continue
        if stale:
            log(f"[{NAME}] tan theta {angle:.2f}: the solver entry was computed from other "
                f"inputs than the catalog's {', '.join(map(str, stale))}: left out (run "
                "`granflow solve --missing` first)")
            continue
        settings = SolverSettings(**json.loads(sol.attrs["settings"]))
        rows = []
        for r in refinements:
            if r == 1:
                rows.append(vortex_row(sol))
                continue
            fine = dataclasses.replace(settings, ny=r * settings.ny, nz=r * settings.nz)
            rows.append(vortex_row(solve_case(angle, fine, "calibration", root)))
            log(f"[{NAME}] tan theta {angle:.2f}, {rows[-1]['grid']}: "
                f"{rows[-1]['wall_time_s']:.1f} s")
        out["angles"][f"{angle:.2f}"] = {"rows": rows, "inputs": inputs}
    return out


def write(args) -> None:
    """``<out>/grid_study.json`` (written atomically) from the catalog at ``args.catalog``."""
    result = study(args.catalog)
    args.out.mkdir(parents=True, exist_ok=True)
    with replaced_atomically(args.out / f"{NAME}.json") as tmp:
        tmp.write_text(json.dumps(result, indent=1, sort_keys=True))


def main(argv=None) -> int:
    return paths.run_script(__doc__, argv, NAME, write)


if __name__ == "__main__":
    sys.exit(main())
