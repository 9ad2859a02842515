"""The labelled layer of the chute solver: DEM Dataset in, solution Dataset out.

Only this module knows about xarray.  :func:`solve_chute` samples the DEM inputs (rho = rho_s phi,
Theta, top traction sigma . z_hat) onto the solver grid, runs the steady or projection solver and
returns a Dataset on ``(y, z)`` with the solution, stresses, I, gdot, the resolved parameters,
the residual history and, when the input holds DEM velocities and pressure, the DEM-vs-solver
error metrics.  :func:`solve_angles` stacks several angles along ``angle``.

Under a free surface (``SolverSettings.top = 'free_surface'``) the cells follow the surface
(:mod:`.surface`), so the Dataset is on ``(y, zeta)`` instead: ``zeta = (z - z_min) / (h(y) -
z_min)`` of the cell centres, the same at every column and angle; the surface ``h (y)``; the cells'
heights as the two-dimensional auxiliary coordinate ``z (y, zeta)`` (CF section 5.2); and the
reference rectangle's ``z_min``, ``z_max``, whose cross-section mass the surface keeps.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import xarray as xr
from scipy.interpolate import RegularGridInterpolator

from granflow.io import cf_global_attrs, json_attr
from granflow.rheology.parameters import PAPER, ParameterFunctions
from granflow.solver import surface
from granflow.solver.equations import force_balance, state_at
from granflow.solver.grid import Grid
from granflow.solver.metrics import error_metrics
from granflow.solver.model import make_law
from granflow.solver.problem import Problem, Staggered, gravity
from granflow.solver.projection import solve_projection
from granflow.solver.settings import TOPS, SolverSettings
from granflow.solver.steady import solve_steady

#: Parity of chute fields under the mirror y -> -y (odd fields change sign).
ODD_IN_Y = ("v_y", "sigma_xy", "sigma_yz")
REDUCED = "reduced units (d = rho_s = G = 1)"
#: How far the requested tan(theta) may lie from the inputs' own (the catalog keys chute angles
#: to four decimals).
ANGLE_TOLERANCE = 5e-5


def inputs_angle(inputs: xr.Dataset) -> float | None:
    """tan(theta) the chute inputs were computed at: their scalar ``angle`` coordinate (a
    catalog view), else the attribute ``angle_tan``, else ``tan_theta`` of the ``scene_params``
    attribute; None when they do not say."""
    if "angle" in inputs.coords and inputs["angle"].ndim == 0:
        return float(inputs["angle"])
    if "angle_tan" in inputs.attrs:
        return float(inputs.attrs["angle_tan"])
    params = inputs.attrs.get("scene_params")
    if isinstance(params, str) and "tan_theta" in json.loads(params):
        return float(json.loads(params)["tan_theta"])
    return None


def _check_request(inputs: xr.Dataset, angle_tan: float, s: SolverSettings) -> None:
    """Refuse an angle that does not flow down-slope or differs from the inputs' own, a
    regularisation that is not positive and finite, and an unknown top or a free surface for
    another solver than the steady one."""
    gdot_reg = s.gdot_reg
    if not (math.isfinite(angle_tan) and angle_tan > 0):
        raise ValueError(f"angle_tan must be a positive, finite tan(theta) (the chute flows "
                         f"down-slope along +x), got {angle_tan}")
    known = inputs_angle(inputs)
    if known is not None and abs(angle_tan - known) > ANGLE_TOLERANCE:
        raise ValueError(f"angle_tan = {angle_tan} but the inputs are for tan(theta) = {known}: "
                         "solve at the inputs' angle, or give inputs of that angle")
    if not (math.isfinite(gdot_reg) and gdot_reg > 0):
        raise ValueError(f"gdot_reg must be positive and finite, got {gdot_reg}")
    if s.top not in TOPS:
        raise ValueError(f"top must be one of {TOPS}, got {s.top!r}")
    if s.top == "free_surface" and s.solver != "steady":
        raise ValueError(f"top = 'free_surface' needs solver = 'steady', got {s.solver!r} (the "
                         "projection solver has no free-surface mode)")


def _check_domain(inputs: xr.Dataset, grid: Grid, symmetrise: bool) -> None:
    """Refuse a solver domain that reaches beyond the inputs' (y, z) grid, naming the bound.

    The solver samples y in [0, y_max] and, where the inputs cover negative y and are
    symmetrised, the mirror image [-y_max, 0] too."""
    y, z = inputs["y"].values, inputs["z"].values
    mirrored = symmetrise and y.min() < 0.0
    if y.max() < grid.y_max or y.min() > (-grid.y_max if mirrored else 0.0):
        span = f"[-{grid.y_max}, {grid.y_max}]" if mirrored else f"[0, {grid.y_max}]"
        raise ValueError(f"y_max = {grid.y_max}: the solver samples y in {span}, beyond the "
                         f"inputs' y in [{y.min()}, {y.max()}]")
    for name, value in (("z_min", grid.z_min), ("z_max", grid.z_max)):
        if not z.min() <= value <= z.max():
            raise ValueError(f"{name} = {value} lies outside the inputs' z in "
                             f"[{z.min()}, {z.max()}]")


def chute_bounds(ds: xr.Dataset, y_side: float = 10.0, phi_threshold: float = 0.2,
                 bottom_gap: float = 2.0, z_lowest: float | None = None) -> tuple[float, float]:
    """``(z_min, z_max)`` as in the paper (Section 3.2).

    ``z_min`` is ``bottom_gap`` (2 d) above the mean height of the lowest mobile particles
    (``z_lowest``, else ``z_lowest_mobile`` of ``ds``: its attribute, or the scalar variable
    of one angle of :func:`granflow.catalog.chute_fields`); ``z_max`` is the highest grid point
    with ``phi > phi_threshold`` along the line ``y = y_side``.
    """
    if z_lowest is None:
        if "z_lowest_mobile" in ds.attrs:
            z_lowest = float(ds.attrs["z_lowest_mobile"])
        elif "z_lowest_mobile" in ds.variables and ds["z_lowest_mobile"].ndim == 0:
            z_lowest = float(ds["z_lowest_mobile"])
        else:
            raise ValueError("z_min needs the mean height of the lowest mobile particles: pass "
                             "z_lowest or set the attribute z_lowest_mobile")
    column = ds["phi"].sel(y=y_side, method="nearest")
    full = ds["z"].values[column.values > phi_threshold]
    if full.size == 0:
        raise ValueError(f"no point with phi > {phi_threshold} along y = {y_side}")
    return float(z_lowest + bottom_gap), float(full.max())


def _sampler(ds: xr.Dataset, name: str, symmetrise: bool, finite: bool = True):
    """``fn(Y, Z)`` interpolating ``ds[name]`` linearly, averaged with its mirror image when the
    data cover negative y; with ``finite``, a value that is not finite is an error."""
    da = ds[name].transpose("y", "z")
    interp = RegularGridInterpolator((da["y"].values, da["z"].values), da.values)
    sign = -1.0 if name in ODD_IN_Y else 1.0
    mirror = symmetrise and float(da["y"].min()) < 0.0

    def fn(Y, Z):
        pts = np.stack([Y, Z], axis=-1)
        out = interp(pts)
        if mirror:
            out = 0.5 * (out + sign * interp(np.stack([-Y, Z], axis=-1)))
        if finite and not np.all(np.isfinite(out)):
            raise ValueError(f"input {name!r} is not finite on the solver domain")
        return out

    return fn


def sample_inputs(inputs: xr.Dataset, names, Y, Z, symmetrise: bool = True,
                  finite: bool = True) -> dict:
    """``inputs[name]`` for each of ``names`` interpolated linearly at the points ``(Y, Z)``, as
    the solver samples its inputs (averaged with the mirror image where the inputs cover negative
    y and ``symmetrise``; standard errors ``<name>_se`` count as even in y).  With ``finite``, a
    value that is not finite is an error naming the input; without, it is NaN."""
    return {k: _sampler(inputs, k, symmetrise, finite)(Y, Z) for k in names}


def build_problem(inputs: xr.Dataset, angle_tan: float, settings: SolverSettings | None = None,
                  params: ParameterFunctions = PAPER) -> Problem:
    """Sample a chute Dataset onto the solver grid of ``settings`` (see :func:`solve_chute`).

    Raises
    ------
    ValueError
        Naming the parameter: ``angle_tan`` not positive or not the inputs' angle, ``gdot_reg``
        not positive and finite, ``top`` unknown or a free surface for the projection solver,
        ``ny``/``nz`` not whole numbers of at least 3 cells, or a domain (``y_max``, ``z_min``,
        ``z_max``) beyond the inputs.

    The problem is the flat-top one under the DEM traction whatever ``settings.top`` says
    (:func:`free_surface_problem` makes the free-surface problem from it).
    """
    s = settings or SolverSettings()
    _check_request(inputs, angle_tan, s)
    z_min, z_max = s.z_min, s.z_max
    if z_min is None or z_max is None:
        zb = chute_bounds(inputs, y_side=s.y_max)
        z_min = zb[0] if z_min is None else z_min
        z_max = zb[1] if z_max is None else z_max
    grid = Grid(s.ny, s.nz, s.y_max, z_min, z_max)
    _check_domain(inputs, grid, s.symmetrise)
    phi = _sampler(inputs, "phi", s.symmetrise)
    theta = _sampler(inputs, "Theta", s.symmetrise)
    yt = grid.y
    zt = np.full_like(yt, grid.z_max)
    traction = np.array([_sampler(inputs, f"sigma_{c}z" if c != "z" else "sigma_zz",
                                  s.symmetrise)(yt, zt) for c in ("x", "y", "z")])
    floor = s.theta_floor
    return Problem(grid=grid, rho=Staggered.sample(grid, phi),  # rho = rho_s phi, rho_s = 1
                   theta=Staggered.sample(grid, lambda Y, Z: np.maximum(theta(Y, Z), floor)),
                   traction=traction, gravity=gravity(angle_tan),
                   law=make_law(s.variant, params, s.p_floor, **s.law_options),
                   gdot_reg=s.gdot_reg, stabilisation=s.stabilisation)


def initial_state(prob: Problem, kind="hydrostatic") -> np.ndarray:
    """Initial ``(v, P)``: ``'zero'``, ``'hydrostatic'`` (v = 0, P from the top normal traction
    plus the weight of the column above), or an array of shape (4, ny, nz)."""
    g = prob.grid
    if isinstance(kind, np.ndarray):
        return kind.astype(float).copy()
    u = np.zeros((4,) + g.shape)
    if kind == "hydrostatic":
        w = -prob.gravity[2] * prob.rho.c * g.hz
        above = np.cumsum(w[:, ::-1], axis=1)[:, ::-1] - 0.5 * w
        u[3] = -prob.traction[2][:, None] + above
    elif kind != "zero":
        raise ValueError(f"initial must be 'zero', 'hydrostatic' or an array, got {kind!r}")
    return u


def free_surface_problem(prob: Problem) -> Problem:
    """The problem ``prob`` under a traction-free free surface (:mod:`.surface`)."""
    return replace(prob, traction=np.zeros_like(prob.traction), free_surface=True)


def solve_free_surface(prob: Problem, start: np.ndarray, h: np.ndarray | None = None,
                       **options):
    """Steady free-surface solve of ``prob`` (a free-surface problem) from the flat-top solution
    ``start`` (4, ny, nz) and the flat surface ``z_max`` (or from a free-surface solution and
    its surface ``h``), at the target regularisation directly (``start`` is converged there);
    returns ``(u, h, info)``."""
    x, info = solve_steady(prob, surface.initial_state(prob, start, h),
                           **{**options, "reg_start": prob.gdot_reg})
    return (*surface.split(x), info)


def run(prob: Problem, solver: str = "steady", initial="hydrostatic", top: str = "traction",
        **options):
    """Run one solver on a :class:`Problem`; returns ``(u, info)``, with ``info["h"]`` the
    surface (ny,) when ``top`` is ``'free_surface'``.

    The free surface starts from the flat-top solution under the DEM traction (continuation in
    the regularisation as usual), then solves for ``(v, P, h)`` together; ``info`` is that of
    the free-surface solve, its ``wall_time`` both solves' and ``start_wall_time`` the first's.
    """
    u0 = initial_state(prob, initial)
    if top == "free_surface":
        flat, start = solve_steady(prob, u0, **options)
        u, h, info = solve_free_surface(free_surface_problem(prob), flat, **options)
        return u, {**info, "h": h, "start_wall_time": start["wall_time"],
                   "wall_time": start["wall_time"] + info["wall_time"]}
    if solver == "steady":
        return solve_steady(prob, u0, **options)
    if solver == "projection":
        return solve_projection(prob, u0, **options)
    raise ValueError(f"solver must be 'steady' or 'projection', got {solver!r}")


def solve_chute(inputs: xr.Dataset, angle_tan: float, settings: SolverSettings | None = None,
                params: ParameterFunctions = PAPER) -> xr.Dataset:
    """Solve the chute cross-section (Section 3.2, Eqs. 21-24) for DEM inputs.

    Parameters
    ----------
    inputs : xr.Dataset
        Coarse-grained chute fields on ``(y, z)`` (``docs/DATA_MODEL.md`` section 2): ``phi``,
        ``Theta``, ``sigma_xz``, ``sigma_yz``, ``sigma_zz``; with ``v_x, v_y, v_z, P`` present the
        DEM-vs-solver metrics are computed.  Any grid covering the solver domain; when it covers
        negative y the fields are averaged with their mirror image.
    angle_tan : float
        tan(theta) of the chute: positive, and the inputs' own where they state it
        (:func:`inputs_angle`).
    settings : SolverSettings, optional
        Solver, variant, grid, regularisation, top boundary and the rest (default:
        :class:`SolverSettings`'s defaults, the paper's 20 x 40 grid under the DEM traction);
        written whole into the ``settings`` attribute.
    params : ParameterFunctions
        mu1, mu2, mu3 master curves (default the paper's).

    Returns
    -------
    xr.Dataset
        On ``(y, z)``; under a free surface on ``(y, zeta)`` with ``h`` and ``z (y, zeta)``
        (module docstring).
    """
    s = settings or SolverSettings()
    prob = build_problem(inputs, angle_tan, s, params)
    u, info = run(prob, s.solver, s.initial, s.top, **s.solver_options)
    if s.top == "free_surface":
        prob = free_surface_problem(prob)
    return solution_dataset(u, prob, info, inputs, angle_tan, s)


def solution_dataset(u: np.ndarray, prob: Problem, info: dict, inputs: xr.Dataset,
                     angle_tan: float, s: SolverSettings) -> xr.Dataset:
    """:func:`to_dataset` with the ``settings`` attribute and, where ``inputs`` hold the DEM
    velocities and pressure, the ``dem_metrics`` (:func:`dem_metrics`)."""
    ds = to_dataset(u, prob, info, s.solver, angle_tan)
    ds.attrs["settings"] = json_attr(s.as_dict())
    if all(k in inputs for k in ("v_x", "v_y", "v_z", "P")):
        ds.attrs["dem_metrics"] = json_attr(dem_metrics(ds, inputs, prob, s.symmetrise,
                                                        s.flow_fraction))
    return ds


def dem_metrics(ds: xr.Dataset, inputs: xr.Dataset, prob: Problem, symmetrise: bool = True,
                flow_fraction: float = SolverSettings.flow_fraction) -> dict:
    """DEM-vs-solver metrics (:func:`.metrics.error_metrics`) with DEM interpolated on the cells
    (under a free surface, at their heights ``ds.z (y, zeta)``)."""
    Y, Z = prob.grid.points("c")
    if prob.free_surface:
        Z = ds["z"].transpose("y", "zeta").values
    dem = sample_inputs(inputs, ("v_x", "v_y", "v_z", "P"), Y, Z, symmetrise)
    dem["rho"] = prob.rho.c
    sol = {k: ds[k].values for k in ("v_x", "v_y", "v_z", "P")}
    interior = None
    if "mask_wall" in inputs:  # the coarse-graining's own wall cut, at the cell centres
        near_wall = inputs.assign(mask_wall=inputs["mask_wall"].astype(float))
        interior = _sampler(near_wall, "mask_wall", symmetrise)(Y, Z) < 0.5
    return error_metrics(sol, dem, prob.grid.y, Z if prob.free_surface else prob.grid.z,
                         prob.grid.hy, flow_fraction, interior)


def _var(values, long_name, comment=REDUCED, dims=("y", "z")):
    return xr.Variable(dims, values, {"long_name": long_name, "units": "1", "comment": comment})


def _vertical(prob: Problem, h: np.ndarray | None):
    """``(dims, coords, mapping)`` of the cell centres: ``z`` on the rectangle, or under the
    surface ``h`` the normalised ``zeta``, the auxiliary ``z (y, zeta)`` and ``h (y)``."""
    g = prob.grid
    y = {"y": ("y", g.y, {"long_name": "cross-slope position of cell centres", "units": "1",
                          "comment": f"{REDUCED}: d; mirror plane at y = 0"})}
    if h is None:
        return ("y", "z"), {**y, "z": ("z", g.z, {"long_name": "height of cell centres",
                                                  "units": "1", "comment": f"{REDUCED}: d"})}, None
    mapping = surface.Mapping.of(g, h, prob.side)
    zeta = (np.arange(g.nz) + 0.5) / g.nz  # (z - z_min) / (h - z_min): the cell index's
    z = g.z_min + (g.z - g.z_min)[None, :] * mapping.s_c[:, None]
    coords = {**y,
              "zeta": ("zeta", zeta, {"long_name": "(z - z_min) / (h(y) - z_min) of cell centres",
                                      "units": "1", "comment": "boundary-fitted coordinate: 0 at "
                                      "the base z_min, 1 on the free surface h(y)"}),
              "z": (("y", "zeta"), z, {"long_name": "height of cell centres", "units": "1",
                                       "comment": f"{REDUCED}: d; z = z_min + zeta (h(y) - z_min)"})}
    return ("y", "zeta"), coords, mapping


def _surface_vars(prob: Problem, h: np.ndarray) -> dict:
    """``h (y)`` and the reference rectangle ``z_min``, ``z_max`` of a free-surface solution."""
    g = prob.grid
    d = f"{REDUCED}: d"
    return {"h": _var(h, "height of the free surface h(y) above the cell column",
                      f"{d}; traction-free, steady (v . N = 0)", dims=("y",)),
            "z_min": _var(g.z_min, "height of the solver domain's base", d, dims=()),
            "z_max": _var(g.z_max, "top of the reference rectangle, whose cross-section mass "
                          "the surface keeps", d, dims=())}


def to_dataset(u: np.ndarray, prob: Problem, info: dict, solver: str, angle_tan: float) -> xr.Dataset:
    """Labelled solution on the cell centres (plus the history on ``iteration``); under a free
    surface (``info["h"]``) on ``(y, zeta)`` (module docstring)."""
    g = prob.grid
    dims, coords, mapping = _vertical(prob, info.get("h"))
    var = lambda values, long_name, comment: _var(values, long_name, comment, dims)
    s = state_at(u, prob, "c", surface=mapping)
    sigma = {k: v - (u[3] if k[0] == k[1] else 0.0) for k, v in s.stress.items()}
    mu1, mu2, mu3, I = (np.broadcast_to(a, g.shape) for a in prob.law.mu(s.gdot, u[3], prob.theta.c))
    names = {"v_x": "down-slope velocity", "v_y": "cross-slope velocity", "v_z": "vertical velocity"}
    data = {k: var(u[i], n, f"{REDUCED}: sqrt(G d)") for i, (k, n) in enumerate(names.items())}
    data["P"] = var(u[3], "pressure -tr(sigma)/3", f"{REDUCED}: rho_s G d")
    for k, v in sigma.items():
        data[f"sigma_{k}"] = var(np.broadcast_to(v, g.shape).copy(), f"stress component {k} (Eq. 5)",
                                 f"{REDUCED}: rho_s G d; negative in compression")
    data["gdot"] = var(s.gdot, "regularised shear rate sqrt(2 D':D' + gdot_reg^2)",
                       f"{REDUCED}: sqrt(G/d)")
    data["I"] = var(I, "inertial number gdot d / sqrt(P / rho_s)", "dimensionless")
    for k, m in zip(("mu1", "mu2", "mu3"), (mu1, mu2, mu3)):
        data[k] = var(np.array(m), f"second-order model coefficient {k}", "dimensionless")
    data["rho"] = var(prob.rho.c, "density rho_s phi (DEM input)", f"{REDUCED}: rho_s")
    data["Theta"] = var(prob.theta.c, "dimensionless temperature (DEM input)", "dimensionless")
    if mapping is not None:
        data.update(_surface_vars(prob, info["h"]))
    h = info["history"]
    keys = sorted({k for r in h.rows for k in r})
    for k in keys:
        data[f"history_{k}"] = _var(h.column(k), f"solver history: {k}", "per iteration or check",
                                    dims=("iteration",))
    resolved = {**prob.describe(), "solver": solver, "angle_tan": float(angle_tan),
                **{k: v for k, v in info.items() if k not in ("history", "h")}}
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(cf_global_attrs("granflow chute cross-section solution", f"granflow.solver ({solver})",
                                    "granflow.solver.api.solve_chute"))
    ds.attrs.update(variant=prob.law.variant, solver=solver, angle_tan=float(angle_tan),
                    top="free_surface" if mapping is not None else "traction",
                    gdot_reg=prob.gdot_reg, grid=json_attr(g.as_dict()),
                    iterations=int(info["iterations"]), wall_time_s=float(info["wall_time"]),
                    converged=int(info["converged"]), criterion=info["criterion"],
                    parameters=json_attr(resolved),
                    force_balance=json_attr(force_balance(u, prob, mapping)))
    return ds


def solve_angles(inputs: dict, settings: SolverSettings | None = None,
                 params: ParameterFunctions = PAPER) -> xr.Dataset:
    """:func:`solve_chute` for several angles, stacked along ``angle`` (tan theta).

    ``inputs`` maps tan(theta) to its chute Dataset.  Domains differ between angles, so ``z``
    becomes a cell index and ``height (angle, z)`` holds the cell heights (under a free surface
    the solutions are on ``(y, zeta)`` already and ``z`` becomes ``(angle, y, zeta)``).
    """
    out = []
    for angle_tan, ds_in in sorted(inputs.items()):
        ds = solve_chute(ds_in, angle_tan, settings, params)
        attrs = {k: ds.attrs[k] for k in ("parameters", "force_balance", "iterations", "wall_time_s",
                                          "converged", "dem_metrics") if k in ds.attrs}
        if "zeta" not in ds.dims:
            ds = ds.assign_coords(height=("z", ds["z"].values, ds["z"].attrs)).drop_vars("z")
        ds = ds.expand_dims(angle=[float(angle_tan)])
        for k, v in attrs.items():
            ds[f"run_{k}"] = ("angle", [v])
        out.append(ds)
    res = xr.concat(out, dim="angle", join="outer", combine_attrs="drop_conflicts")
    res["angle"].attrs.update(long_name="tan of the inclination angle", units="1")
    return res
