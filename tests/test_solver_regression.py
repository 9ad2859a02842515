"""Stored regression of the chute solver: the 10 x 20 steady solution of the solver's own
SYNTHETIC chute (``granflow.solver.problems.synthetic_chute`` at tan theta = 0.6, gdot_reg =
1e-2), recomputed and compared with ``tests/data/synthetic_chute_10x20.nc``.

Tolerance: each field within 1e-6 of its largest magnitude.  Newton stops at a scaled residual
below 1e-9 (``solve_steady``'s ``tol``), so two converged solutions of the same equations agree
to about that times the Jacobian's condition number; round-off from another BLAS or SuperLU
ordering stays far below 1e-6, while any change to the discrete equations, the law or the
boundary conditions moves the fields by more.

Regenerate, after checking why the solution changed, with
``GRANFLOW_UPDATE_REGRESSION=1 python -m pytest tests/test_solver_regression.py``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import xarray as xr

from granflow.io import write_netcdf
from granflow.solver import SolverSettings, solve_chute
from granflow.solver.problems.synthetic_chute import synthetic_chute

STORED = Path(__file__).resolve().parent / "data" / "synthetic_chute_10x20.nc"
FIELDS = ("v_x", "v_y", "v_z", "P", "sigma_xz", "sigma_yz", "gdot")
#: Largest difference allowed, as a fraction of the field's largest magnitude (module doc).
TOLERANCE = 1e-6


def test_synthetic_chute_solution_matches_the_stored_one(tmp_path):
    ds = solve_chute(synthetic_chute(0.6), 0.6, SolverSettings(ny=10, nz=20, gdot_reg=1e-2))
    assert ds.attrs["converged"] == 1
    if os.environ.get("GRANFLOW_UPDATE_REGRESSION"):
        stored = ds[list(FIELDS)].drop_attrs(deep=False)
        stored.attrs.update(title="granflow solver regression: synthetic chute, 10 x 20",
                            settings=ds.attrs["settings"])
        write_netcdf(stored, STORED)
    ref = xr.load_dataset(STORED)
    for name in FIELDS:
        np.testing.assert_array_equal(ds[name]["y"].values, ref["y"].values)
        np.testing.assert_array_equal(ds[name]["z"].values, ref["z"].values)
        scale = float(np.abs(ref[name]).max())
        err = float(np.abs(ds[name] - ref[name]).max())
        assert err <= TOLERANCE * scale, f"{name}: {err:.3g} > {TOLERANCE} x {scale:.3g}"
