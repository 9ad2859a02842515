"""The discrete steady equations: momentum balance (Eq. 21) and mass balance div(rho v) = 0.

State vector ``u`` of shape (4, ny, nz): ``v_x, v_y, v_z, P`` at the cell centres.  The momentum
residual is split as the projection method needs it (Eqs. 22-23):

``rho dv/dt = A(u) - grad P``,  ``A = div sigma' + rho G - rho (v . grad) v``,  ``sigma' = sigma + P 1``.

Fluxes of ``sigma'`` live on the faces (:mod:`.operators`); the top face carries the DEM traction
``t`` written as ``sigma'_top = t + P_top z_hat`` together with ``grad P`` using ``P_top`` on the
top face, so the total top flux is ``t`` for any ``P_top`` (the steady solver uses 0; the
projection uses the paper's value from DEM sigma_zz and the extrapolated velocity gradient).

Every function takes an optional ``surface`` (:class:`.surface.Mapping`): the same equations in the
boundary-fitted coordinates of a domain under a free surface h(y) (metric terms in the gradients,
the conservative divergence and the mass flux; :mod:`.surface` states them).  Without it the
rectangle's equations are evaluated exactly as written above.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granflow.solver import operators as op
from granflow.solver.grid import RULES, pad
from granflow.solver.kernel import deviatoric_stress, strain_parts
from granflow.solver.problem import Problem


@dataclass
class FaceState:
    """Velocity gradient, shear rate and ``sigma'`` on one family of faces."""

    L: list
    gdot: np.ndarray
    P: np.ndarray
    stress: dict


def padded(u: np.ndarray, prob: Problem):
    """Ghost-padded ``(vx, vy, vz)`` and P under the problem's boundary rules."""
    rules = RULES[prob.side]
    return [pad(u[i], rules[i]) for i in range(3)], pad(u[3], rules[3])


def _gradient(vp, hy, hz, where: str, surface=None) -> list:
    """``L[i][j] = dv_i/dx_j`` on ``where`` in {'fy', 'fz', 'c'}; x-derivatives vanish."""
    if where == "fy":
        dy, dz = op.ddy_fy, op.ddz_fy
    elif where == "fz":
        dy, dz = op.ddy_fz, op.ddz_fz
    else:
        dy, dz = op.ddy_c, op.ddz_c
    if surface is None:
        return [[0.0, dy(v, hy), dz(v, hz)] for v in vp]
    return [[0.0, *surface.physical(dy(v, hy), dz(v, hz), where)] for v in vp]


def state_at(u: np.ndarray, prob: Problem, where: str, vp=None, pp=None,
             surface=None) -> FaceState:
    """Kinematics and ``sigma'`` (Eq. 5 minus the isotropic part) at ``where``."""
    g = prob.grid
    if vp is None:
        vp, pp = padded(u, prob)
    L = _gradient(vp, g.hy, g.hz, where, surface)
    D, Dp, W, gdot = strain_parts(L, prob.gdot_reg)
    P = {"fy": op.avg_fy, "fz": op.avg_fz, "c": lambda a: a[1:-1, 1:-1]}[where](pp)
    theta = getattr(prob.theta, where)
    c1, c2, c3 = prob.law.coefficients(gdot, P, theta)
    return FaceState(L, gdot, P, deviatoric_stress(D, Dp, W, c1, c2, c3))


def top_pressure(sz: FaceState, prob: Problem) -> np.ndarray:
    """The paper's top pressure: ``P_top = sigma'_zz - t_z`` with ``sigma'_zz`` from the
    extrapolated velocity gradient on the top face."""
    return sz.stress["zz"][:, -1] - prob.traction[2]


def momentum_parts(u: np.ndarray, prob: Problem, p_top=0.0, surface=None):
    """``A(u)`` and ``grad P`` on the cells, each of shape (3, ny, nz).

    Parameters
    ----------
    p_top : float, array of shape (ny,), or None
        Pressure on the top face used to split the traction; ``None`` takes :func:`top_pressure`.

    Returns
    -------
    A, gradP : ndarray
    p_top : ndarray or float
    """
    g = prob.grid
    vp, pp = padded(u, prob)
    sy = state_at(u, prob, "fy", vp, pp, surface)
    sz = state_at(u, prob, "fz", vp, pp, surface)
    if p_top is None:
        p_top = top_pressure(sz, prob)
    rho = prob.rho.c
    A = np.empty((3,) + g.shape)
    for i, comp in enumerate("xyz"):
        fy = sy.stress["".join(sorted(comp + "y"))]
        fz = sz.stress["".join(sorted(comp + "z"))].copy()
        if surface is None:
            adv = u[1] * op.ddy_c(vp[i], g.hy) + u[2] * op.ddz_c(vp[i], g.hz)
        else:
            fy, fz = surface.fluxes(fy, fz, sz.stress["".join(sorted(comp + "y"))])
            dvy, dvz = surface.physical(op.ddy_c(vp[i], g.hy), op.ddz_c(vp[i], g.hz), "c")
            adv = u[1] * dvy + u[2] * dvz
        fz[:, -1] = prob.traction[i] + (p_top if comp == "z" else 0.0)
        A[i] = _divergence(fy, fz, g, surface) + rho * (prob.gravity[i] - adv)
    return A, pressure_gradient(pp, prob, p_top, surface), p_top


def _divergence(fy, fz, g, surface):
    """Divergence of face fluxes per unit physical area (mapped: divided by the Jacobian)."""
    div = op.div_faces(fy, fz, g.hy, g.hz)
    return div if surface is None else div / surface.s_c[:, None]


def pressure_gradient(pp: np.ndarray, prob: Problem, p_top, surface=None) -> np.ndarray:
    """``(c+g) -> (c)``, shape (3, ny, nz): ``grad P`` as the divergence of ``P 1`` with face means
    of P (centred differences), and ``p_top`` on the top face."""
    g = prob.grid
    out = np.zeros((3,) + g.shape)
    pfy = op.avg_fy(pp)
    pfz = op.avg_fz(pp)
    pfz[:, -1] = p_top
    if surface is None:
        out[1] = (pfy[1:] - pfy[:-1]) / g.hy
        out[2] = (pfz[:, 1:] - pfz[:, :-1]) / g.hz
        return out
    fy, fz = surface.fluxes(pfy, np.zeros_like(pfz), op.avg_fz(pp))
    fz[:, -1] = 0.0
    out[1] = _divergence(fy, fz, g, surface)
    out[2] = _divergence(np.zeros_like(pfy), pfz, g, surface)
    return out


def mass_flux(u: np.ndarray, prob: Problem, surface=None):
    """Mass flux ``rho v - delta (Rhie-Chow pressure jump)`` on y-faces and z-faces (mapped: the
    flux through the coordinate faces, the top one being ``rho v . N`` of the surface)."""
    g = prob.grid
    rules = RULES[prob.side]
    vyp = pad(u[1], rules[1])
    vzp = pad(u[2], rules[2])
    pp = pad(u[3], rules[3])
    fy = prob.rho.fy * op.avg_fy(vyp)
    fz = prob.rho.fz * op.avg_fz(vzp)
    if surface is not None:
        fy, fz = surface.fluxes(fy, fz, prob.rho.fz * op.avg_fz(vyp))
    fy = fy - prob.stabilisation * op.pressure_jump_fy(pp, g.hy)
    fz = fz - prob.stabilisation * op.pressure_jump_fz(pp, g.hz)
    return fy, fz


def continuity(u: np.ndarray, prob: Problem, surface=None) -> np.ndarray:
    """``div(rho v)`` with the stabilised flux, shape (ny, nz)."""
    fy, fz = mass_flux(u, prob, surface)
    return _divergence(fy, fz, prob.grid, surface)


def residual(u: np.ndarray, prob: Problem, surface=None) -> np.ndarray:
    """Steady residual, shape (4, ny, nz): momentum ``A - grad P`` and mass balance."""
    A, gradP, _ = momentum_parts(u, prob, 0.0, surface)
    r = np.empty_like(u)
    r[:3] = A - gradP
    r[3] = -continuity(u, prob, surface)
    if prob.source is not None:
        r += prob.source
    return r


def residual_scales(prob: Problem) -> np.ndarray:
    """Scales of the four residual rows: ``rho G`` for momentum, ``rho sqrt(G H) / H`` for mass."""
    rho = float(np.max(prob.rho.c))
    G = float(np.linalg.norm(prob.gravity))
    H = prob.grid.z_max - prob.grid.z_min
    return np.array([rho * G] * 3 + [rho * np.sqrt(G * H) / H])


def force_balance(u: np.ndarray, prob: Problem, surface=None) -> dict:
    """Down-slope (x) force balance of the domain per unit length in x.

    ``gravity + top + wall + mirror + base - inertia = 0`` at a steady solution, where ``wall`` and
    ``mirror`` are the shear tractions ``+-sigma_xy`` on y = y_max and y = 0 (the mirror's is zero
    by symmetry), ``base = -sigma_xz`` on z_min, ``top`` the imposed ``t_x`` and ``inertia`` the
    integral of ``rho (v . grad) v_x``.  Tractions are the discrete face fluxes of the residual,
    so the imbalance equals the summed x-momentum residual (under a free surface ``surface``,
    weighted by the cells' areas ``s hy hz``: the side fluxes are ``s sigma_xy``, the base's is
    unchanged and the surface's is zero).
    """
    g = prob.grid
    vp, pp = padded(u, prob)
    sy = state_at(u, prob, "fy", vp, pp, surface).stress["xy"]
    sz = state_at(u, prob, "fz", vp, pp, surface).stress["xz"]
    dvy, dvz = op.ddy_c(vp[0], g.hy), op.ddz_c(vp[0], g.hz)
    area, side = np.ones((g.ny, 1)), np.ones((g.ny + 1, 1))
    if surface is not None:
        dvy, dvz = surface.physical(dvy, dvz, "c")
        area, side = surface.s_c[:, None], surface.s_fy[:, None]
    sy = side * sy
    adv = u[1] * dvy + u[2] * dvz
    terms = {
        "gravity": float(np.sum(prob.rho.c * area) * prob.gravity[0] * g.hy * g.hz),
        "top": float(np.sum(prob.traction[0]) * g.hy),
        "wall": float(np.sum(sy[-1]) * g.hz),
        "mirror": float(-np.sum(sy[0]) * g.hz),
        "base": float(-np.sum(sz[:, 0]) * g.hy),
        "inertia": float(np.sum(prob.rho.c * area * adv) * g.hy * g.hz),
    }
    imbalance = (terms["gravity"] + terms["top"] + terms["wall"] + terms["mirror"] + terms["base"]
                 - terms["inertia"])
    terms["relative_imbalance"] = float(abs(imbalance) / abs(terms["gravity"]))
    return terms
