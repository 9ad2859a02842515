"""Predictive chute mode: Theta from the energy closure and phi from phi(I), no DEM bulk field.

The momentum balance (the steady solver of :mod:`granflow.solver`, Eqs. 21-24) is solved with
Theta and rho = rho_s phi on the cells; the shear work ``sigma : D`` and I of that solution
then give phi from the fitted law and T from the steady 2-d energy balance
``div(k grad T) + sigma : D - Gamma = 0`` (:func:`solve_energy_2d`, the closure of
:mod:`.energy`), and ``Theta = rho_s T / P``.  The two are coupled by an outer fixed-point
iteration, under-relaxed in ln Theta, rather than as extra Newton fields: the momentum solver
is kept as it is (its continuation in gdot_reg and its Jacobian), and the energy balance, a
scalar diffusion-reaction equation, is cheap to solve on its own.  Only the grid, gravity,
the top traction and Theta on the base (below) come from the DEM inputs.
:func:`solve_chute_predictive` labels the result as :func:`granflow.solver.solve_chute` does
(``granflow solve --theta closure``), and :func:`fixed_point_gap` re-checks that a solution's
Theta is the closure's on its flow.

Under a free surface (``SolverSettings.top = 'free_surface'``, issue #19; ``granflow solve
--theta closure --top free_surface``) each momentum solve finds the traction-free surface
h(y) too, and the energy balance is solved on the cells that follow it (the boundary-fitted
map of :mod:`granflow.solver.surface`): no DEM traction either, the fully predictive chute.
The surface keeps DEM's cross-section mass (``rho_s phi`` of the DEM fields over the reference
rectangle, the amount of material the experiment fixes), not that of the predicted phi, which
changes between outer iterations; the first momentum solve starts from the flat top free of
traction.

Theta boundary conditions: y = 0 and y = y_max are symmetry planes of the chute, T even
there (zero flux).  The top z_max, or the free surface h(y): zero flux (through the surface,
``q . N = 0``), the choice that injects nothing (the model has no kinetic-theory surface
condition).  The base z_min, 2 d above the frozen particles: zero flux, Theta held at given
values (``theta_bc``, e.g. DEM's on the base faces, a boundary datum as the top traction is),
or a wall law measured on the planar runs' walls (:class:`~granflow.closure.wall.WallLaw`:
Theta from I on the base faces, or a Robin condition), which takes no DEM chute field.  The
frozen base absorbs fluctuation energy, and zero flux there over-predicts Theta near it (at
tan = 0.60, Theta 41x DEM on the lowest cells at y = 0 against 2.7x with the base held at
DEM's values; rms ln Theta 1.48 against 1.11).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import xarray as xr
from scipy.interpolate import RegularGridInterpolator
from scipy.optimize import least_squares
from scipy.sparse import csr_matrix, diags, identity, kron

from granflow.closure.energy import EnergyClosure
from granflow.closure.packing import PackingLaw
from granflow.closure.wall import FORMS, WallLaw
from granflow.io import json_attr
from granflow.profiles import creep_decay_length
from granflow.rheology.parameters import PAPER
from granflow.solver import operators as op
from granflow.solver.api import (
    build_problem,
    free_surface_problem,
    run,
    sample_inputs,
    solution_dataset,
    solve_free_surface,
)
from granflow.solver.diagnostics import SolverDivergence
from granflow.solver.equations import state_at
from granflow.solver.grid import GhostRule, Grid, pad
from granflow.solver.problem import Problem, Staggered
from granflow.solver.settings import SolverSettings
from granflow.solver.surface import Mapping, target_mass

#: Zero-flux ghosts on all four sides (module doc).
NO_FLUX = GhostRule(y_lo="even", y_hi="even", z_lo="even", z_hi="even")
#: Under a free surface T extrapolated above the top row: zero flux through h(y) leaves a
#: gradient along the surface, which the cross terms of the top cells read (an even ghost
#: halves it there, and the error then falls at first order only).
SURFACE_GHOSTS = GhostRule(y_lo="even", y_hi="even", z_lo="even", z_hi="extrap")
#: Largest Theta passed to the momentum law: above the largest of the planar runs (0.03,
#: simple shear at I = 0.3) the fitted closure is an extrapolation, and unclipped it ran away
#: in the top corner at y = y_max (Theta 2.2 and growing after 10 outer iterations at
#: tan = 0.60, where DEM has 0.35), until the momentum solve failed.
THETA_MAX = 0.05
#: The Theta condition on the top of the domain, by top (:data:`granflow.solver.settings.TOPS`).
TOP_THETA_BC = {"traction": "zero flux",
                "free_surface": "zero flux through the free surface h(y) (the cells follow it)"}
#: Uniform start of the outer iteration.
THETA_START, PHI_START = 1e-3, 0.6
#: Outer iteration's tolerance: the largest change of ln Theta in an iteration.
OUTER_TOL = 1e-3


def shear_work(u: np.ndarray, prob: Problem, surface: Mapping | None = None) -> np.ndarray:
    """``sigma : D`` at the cell centres (``sigma = -P 1 + sigma'``, L_ij = dv_i/dx_j; under a
    free surface with the mapped gradient of ``surface``)."""
    s = state_at(u, prob, "c", surface=surface)
    idx = "xyz"
    total = np.zeros(prob.grid.shape)
    for i in range(3):
        for j in range(3):
            D = 0.5 * (np.asarray(s.L[i][j]) + np.asarray(s.L[j][i]))
            sig = s.stress["".join(sorted(idx[i] + idx[j], key=idx.index))]
            total = total + (sig - (u[3] if i == j else 0.0)) * D
    return total


def heat_flux_divergence(T, k, grid: Grid, fixed: dict | None = None,
                         surface: Mapping | None = None) -> np.ndarray:
    """``div(k grad T)`` on the cells from the cell fields ``T`` and ``k`` (finite volumes: face
    conductivity the mean of the two cells, face-normal gradient compact, the tangential one
    the mean of the neighbouring centred differences).

    Zero flux on every side except those in ``fixed`` (``"z_lo"``, ``"z_hi"`` to T on that
    boundary's face centres, shape (ny,), or to a function of the adjacent cells' T giving
    it: a Robin condition, :meth:`~granflow.closure.wall.WallLaw.face_temperature`), ghost
    ``2 T_b - T_1``.  Under a
    free surface (``surface``, the :class:`~granflow.solver.surface.Mapping` of the momentum
    solve) the cells follow the surface: the physical gradient ``(d/dy|_z, d/dz)`` on the
    faces and the conservative divergence ``(1/s) [d/dy (s q_y) + d/dzeta (q_z - o s' q_y)]``
    of :mod:`granflow.solver.surface`; the top row of faces is then the surface, and zero flux
    there means ``q . N = 0`` (no flux through h(y)), set as the top coordinate flux, with T
    extrapolated above the top row for the gradient along the surface
    (:data:`SURFACE_GHOSTS`).  With a flat surface at the reference top it is the rectangle's
    operator exactly.
    """
    fixed = fixed or {}
    unknown = set(fixed) - {"z_lo", "z_hi"}
    if unknown:
        raise ValueError(f"fixed T only on z_lo or z_hi, got {sorted(unknown)}")
    rule = NO_FLUX if surface is None or "z_hi" in fixed else SURFACE_GHOSTS
    Tp, kp = pad(T, rule), pad(k, NO_FLUX)
    for side, row, ghost in (("z_lo", T[:, 0], 0), ("z_hi", T[:, -1], -1)):
        if side in fixed:
            face = fixed[side](row) if callable(fixed[side]) else fixed[side]
            Tp[1:-1, ghost] = 2 * face - row
    Tp[[0, -1]] = Tp[[1, -2]]  # corners even in y again (the mapped cross terms read them)
    kfy, kfz = op.avg_fy(kp), op.avg_fz(kp)
    if surface is None:
        fy = kfy * op.ddy_fy(Tp, grid.hy)
        fz = kfz * op.ddz_fz(Tp, grid.hz)
        return op.div_faces(fy, fz, grid.hy, grid.hz)
    gy_fy, _ = surface.physical(op.ddy_fy(Tp, grid.hy), op.ddz_fy(Tp, grid.hz), "fy")
    gy_fz, gz_fz = surface.physical(op.ddy_fz(Tp, grid.hy), op.ddz_fz(Tp, grid.hz), "fz")
    fy, fz = surface.fluxes(kfy * gy_fy, kfz * gz_fz, kfz * gy_fz)
    if "z_hi" not in fixed:
        fz[:, -1] = 0.0
    return op.div_faces(fy, fz, grid.hy, grid.hz) / surface.s_c[:, None]


def jacobian_pattern(grid: Grid, surface: Mapping | None = None):
    """Which cells each cell's :func:`heat_flux_divergence` reads, (ny nz, ny nz) boolean sparse:
    the 5-point neighbours on the rectangle; under a surface the 9-point ones (the cross terms
    reach the diagonal neighbours) and, for the top row, the third row down of its own and the
    neighbouring columns (through the extrapolated ghost, :data:`SURFACE_GHOSTS`)."""
    ny, nz = grid.shape
    band = lambda n: diags([1.0, 1.0, 1.0], [-1, 0, 1], shape=(n, n))  # noqa: E731
    if surface is None:
        return (kron(band(ny), identity(nz)) + kron(identity(ny), band(nz))) != 0
    top = csr_matrix(([1.0], ([nz - 1], [nz - 3])), shape=(nz, nz))
    return (kron(band(ny), band(nz)) + kron(band(ny), top)) != 0


def solve_energy_2d(closure: EnergyClosure, grid: Grid, work, P, phi, T0,
                    fixed: dict | None = None, surface: Mapping | None = None) -> np.ndarray:
    """T on the cells from ``div(k grad T) + work - Gamma = 0``.

    The flux divergence and its boundary conditions (``fixed``; zero flux elsewhere) are
    :func:`heat_flux_divergence`'s, on the rectangle or, with ``surface``, on the cells under
    a free surface.  Solved for ln T by least squares (the sparsity of
    :func:`jacobian_pattern`) from ``T0``, each cell's residual scaled by the work plus the
    dissipation at ``T0``.  Raises if it does not converge.
    """
    work = np.maximum(work, 0.0)
    scale = work + closure.dissipation(T0, P, phi)

    def residual(x):
        T = np.exp(x.reshape(grid.shape))
        div = heat_flux_divergence(T, closure.conductivity(T, P), grid, fixed, surface)
        return ((div + work - closure.dissipation(T, P, phi)) / scale).ravel()

    sol = least_squares(residual, np.log(T0).ravel(), jac_sparsity=jacobian_pattern(grid, surface),
                        method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=1000)
    if not sol.success or np.max(np.abs(sol.fun)) > 1e-6:
        raise RuntimeError("the 2-d energy balance did not converge (max scaled residual "
                           f"{np.max(np.abs(sol.fun)):.2e}, {sol.message})")
    return np.exp(sol.x.reshape(grid.shape))


def on_faces(grid: Grid, cells: np.ndarray, log: bool = False) -> Staggered:
    """A cell field as a :class:`Staggered` input: linear (in the log with ``log``)
    interpolation between cells, linear extrapolation to the boundary faces."""
    vals = np.log(cells) if log else cells
    interp = RegularGridInterpolator((grid.y, grid.z), vals, bounds_error=False,
                                     fill_value=None)
    out = Staggered.sample(grid, lambda Y, Z: interp(np.stack([Y, Z], -1)))
    return Staggered(*(np.exp(a) for a in (out.c, out.fy, out.fz))) if log else out


def _momentum(prob: Problem, s, u, h=None):
    """The momentum solve warm-started from ``u`` (and under a free surface from its surface
    ``h``) at the target regularisation alone (the previous outer iterate is close), else
    afresh with the full continuation (a free surface from the flat-top start of
    :func:`granflow.solver.api.run`); ``(u, info)``, ``info["h"]`` the surface under a free
    surface."""
    if isinstance(u, np.ndarray) and s.solver == "steady":
        try:
            if s.top != "free_surface":
                return run(prob, s.solver, u, **(s.solver_options | {"reg_start": s.gdot_reg}))
            u, h, info = solve_free_surface(free_surface_problem(prob), u, h, **s.solver_options)
            return u, info | {"h": h}
        except SolverDivergence:
            pass
    return run(prob, s.solver, s.initial, s.top, **s.solver_options)


def _balance_theta(u, prob: Problem, closure: EnergyClosure, phi_law: PackingLaw,
                   theta_bc: dict | WallLaw | None, p_floor: float, theta_range,
                   surface=None):
    """Theta of the energy balance (clipped to ``theta_range``) on the flow ``u`` with phi
    from the law at the I of ``u`` and the Theta of ``prob``; ``(Theta, phi)`` on the cells."""
    theta = prob.theta.c
    P = np.maximum(u[3], p_floor)
    phi = phi_law(I=state_at(u, prob, "c", surface=surface).gdot / np.sqrt(P), Theta=theta)
    fixed = boundary_temperature(theta_bc, u, prob, p_floor, surface)
    T = solve_energy_2d(closure, prob.grid, shear_work(u, prob, surface), P, phi, theta * P,
                        fixed, surface)
    return np.clip(T / P, *theta_range), phi


def solve_predictive(inputs, angle_tan: float, closure: EnergyClosure, phi_law: PackingLaw,
                     settings=None, params=None, theta_bc: dict | WallLaw | None = None,
                     max_outer: int = 40, relax: float = 0.5, tol: float = OUTER_TOL,
                     theta_range: tuple[float, float] = (1e-8, THETA_MAX)):
    """The chute solved with Theta and phi predicted (module doc).

    Under ``settings.top = 'free_surface'`` the momentum solve of every outer iteration has
    the traction-free top on the unknown surface h(y) (:mod:`granflow.solver.surface`), and
    the energy balance is solved on the same cells, which follow that surface (zero flux
    through it; :func:`heat_flux_divergence`): then no DEM field enters but the domain, the
    cross-section mass (``Problem.mass``) and ``theta_bc``.

    Parameters
    ----------
    inputs : xarray.Dataset
        Chute fields of one angle; only the domain bounds and the top traction are read
        (under a free surface the domain bounds and the mass of ``rho_s phi`` over the
        reference rectangle, no traction).
    angle_tan : float
        tan(theta).
    closure : EnergyClosure
        With a conductivity (``b`` not None).
    phi_law : PackingLaw
        phi(I) (or phi(I, Theta)).
    settings : SolverSettings, optional
    params : ParameterFunctions, optional
        Default the paper's.
    theta_bc : dict or WallLaw, optional
        Theta held on the base (``"z_lo"``) and/or top (``"z_hi"``) face centres, shape (ny,)
        (e.g. DEM boundary values, as the top traction is), or a wall law for the base
        (:func:`boundary_temperature`); zero flux elsewhere (module doc).
    max_outer, relax, tol : int, float, float
        Outer iterations at most, under-relaxation of ln Theta, stop when the largest change
        of ln Theta in an iteration is below ``tol``.
    theta_range : (float, float)
        Theta passed to the momentum law is clipped to this range: the closure is not
        extrapolated beyond the Theta of the planar runs it was fitted on (:data:`THETA_MAX`).

    Returns
    -------
    u : ndarray, shape (4, ny, nz)
    prob : Problem
        The problem ``u`` solves (under a free surface the free-surface problem): its
        ``theta`` and ``rho`` the predicted fields of the last outer iterate, within ``tol``
        in ln Theta of the energy balance's Theta on ``u`` when converged.
    info : dict
        ``outer`` iterations, ``changes`` (largest |d ln Theta| per iteration), ``converged``,
        ``momentum`` (the last momentum solve's info, with the surface ``h`` under a free
        surface).
    """
    if closure.b is None:
        raise ValueError("the predictive chute needs an energy closure with a conductivity")
    s = settings or SolverSettings()
    base = build_problem(inputs, angle_tan, s, params or PAPER)
    g = base.grid
    if s.top == "free_surface":  # DEM's amount of material, no DEM traction (module doc)
        base = replace(base, traction=np.zeros_like(base.traction), mass=target_mass(base))
    theta = np.full(g.shape, THETA_START)
    phi = np.full(g.shape, PHI_START)
    u, h, changes = s.initial, None, []
    for _ in range(max_outer):
        prob = replace(base, rho=on_faces(g, phi), theta=on_faces(g, theta, log=True))
        u, momentum = _momentum(prob, s, u, h)
        h = momentum.get("h")
        surface = None if h is None else Mapping.of(g, h, prob.side)
        if surface is not None:
            prob = free_surface_problem(prob)
        new, phi = _balance_theta(u, prob, closure, phi_law, theta_bc, s.p_floor, theta_range,
                                  surface)
        changes.append(float(np.max(np.abs(np.log(new / theta)))))
        if changes[-1] < tol:
            break
        theta = np.exp((1 - relax) * np.log(theta) + relax * np.log(new))
    return u, prob, {"outer": len(changes), "changes": changes,
                     "converged": bool(changes and changes[-1] < tol), "momentum": momentum}


def fixed_point_gap(u: np.ndarray, prob: Problem, closure: EnergyClosure, phi_law: PackingLaw,
                    theta_bc: dict | WallLaw | None = None, p_floor: float = SolverSettings.p_floor,
                    theta_range: tuple[float, float] = (1e-8, THETA_MAX),
                    h: np.ndarray | None = None) -> float:
    """Largest |ln(Theta_balance / Theta)| over the cells: ``Theta_balance`` the energy
    balance's Theta (clipped to ``theta_range``) on the flow ``u`` with the Theta of
    ``prob``, the check that a predictive solution is the closure's fixed point (at most
    the outer ``tol`` when :func:`solve_predictive` converged); ``h`` the surface (ny,) the
    cells follow, for a solution under a free surface."""
    surface = None if h is None else Mapping.of(prob.grid, h, prob.side)
    new, _ = _balance_theta(u, prob, closure, phi_law, theta_bc, p_floor, theta_range, surface)
    return float(np.max(np.abs(np.log(new / prob.theta.c))))


def boundary_temperature(theta_bc: dict | WallLaw | None, u: np.ndarray, prob: Problem,
                         p_floor: float = SolverSettings.p_floor,
                         surface: Mapping | None = None) -> dict:
    """``fixed`` of :func:`solve_energy_2d` on the flow ``u`` from ``theta_bc``.

    A dict of Theta on boundary face centres gives T = Theta P there (P of the adjacent
    cells).  A :class:`~granflow.closure.wall.WallLaw` sets the base z_lo from the flow alone:
    ``"theta_I"`` T = P Theta_w(I) with I and P of the momentum solution on the base faces
    (under a free surface with the mapped gradient of ``surface``), ``"robin"`` the function
    of the lowest cells' T that gives its Robin condition.
    """
    if isinstance(theta_bc, WallLaw):
        sz = state_at(u, prob, "fz", surface=surface)
        P = np.maximum(sz.P[:, 0], p_floor)
        I = sz.gdot[:, 0] / np.sqrt(P)
        if theta_bc.form == "robin":
            return {"z_lo": lambda T1: theta_bc.face_temperature(T1, P, I, prob.grid.hz)}
        return {"z_lo": theta_bc.face_temperature(None, P, I, prob.grid.hz)}
    P = np.maximum(u[3], p_floor)
    return {k: v * P[:, 0 if k == "z_lo" else -1] for k, v in (theta_bc or {}).items()}


def base_theta(inputs, grid: Grid, symmetrise: bool = True) -> dict:
    """DEM Theta on the base face centres, as ``theta_bc`` of :func:`solve_predictive`: the one
    Theta boundary datum of the predictive chute (as the top traction is for momentum)."""
    z = np.full(grid.ny, grid.z_min)
    return {"z_lo": sample_inputs(inputs, ("Theta",), grid.y, z, symmetrise)["Theta"]}


def solve_chute_predictive(inputs, angle_tan: float, closure: EnergyClosure,
                           phi_law: PackingLaw, settings=None, params=None,
                           base: WallLaw | None = None, **options) -> xr.Dataset:
    """:func:`solve_predictive` with Theta held at DEM's on the base (:func:`base_theta`), or
    with the wall law ``base`` there (no DEM chute field), labelled as
    :func:`granflow.solver.solve_chute` labels a solution.

    ``Theta`` and ``rho`` of the Dataset are the predicted fields the momentum balance was
    last solved with; ``wall_time_s`` is the whole coupled solve's, ``converged`` 1 when both
    the outer iteration and its last momentum solve converged, ``iterations`` and the
    history those of that last momentum solve.  The attribute ``theta_closure`` (JSON) holds
    the closure's coefficients, the phi law, the Theta range, the boundary conditions (with
    ``wall_law``, :meth:`~granflow.closure.wall.WallLaw.as_dict`, where ``base`` is given) and
    the outer iteration's ``outer``, ``changes`` and ``converged``.  ``options`` go to
    :func:`solve_predictive` (``max_outer``, ``relax``, ``tol``, ``theta_range``).  Under
    ``settings.top = 'free_surface'`` (the fully predictive chute) the Dataset is on
    ``(y, zeta)`` with the surface ``h``, as :func:`granflow.solver.solve_chute` makes it.

    Raises
    ------
    SolverDivergence
        When the outer iteration has not converged in ``max_outer`` iterations (its
        ``changes`` in the info), so that no entry holds a Theta that is not the closure's.
    """
    s = settings or SolverSettings()
    bc = base if base is not None else base_theta(
        inputs, build_problem(inputs, angle_tan, s, params or PAPER).grid, s.symmetrise)
    start = time.perf_counter()
    u, prob, info = solve_predictive(inputs, angle_tan, closure, phi_law, s, params,
                                     theta_bc=bc, **options)
    momentum = info.pop("momentum")
    if not info["converged"]:
        raise SolverDivergence(
            f"the Theta closure's outer iteration did not converge in {info['outer']} "
            f"iterations (last largest |d ln Theta| {info['changes'][-1]:.2e}, tolerance "
            f"{options.get('tol', OUTER_TOL):g})", info | {"angle_tan": float(angle_tan)})
    run_info = momentum | {"wall_time": time.perf_counter() - start,
                           "converged": bool(momentum["converged"] and info["converged"])}
    ds = solution_dataset(u, prob, run_info, inputs, angle_tan, s)
    ds["Theta"].attrs["long_name"] = "dimensionless temperature (predicted: energy closure)"
    ds["rho"].attrs["long_name"] = "density rho_s phi (predicted: phi law)"
    theta_range = options.get("theta_range", (1e-8, THETA_MAX))
    ds.attrs["theta_closure"] = json_attr({
        "closure": {"a": [float(v) for v in closure.a], "b": [float(v) for v in closure.b]},
        "phi_law": {"name": phi_law.name, "c0": float(phi_law.c0),
                    "coefficients": [float(v) for v in phi_law.coefficients],
                    "exponents": [float(v) for v in phi_law.exponents]},
        "theta_range": [float(v) for v in theta_range],
        "boundary_conditions": {"z_lo": ("Theta held at DEM's on the base faces" if base is None
                                         else f"wall law {base.form}: {FORMS[base.form]}"),
                                "z_hi": TOP_THETA_BC[s.top], "y_lo": "zero flux (symmetry plane)",
                                "y_hi": "zero flux (symmetry plane)"},
        **({} if base is None else {"wall_law": base.as_dict()}), **info})
    return ds


#: DEM fields whose product sigma : L is the measured shear work on the chute cells.
WORK_TERMS = (("sigma_xy", "L_xy"), ("sigma_xz", "L_xz"), ("sigma_yy", "L_yy"),
              ("sigma_yz", "L_yz"), ("sigma_yz", "L_zy"), ("sigma_zz", "L_zz"))


def theta_on_dem_flow(inputs, grid: Grid, closure: EnergyClosure,
                      symmetrise: bool = True) -> np.ndarray:
    """Theta on the cells of ``grid`` from the 2-d energy balance (:func:`solve_energy_2d`)
    with DEM's shear work ``sigma : L``, P and phi, Theta held at DEM's on the base
    (:func:`base_theta`): the closure alone on a chute, without the momentum coupling."""
    Y, Z = grid.points("c")
    names = sorted({n for pair in WORK_TERMS for n in pair} | {"P", "phi"})
    f = sample_inputs(inputs, names, Y, Z, symmetrise)
    work = sum(f[a] * f[b] for a, b in WORK_TERMS)
    fixed = {k: v * f["P"][:, 0] for k, v in base_theta(inputs, grid, symmetrise).items()}
    T = solve_energy_2d(closure, grid, work, f["P"], f["phi"], 1e-3 * f["P"], fixed)
    return T / f["P"]


def centre_decay_length(v_x, phi, y, z, v_x_se=None) -> float:
    """Creeping-zone decay length of ``v_x`` (ny, nz) on the cells ``y`` (ny,), ``z`` (nz,)
    at the centre plane, the first column (:func:`granflow.profiles.creep_decay_length`)."""
    y, z = np.asarray(y, dtype=float), np.asarray(z, dtype=float)
    ds = xr.Dataset({"v_x": (("y", "z"), v_x), "phi": (("y", "z"), phi)},
                    coords={"y": y - y[0], "z": z})
    if v_x_se is not None:
        ds["v_x_se"] = (("y", "z"), v_x_se)
    return creep_decay_length(ds)["length"]
