"""A small SYNTHETIC catalog for the figure tests (no DEM data: every file is made here).

- planar ``dem_fields``: the rheology fixtures' planted runs (``rheology_fixtures.synthetic_runs``,
  stresses built with Eq. 5 from known parameter functions), given the catalog schema's remaining
  variables, labels and provenance;
- ``calibration``: :func:`granflow.calibrate.calibrate` on those runs;
- chute ``dem_fields`` at two of the four angles (0.47, 0.60): the real coarse-graining
  (:func:`granflow.coarse.coarse_grain_file`) of ``coarse_fixtures.synthetic_chute`` trajectories,
  as in ``tests/test_catalog.py``;
- ``dem_snapshot``: the last frame of synthetic trajectories of three planar geometries and of the
  two chute angles;
- ``solver`` (optional): analytic fields on the solver grid for a few (variant, angle) pairs.

Missing geometries, angles and variants are deliberate: the figures must draw what exists.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr
from coarse_fixtures import synthetic_chute, synthetic_trajectory
from rheology_fixtures import synthetic_runs

from granflow import catalog
from granflow.calibrate import CalibrationSettings, calibrate, pool_planar
from granflow.coarse import coarse_grain_file
from granflow.io import cf_global_attrs, json_attr, write_netcdf

CHUTE_ANGLES = (0.47, 0.60)
SNAPSHOT_GEOMETRIES = ("simple_shear", "shear_gravity", "concave")
SOLVER_CASES = (("second_order", 0.47), ("second_order", 0.60), ("mu2_zero", 0.60),
                ("first_order", 0.60))
RUN_ATTRS = {"scale": "tiny", "lammps_version": "synthetic", "wall_time_s": 1.0, "steps": 100,
                 "averaging_window": 2.0, "atom_steps_per_s": 1e6,
                 "steady_state": json.dumps({"reached": True, "time": 5.0})}


def _label(ds: xr.Dataset) -> xr.Dataset:
    for var in ds.variables.values():
        var.attrs.setdefault("long_name", "synthetic")
        var.attrs.setdefault("units", "1")
    return ds


def planar_run(name: str, ds: xr.Dataset, index: int) -> xr.Dataset:
    """A planted rheology run with the dem_fields schema's other variables (synthetic)."""
    geometry = ds.attrs["scene"]
    z = ds["z"].values
    v_x = np.concatenate([[0.0], np.cumsum(0.5 * (ds["gdot"].values[1:] + ds["gdot"].values[:-1])
                                           * np.diff(z))])
    extra = {"phi": 0.58 + 0.0 * z, "v_x": v_x, "v_y": 0.0 * z, "v_z": 0.0 * z,
             "phi_se": 1e-3 + 0.0 * z, "v_x_se": 1e-3 + 0.0 * z, "P_se": 1e-3 + 0.0 * z}
    ds = ds.assign({k: ("z", v) for k, v in extra.items()})
    ds.attrs.update(cf_global_attrs(f"SYNTHETIC planar fields {name}", "tests/figure_fixtures",
                                    "synthetic"), scene=geometry, **RUN_ATTRS,
                    scene_params=json.dumps({"V_wall": float(index + 1), "P_wall": 1.0}))
    return _label(ds)


def chute_fields_file(tmp: Path, tan_theta: float) -> Path:
    traj = synthetic_chute(seed=int(100 * tan_theta))
    traj.attrs.update(scene="inclined_chute", scene_params=json.dumps({"tan_theta": tan_theta}),
                      **RUN_ATTRS)
    src = tmp / f"chute_{tan_theta:.2f}.traj.nc"
    traj.to_netcdf(src)
    out = coarse_grain_file(src, tmp / f"chute_{tan_theta:.2f}.fields.nc")
    ds = xr.load_dataset(out)
    ds.attrs["z_lowest_mobile"] = 3.5
    ds.to_netcdf(out)
    return out


def snapshot_file(tmp: Path, scene: str, params: dict) -> Path:
    from granflow.dem.snapshot import snapshot

    traj = (synthetic_chute(seed=int(100 * params["tan_theta"])) if scene == "inclined_chute"
            else synthetic_trajectory(scene=scene))
    traj.attrs.update(scene=scene, scene_params=json.dumps(params))
    _label(traj)
    tag = "_".join(f"{v:g}" for v in params.values())
    src = tmp / f"snap_{scene}_{tag}.traj.nc"
    traj.to_netcdf(src)
    return snapshot(src, tmp / f"snap_{scene}_{tag}.nc")


def solver_dataset(variant: str, tan_theta: float) -> xr.Dataset:
    """Analytic fields on a 20 x 40 solver grid (a vortex and an exponential v_x; SYNTHETIC)."""
    y = (np.arange(20) + 0.5) * 0.5
    z = 4.0 + (np.arange(40) + 0.5) * 0.4
    Y, Z = np.meshgrid(y, z, indexing="ij")
    strength = {"second_order": 1.0, "mu2_zero": -0.5, "mu3_zero": 0.8, "first_order": 0.0}[variant]
    psi = strength * 0.03 * np.sin(np.pi * Y / 10.0) * np.sin(np.pi * (Z - 4.0) / 16.0)
    v_y = strength * 0.03 * np.sin(np.pi * Y / 10.0) * np.cos(np.pi * (Z - 4.0) / 16.0)
    v_z = -strength * 0.03 * np.cos(np.pi * Y / 10.0) * np.sin(np.pi * (Z - 4.0) / 16.0)
    v_x = 2.5 * tan_theta * np.exp((Z - 20.0) / 3.0) * np.cos(0.5 * np.pi * Y / 10.0)
    P = 0.55 * (20.0 - Z) + 0.01 * Y
    data = {"v_x": v_x, "v_y": v_y, "v_z": v_z + 0.0 * psi, "P": P,
            "sigma_xx": -P * 1.02, "sigma_yy": -P * 0.9, "sigma_zz": -P * 1.05,
            "sigma_xy": -0.02 * Y * P / 10.0, "sigma_xz": -tan_theta * P,
            "sigma_yz": 0.01 * np.sin(np.pi * Y / 10.0) * P,
            "I": 1e-3 * np.exp((Z - 4.0) / 3.0), "rho": 0.58 + 0.0 * Y}
    ds = xr.Dataset({k: (("y", "z"), v) for k, v in data.items()},
                    coords={"y": ("y", y), "z": ("z", z)})
    metrics = {"vx_rel_l2_flowing": 0.1, "transverse_rel_l2": 0.3 + abs(1 - strength),
               "pressure_max_rel_bottom": 0.04, "pressure_rms_rel_bottom": 0.02,
               "vortex_centre_distance": 1.5, "vortex_centre_solver": [5.0, 12.0],
               "vortex_centre_dem": [6.0, 13.0], "bottom_pressure_dem": 9.0}
    ds.attrs.update(cf_global_attrs("SYNTHETIC solver output", "tests/figure_fixtures", "synthetic"),
                    variant=variant, solver="steady", angle_tan=float(tan_theta), wall_time_s=2.5,
                    converged=1, dem_metrics=json_attr(metrics))
    return _label(ds)


def build_catalog(root: Path, tmp: Path, solver: bool = True, n_boot: int = 20) -> Path:
    """Write the synthetic catalog at ``root`` (scratch files under ``tmp``); returns ``root``."""
    root, tmp = Path(root), Path(tmp)
    root.mkdir(parents=True, exist_ok=True)
    tmp.mkdir(parents=True, exist_ok=True)
    runs = synthetic_runs(copies=2, n_z=40)
    for i, (name, ds) in enumerate(sorted(runs.items())):
        path = write_netcdf(planar_run(name, ds, i), tmp / f"{name}.nc")
        catalog.add(path, name=name, root=root)
    cal = calibrate(pool_planar(runs), CalibrationSettings(n_boot=n_boot))
    catalog.add(write_netcdf(_label(cal), tmp / "calibration.nc"), kind="calibration",
                name="synthetic_calibration", root=root)
    for a in CHUTE_ANGLES:
        catalog.add(chute_fields_file(tmp, a), name=f"synthetic_inclined_chute_t{a:.2f}", root=root)
        catalog.add(snapshot_file(tmp, "inclined_chute", {"tan_theta": a}), kind="dem_snapshot",
                    name=f"synthetic_inclined_chute_t{a:.2f}_snapshot", root=root)
    for g in SNAPSHOT_GEOMETRIES:
        params = {"V_wall": 1.0, "G": 1.0 if g == "shear_gravity" else 0.0}
        catalog.add(snapshot_file(tmp, g, params), kind="dem_snapshot",
                    name=f"synthetic_{g}_snapshot", root=root)
    if solver:
        for variant, a in SOLVER_CASES:
            path = write_netcdf(solver_dataset(variant, a), tmp / f"solver_{variant}_{a}.nc")
            catalog.add(path, kind="solver", name=f"synthetic_solver_{variant}_t{a:.2f}", root=root)
    return root


def solver_contract_catalog(root: Path, tmp: Path, angle: float = 0.60) -> Path:
    """A catalog whose solver entry is real :func:`granflow.solver.solve_chute` output, on the
    solver package's own SYNTHETIC chute fields (``granflow.solver.problems.synthetic_chute``),
    which also serve as the DEM entry: the contract between the solver's output and the figures."""
    from granflow.solver import SolverSettings, solve_chute
    from granflow.solver.problems.synthetic_chute import synthetic_chute as solver_synthetic_chute

    root, tmp = Path(root), Path(tmp)
    root.mkdir(parents=True, exist_ok=True)
    tmp.mkdir(parents=True, exist_ok=True)
    dem = solver_synthetic_chute(angle)
    sol = solve_chute(dem, angle, SolverSettings(ny=10, nz=20, gdot_reg=1e-2))
    catalog.add(write_netcdf(sol, tmp / "solver.nc"), kind="solver", name="synthetic_solver_run",
                root=root)
    shape = (dem.sizes["y"], dem.sizes["z"])
    extra = {"valid": np.ones(shape, bool), "phi_se": np.zeros(shape), "v_x_se": np.zeros(shape),
             "P_se": np.zeros(shape), "I": np.full(shape, np.nan)}
    dem = dem.assign({k: (("y", "z"), v) for k, v in extra.items() if k not in dem})
    dem.attrs.update(cf_global_attrs("SYNTHETIC chute fields (granflow.solver.problems)",
                                     "tests/figure_fixtures", "synthetic"), scene="inclined_chute",
                     scene_params=json.dumps({"tan_theta": angle}), **RUN_ATTRS)
    catalog.add(write_netcdf(_label(dem), tmp / "dem.nc"), name="synthetic_solver_chute", root=root)
    return root
