"""SYNTHETIC datasets shared by the tests (none of them is DEM data).

Planted planar runs for the rheology and calibration tests: each is a steady planar shear profile
``v_x(z)`` whose stresses are built with Eq. 5 from planted parameter functions, so every
calibration step has a known answer.  I and Theta vary independently between runs (a run's Theta
sits on its own curve of I), which is what lets the exponent p be told apart from the shape of f.

A small catalog for the figure tests (:func:`build_catalog`):

- planar ``dem_fields``: the planted runs, given the catalog schema's remaining variables, labels
  and provenance;
- ``calibration``: :func:`granflow.calibrate.calibrate` on those runs;
- chute ``dem_fields`` at two of the four angles (0.47, 0.60): the real coarse-graining
  (:func:`granflow.coarse.coarse_grain_file`) of :func:`synthetic_chute` trajectories,
  as in ``tests/test_catalog.py``;
- ``dem_snapshot``: the last frame of synthetic trajectories of three planar geometries and of the
  two chute angles;
- ``solver`` (optional): analytic fields on the solver grid for a few (variant, angle) pairs.

Missing geometries, angles and variants are deliberate: the figures must draw what exists.

Particle trajectories for the coarse-graining tests (:func:`synthetic_trajectory`,
:func:`synthetic_chute`, :func:`hand_trajectory`): particles placed at random (overlaps do not
matter to coarse-graining), with a linear shear profile plus noise for velocities and random
per-particle stresses; layout and attributes follow ``docs/DATA_MODEL.md`` section 1.
"""

from __future__ import annotations

import json
from pathlib import Path

import dask.array as da
import numpy as np
import xarray as xr

from granflow import catalog
from granflow.calibrate import CalibrationSettings, calibrate, pool_planar
from granflow.coarse import coarse_grain_file
from granflow.io import cf_global_attrs, json_attr, write_netcdf
from granflow.rheology.model import second_order_stress
from granflow.rheology.parameters import ParameterFunctions, PowerSum

STRESS = ("xx", "yy", "zz", "xy", "xz", "yz")
PLANAR_BOX = {"xlo": 0.0, "xhi": 6.0, "ylo": 0.0, "yhi": 5.0, "zlo": 0.0, "zhi": 10.0,
              "periodic": [True, True, False]}
CHUTE_BOX = {"xlo": 0.0, "xhi": 4.0, "ylo": -20.0, "yhi": 20.0, "zlo": 0.0, "zhi": 30.0,
             "periodic": [True, True, False]}


def synthetic_trajectory(n_particles=300, n_frames=6, box=None, scene="simple_shear", seed=0,
                         stress=True, shear_rate=0.5, noise=0.1, z_range=None) -> xr.Dataset:
    """A synthetic trajectory Dataset (frame, particle) with the data model's variables.

    Kinds: particles with ``z < zlo + 1`` are the bottom wall (kind 1, zero velocity), with
    ``z > zhi - 1`` the top wall (kind 2), the rest mobile.  ``z_range`` restricts the heights.
    """
    rng = np.random.default_rng(seed)
    box = dict(PLANAR_BOX if box is None else box)
    lo = np.array([box["xlo"], box["ylo"], box["zlo"]])
    hi = np.array([box["xhi"], box["yhi"], box["zhi"]])
    zlo, zhi = z_range if z_range is not None else (lo[2] + 0.5, hi[2] - 0.5)
    radius = rng.uniform(0.4, 0.6, n_particles).astype(np.float32)
    shape = (n_frames, n_particles)
    x = rng.uniform(lo[0], hi[0], shape)
    y = rng.uniform(lo[1], hi[1], shape)
    z = np.broadcast_to(rng.uniform(zlo, zhi, n_particles), shape) + rng.normal(0, 0.05, shape)
    kind = np.where(z[0] < lo[2] + 1, 1, np.where(z[0] > hi[2] - 1, 2, 0)).astype(np.int8)
    v = {a: rng.normal(0, noise, shape) for a in "xyz"}
    v["x"] = v["x"] + shear_rate * (z - 0.5 * (lo[2] + hi[2]))
    for a in "xyz":
        v[a][:, kind == 1] = 0.0
    data = {
        "radius": ("particle", radius),
        "kind": ("particle", kind),
        "step": ("frame", 1000 * np.arange(n_frames, dtype=np.int64)),
        "sim_time": ("frame", 0.5 * np.arange(n_frames)),
        "x": (("frame", "particle"), x.astype(np.float32)),
        "y": (("frame", "particle"), y.astype(np.float32)),
        "z": (("frame", "particle"), z.astype(np.float32)),
    }
    data.update({f"v{a}": (("frame", "particle"), v[a].astype(np.float32)) for a in "xyz"})
    if stress:
        for c in STRESS:
            s = rng.normal(-1.0 if c[0] == c[1] else 0.0, 0.3, shape)
            data[f"stress_{c}"] = (("frame", "particle"), s.astype(np.float32))
    L = hi - lo
    attrs = {"scene": scene, "box": json.dumps(box), "Lx": float(L[0]), "Ly": float(L[1]),
             "material": json.dumps({"rho_s": 1.0}), "seed": seed, "history": "synthetic",
             "comment": "synthetic test trajectory, not DEM output"}
    coords = {"frame": np.arange(n_frames), "particle": np.arange(1, n_particles + 1)}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def synthetic_chute(n_particles=600, n_frames=4, seed=1, **kw) -> xr.Dataset:
    """A synthetic chute trajectory: box periodic in y with L_y = 40 d, frozen base below z = 3."""
    return synthetic_trajectory(n_particles, n_frames, box=CHUTE_BOX, scene="inclined_chute",
                                seed=seed, z_range=(0.5, 20.0), **kw)


def with_antisymmetric_stress(traj: xr.Dataset, seed: int, scale: float = 0.2) -> xr.Dataset:
    """``traj`` with SYNTHETIC per-particle antisymmetric stresses ``stress_antisym_xy, _xz,
    _yz`` (float32, normal with standard deviation ``scale``, drawn in that order from
    ``default_rng(seed)``), the columns that feed ``sigma_a``."""
    rng = np.random.default_rng(seed)
    for c in ("xy", "xz", "yz"):
        traj[f"stress_antisym_{c}"] = (("frame", "particle"),
                                       rng.normal(0, scale, traj.x.shape).astype(np.float32))
    return traj


def hand_trajectory(positions, radii, velocities, box=None, stress=None, scene="simple_shear"):
    """A one-frame trajectory of spheres placed by hand (all mobile)."""
    positions = np.asarray(positions, dtype=np.float64)[None]
    velocities = np.asarray(velocities, dtype=np.float64)[None]
    n = positions.shape[1]
    data = {
        "radius": ("particle", np.asarray(radii, dtype=np.float64)),
        "kind": ("particle", np.zeros(n, dtype=np.int8)),
        "sim_time": ("frame", [0.0]),
    }
    for k, a in enumerate("xyz"):
        data[a] = (("frame", "particle"), positions[..., k])
        data[f"v{a}"] = (("frame", "particle"), velocities[..., k])
    if stress is not None:
        stress = np.asarray(stress, dtype=np.float64)[None]
        for k, c in enumerate(STRESS):
            data[f"stress_{c}"] = (("frame", "particle"), stress[..., k])
    box = dict(PLANAR_BOX if box is None else box)
    attrs = {"scene": scene, "box": json.dumps(box), "material": json.dumps({"rho_s": 1.0})}
    return xr.Dataset(data, coords={"frame": [0], "particle": np.arange(1, n + 1)}, attrs=attrs)


def _boom(block):
    raise AssertionError("a variable that must not be read was computed")


def raising_like(var: xr.DataArray) -> xr.DataArray:
    """A dask-backed copy of ``var`` that raises when computed (a laziness guard)."""
    arr = da.zeros(var.shape, dtype=var.dtype, chunks=var.shape).map_blocks(_boom, dtype=var.dtype)
    return var.copy(data=arr)


#: Planted parameter functions: the paper's exponents, round coefficients, p1 != p2.
PLANTED = ParameterFunctions(
    f1=PowerSum((0.15, 0.12, 0.3, -0.05), (0.21, 0.4, 0.8, 1.6)),
    f2=PowerSum((0.1, 0.2, -0.04), (0.29, 1.2, 2.0)),
    f3=PowerSum((-0.05,), (1.0,)),
    p1=0.17, p2=0.15, name="synthetic_planted",
)

#: Geometry and (log10 I range, Theta prefactor) of the synthetic runs.
RUN_LAYOUT = (
    ("simple_shear", (-3.8, -0.5), 1.0),
    ("shear_gravity", (-4.0, -1.0), 3.0),
    ("vertical_chute", (-3.7, -1.5), 0.3),
    ("tilted_chute", (-3.9, -1.2), 6.0),
    ("concave", (-3.6, -0.8), 0.1),
)


def synthetic_run(geometry: str, log_I: tuple, theta_scale: float, params=PLANTED, n_z: int = 60,
                  noise: float = 0.0, rng=None, P0: float = 2.0) -> xr.Dataset:
    """A synthetic planar run (docs/DATA_MODEL.md section 2) built from ``params`` with Eq. 5.

    ``I`` is log-spaced over ``log_I`` along z; ``Theta = theta_scale I^0.8`` (the near-linear rise of
    Theta with I); relative Gaussian noise of size ``noise`` is added to the stresses.  Cut masks as
    :func:`granflow.coarse.time_average` writes them (``mask_*`` true = cut, ``valid`` true = keep):
    the lowest and highest three points are near a wall, no point fails the shear cut.
    """
    z = np.linspace(0.5, 0.5 * n_z, n_z)
    I = np.logspace(*log_I, n_z)
    P = P0 + 0.05 * z
    theta = theta_scale * I**0.8
    gdot = I * np.sqrt(P)
    L = np.zeros((n_z, 3, 3))
    L[:, 0, 2] = gdot
    mu1, mu2, mu3 = params.mu(I, theta)
    sigma = second_order_stress(L, P, mu1, mu2, mu3)
    if noise:
        sigma = sigma * (1.0 + noise * rng.standard_normal(sigma.shape))
        sigma = 0.5 * (sigma + np.swapaxes(sigma, -1, -2))
    P_meas = -np.trace(sigma, axis1=-2, axis2=-1) / 3.0
    comp = {c: sigma[:, "xyz".index(c[0]), "xyz".index(c[1])] for c in
            ("xx", "yy", "zz", "xy", "xz", "yz")}
    dtheta = 0.5 * theta  # Theta_xx - Theta_yy
    near_wall = np.ones(n_z, bool)
    near_wall[3:-3] = False
    data = {f"sigma_{c}": ("z", v) for c, v in comp.items()}
    data.update(
        P=("z", P_meas), I=("z", I), Theta=("z", theta), gdot=("z", gdot), L_xz=("z", gdot),
        L_xz_se=("z", 0.1 * gdot),
        d_bar=("z", np.ones(n_z)), Theta_xx=("z", theta + dtheta / 2),
        Theta_yy=("z", theta - dtheta / 2), Theta_zz=("z", theta + 0.1 * theta),
        mask_shear=("z", np.zeros(n_z, bool)), mask_wall=("z", near_wall), valid=("z", ~near_wall),
    )
    return xr.Dataset(data, coords={"z": z}, attrs={"scene": geometry})


def synthetic_runs(params=PLANTED, copies: int = 2, noise: float = 0.0, seed: int = 0,
                   n_z: int = 60) -> dict[str, xr.Dataset]:
    """Runs of every geometry of :data:`RUN_LAYOUT`, ``copies`` of each with shifted Theta."""
    rng = np.random.default_rng(seed)
    runs = {}
    for geometry, log_I, scale in RUN_LAYOUT:
        for c in range(copies):
            runs[f"synthetic_{geometry}_{c}"] = synthetic_run(
                geometry, log_I, scale * 1.7**c, params, n_z=n_z, noise=noise, rng=rng)
    return runs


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
    ds.attrs.update(cf_global_attrs(f"SYNTHETIC planar fields {name}", "tests/datasets",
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
    ds.attrs.update(cf_global_attrs("SYNTHETIC solver output", "tests/datasets", "synthetic"),
                    variant=variant, solver="steady", angle_tan=float(tan_theta), wall_time_s=2.5,
                    converged=1, dem_metrics=json_attr(metrics), parameter_source="calibration")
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
    # the label granflow.workflow gives a solution; the figures show the "calibration" ones
    sol.attrs["parameter_source"] = "calibration"
    catalog.add(write_netcdf(sol, tmp / "solver.nc"), kind="solver", name="synthetic_solver_run",
                root=root)
    catalog.add(write_netcdf(solver_chute_entry(angle), tmp / "dem.nc"),
                name="synthetic_solver_chute", root=root)
    return root


def solver_chute_entry(angle: float, v_x_scale: float = 1.0) -> xr.Dataset:
    """The solver package's SYNTHETIC chute fields (``granflow.solver.problems.synthetic_chute``)
    with the dem_fields schema's other variables and provenance: a chute entry for the catalog,
    its ``v_x`` times ``v_x_scale`` (another realisation of the same angle)."""
    from granflow.solver.problems.synthetic_chute import synthetic_chute as solver_synthetic_chute

    dem = solver_synthetic_chute(angle)
    dem["v_x"] = dem["v_x"] * v_x_scale
    shape = (dem.sizes["y"], dem.sizes["z"])
    extra = {"valid": np.ones(shape, bool), "phi_se": np.zeros(shape), "v_x_se": np.zeros(shape),
             "P_se": np.zeros(shape), "I": np.full(shape, np.nan)}
    dem = dem.assign({k: (("y", "z"), v) for k, v in extra.items() if k not in dem})
    dem.attrs.update(cf_global_attrs("SYNTHETIC chute fields (granflow.solver.problems)",
                                     "tests/datasets", "synthetic"), scene="inclined_chute",
                     scene_params=json.dumps({"tan_theta": angle}), **RUN_ATTRS)
    return _label(dem)


#: Planted ``z = (solver - DEM) / SE`` of :func:`uncertainty_arrays`: where the DEM resolves
#: the field (|DEM| = 2, SE = 0.2) and where it is noise-dominated (SE = 0.05 >= |DEM| / 2).
PLANTED_Z_RESOLVED = (0.5, -1.0, 1.5, -2.0, 2.5, -3.0, 0.0, 1.0)
PLANTED_Z_NOISY = (1.0, -4.0, 0.5, 3.0)


def uncertainty_arrays():
    """SYNTHETIC ``(sol, dem, se)`` on a 2 x 7 grid with the planted z values above (signs of
    DEM mixed, two noisy points at DEM = 0) and two unusable points: a NaN DEM value and a zero
    SE."""
    dem = np.array([2.0, -2.0] * 4 + [0.1, -0.1, 0.0, 0.0] + [np.nan, 1.0])
    se = np.array([0.2] * 8 + [0.05] * 4 + [0.1, 0.0])
    z = np.array(PLANTED_Z_RESOLVED + PLANTED_Z_NOISY + (0.0, 0.0))
    sol = dem + z * np.where(se > 0, se, 1.0)
    sol[-1] = 7.0
    order = np.random.default_rng(5).permutation(dem.size)  # no layout the metric could lean on
    return tuple(a[order].reshape(2, 7) for a in (sol, dem, se))


#: Planted two-term master curve and Theta exponent of :func:`free_fit_points`.
FREE_PLANTED = {"coefficients": (0.12, 0.35), "exponents": (0.3, 1.1), "p": 0.2}


def free_fit_points(noise: float = 0.01, n_runs: int = 8, n: int = 60, seed: int = 3):
    """SYNTHETIC points ``mu = Theta^(-p) sum_k c_k I^(e_k)`` of :data:`FREE_PLANTED` along
    ``point``, ``n`` per run over log-spaced I, each run's Theta on its own curve of I (so that
    p and the exponents of I can be told apart), with relative Gaussian noise ``noise``."""
    rng = np.random.default_rng(seed)
    parts = []
    for r in range(n_runs):
        I = np.logspace(-3.5 + 0.2 * r, -0.5, n)
        theta = (0.05 * 2.0**r) * I**0.8
        mu = theta ** -FREE_PLANTED["p"] * sum(
            c * I**e for c, e in zip(FREE_PLANTED["coefficients"], FREE_PLANTED["exponents"]))
        mu = mu * (1.0 + noise * rng.standard_normal(n))
        parts.append(xr.Dataset({"I": ("point", I), "Theta": ("point", theta),
                                 "mu": ("point", mu), "run": ("point", [f"run{r}"] * n)}))
    return xr.concat(parts, dim="point")


TALL_PLANAR_BOX = {**PLANAR_BOX, "zhi": 16.0}


def independent_frames(n_frames=512, seed=3) -> xr.Dataset:
    """A planar trajectory whose frames are drawn independently (positions, velocities and
    stresses), with a run's cost record (time step 1e-3, 400 atoms, 4e6 atom-steps per CPU
    second): the error of an n-frame mean is that of n independent samples."""
    traj = synthetic_trajectory(n_particles=400, n_frames=n_frames, box=TALL_PLANAR_BOX,
                                seed=seed)
    traj.attrs.update(material=json.dumps({"rho_s": 1.0, "dt": 1e-3}), atoms=400,
                      lammps_timing=json.dumps({"atom_steps_per_cpu_s": 4e6}))
    return traj
