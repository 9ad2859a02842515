"""Traction-free top on an unknown steady free surface ``z = h(y)``, solved in one Newton system.

Coordinates.  The domain ``0 <= y <= y_max``, ``z_min <= z <= h(y)`` is mapped onto the solver's
rectangle ``(y, zeta)``, ``zeta in [z_min, z_max]``, by

``z = z_min + (zeta - z_min) s(y)``,  ``s = (h - z_min) / (z_max - z_min)``,

so the cells keep their columns, the side planes stay vertical and the top row of z-faces is the
surface.  With ``o = zeta - z_min`` the physical derivatives are
``d/dz = (1/s) d/dzeta`` and ``d/dy|_z = d/dy|_zeta - o (s'/s) d/dzeta``, which enter the
velocity gradient on every face and the advection at the cells (:meth:`Mapping.physical`).  The
Jacobian of the map is ``s``, and a divergence keeps its conservative form

``div F = (1/s) [ d/dy (s F_y) + d/dzeta (F_z - o s' F_y) ]``

for the momentum fluxes ``F = sigma'_i.``, the pressure ``P 1`` and the mass flux ``rho v``
(:meth:`Mapping.fluxes`; the discrete form, ``s`` averaged to the y-faces and ``s'`` centred at
the columns, keeps a uniform field divergence-free on any ``h``).  ``rho`` and ``Theta`` are
fields of ``(y, zeta)``: they move with their column.

Surface conditions.  On the top row ``o s' = h'``, so the coordinate flux there is the flux
through the surface with the normal ``N = (0, -h', 1)`` (``|N|`` times the unit normal):

- traction-free, all three components: the top fluxes of momentum and pressure are zero,
  ``sigma . N = 0`` (the velocity ghost only extrapolates, as on the flat top);
- kinematic, steady surface: ``v . N = v_z - h' v_y = 0``, i.e. zero mass flux through the top
  face, one equation per column for the unknown ``h_j``.  Like the pressure on this collocated
  grid, ``h`` has short-wave modes that the centred operators barely see (an odd-even surface
  gives an odd-even hydrostatic pressure, invisible to the centred ``grad P``); the equation
  solved is ``v . N + kappa (delta_c - delta_w) h = 0``, with ``delta_c`` and ``delta_w`` the
  compact and the wide (2 hy) second differences and ``kappa = sqrt(G cos theta H) hy``.  The
  added term is ``-(kappa hy^2 / 4) d^4h/dy^4 = O(hy^3)`` on a smooth surface and a damping of
  rate ``4 kappa / hy^2`` on the odd-even one (the surface's Rhie-Chow term);
- mass: the columns' equations sum to the net mass flux through the other boundaries (zero up to
  the discretisation of the bottom wall), so one kinematic equation is redundant; the last
  column's is replaced by the mass of the cross-section, ``y_max`` times the ``rho``-weighted
  depth, ``sum_jk rho_jk s_j hy hz``, fixed at that of the reference rectangle
  ``[0, y_max] x [z_min, z_max]`` (for uniform ``rho`` the cross-section area), or at the given
  ``Problem.mass`` (:func:`target_mass`).  It is linear in ``h`` and holds to round-off at every
  Newton iterate.

Side planes.  ``h`` lives at the cell columns; its ghost at y = 0 is even (mirror plane, so
``h' = 0``), at y = y_max even on the chute's antisymmetry plane (the outer zone's surface is the
mirror image) and extrapolated quadratically at a real wall, where no contact angle is imposed:
the corner's slope comes out of the normal-stress balance of the last columns.

Why one Newton system.  The steady solver (:mod:`.steady`) already assembles the exact sparse
Jacobian by coloured differences and globalises with a line search and continuation; adding the
``ny`` unknowns ``h_j`` as a fifth field (stored in the top row of a ``(ny, nz)`` array whose
other entries are identity rows) reuses all of it and converges quadratically, whereas an outer
iteration on ``h`` would need a rigid-lid inner problem the flat-top solvers do not have and many
under-relaxed inner solves.  The Jacobian's ``h`` columns reach through whole columns of cells;
they are built here with five more residual evaluations (``h_j`` acts on columns within one cell
of ``j``).  The projection solver does not take this mode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from granflow.solver.equations import mass_flux, residual_scales
from granflow.solver.equations import residual as flow_residual
from granflow.solver.grid import _ghost
from granflow.solver.jacobian import ColouredJacobian
from granflow.solver.problem import Problem

#: Strength of the short-wave damping of the surface in the kinematic condition.
SURFACE_DAMPING = 1.0
#: Ghost kind of ``h`` beyond y = 0 and beyond y = y_max, by kind of side boundary.
H_GHOSTS = {"mirror": ("even", "even"), "wall": ("even", "extrap")}


@dataclass(frozen=True)
class Mapping:
    """Metric of the map ``z = z_min + (zeta - z_min) s(y)`` on the solver grid.

    ``s_c, ds_c``: ``s`` and ``s'`` at the cell columns (ny,); ``s_fy, ds_fy``: at the y-faces
    (ny+1,); ``o_c, o_fz``: ``zeta - z_min`` at the cell centres (nz,) and z-faces (nz+1,).
    """

    s_c: np.ndarray
    ds_c: np.ndarray
    s_fy: np.ndarray
    ds_fy: np.ndarray
    o_c: np.ndarray
    o_fz: np.ndarray

    @classmethod
    def of(cls, grid, h: np.ndarray, side: str) -> Mapping | None:
        """The mapping under the surface ``h`` (ny,); None where a column would fold
        (``h <= z_min`` at a column or a face, see :func:`folded`)."""
        if folded(grid, h, side).any():
            return None
        s = (padded_surface(h, side) - grid.z_min) / (grid.z_max - grid.z_min)
        s_fy = 0.5 * (s[1:] + s[:-1])
        return cls(s[1:-1], (s[2:] - s[:-2]) / (2.0 * grid.hy), s_fy, (s[1:] - s[:-1]) / grid.hy,
                   grid.z - grid.z_min, grid.z_faces - grid.z_min)

    def _at(self, where: str):
        if where == "fy":
            return self.s_fy[:, None], self.ds_fy[:, None], self.o_c[None, :]
        if where == "fz":
            return self.s_c[:, None], self.ds_c[:, None], self.o_fz[None, :]
        return self.s_c[:, None], self.ds_c[:, None], self.o_c[None, :]

    def physical(self, d_y, d_zeta, where: str):
        """``(d/dy|_z, d/dz)`` from the derivatives ``(d/dy|_zeta, d/dzeta)`` at ``where``."""
        s, ds, o = self._at(where)
        return d_y - o * (ds / s) * d_zeta, d_zeta / s

    def fluxes(self, f_y, f_z, f_y_on_fz):
        """Coordinate fluxes ``(s F_y, F_z - o s' F_y)`` from ``F_y`` on the y-faces, ``F_z`` on
        the z-faces and ``F_y`` on the z-faces."""
        return self.s_fy[:, None] * f_y, f_z - self.o_fz[None, :] * self.ds_c[:, None] * f_y_on_fz


def check(prob: Problem) -> None:
    """Refuse a free-surface problem that imposes a top traction (its top is traction-free)."""
    if not prob.free_surface:
        raise ValueError("not a free-surface problem (Problem.free_surface is False)")
    if np.any(prob.traction != 0.0):
        raise ValueError("traction: a free-surface problem has a traction-free top; the imposed "
                         "top traction must be zero")


def folded(grid, h: np.ndarray, side: str) -> np.ndarray:
    """Columns (ny,) whose depth, or that of a face beside them, is not positive."""
    depth = padded_surface(h, side) - grid.z_min
    face = 0.5 * (depth[1:] + depth[:-1])
    bad = ~(np.isfinite(depth) & (depth > 0.0))
    bad_face = ~(face > 0.0)
    return bad[1:-1] | bad_face[1:] | bad_face[:-1]


def initial_state(prob: Problem, u: np.ndarray, h: np.ndarray | None = None) -> np.ndarray:
    """State ``(5, ny, nz)`` of the free-surface solve: ``(v_x, v_y, v_z, P)`` and the surface
    ``h`` in the top row of the fifth field (default the flat top ``z_max``)."""
    g = prob.grid
    check(prob)
    x = np.zeros((5,) + g.shape)
    x[:4] = u
    x[4, :, -1] = g.z_max if h is None else h
    if Mapping.of(g, x[4, :, -1], prob.side) is None:
        raise ValueError(f"h: the initial surface must lie above z_min = {g.z_min} in every "
                         f"column, got min {np.min(x[4, :, -1]):.6g}")
    return x


def split(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(u, h)`` of a free-surface state: ``u`` (4, ny, nz) and ``h`` (ny,)."""
    return x[:4], x[4, :, -1]


def end_heights(h: np.ndarray) -> tuple[float, float]:
    """``h`` at y = 0 and y = y_max from the two nearest cell columns, ``h`` even about each end
    (the fit ``h = A + B y^2``); their difference is the bulge ``h(0) - h(y_max)``."""
    return (9.0 * h[0] - h[1]) / 8.0, (9.0 * h[-1] - h[-2]) / 8.0


def mass(prob: Problem, h: np.ndarray) -> float:
    """Cross-section mass per unit length, ``sum_jk rho_jk s_j hy hz``."""
    g = prob.grid
    s = (h - g.z_min) / (g.z_max - g.z_min)
    return float(np.sum(prob.rho.c * s[:, None]) * g.hy * g.hz)


def target_mass(prob: Problem) -> float:
    """The mass the surface keeps: ``prob.mass``, else that of the reference rectangle."""
    if prob.mass is not None:
        return float(prob.mass)
    return mass(prob, np.full(prob.grid.ny, prob.grid.z_max))


def _mass_weights(prob: Problem) -> np.ndarray:
    """``d mass / d h_j`` (ny,), over the mass row's scale ``y_max (z_max - z_min)``."""
    g = prob.grid
    depth = g.z_max - g.z_min
    return np.sum(prob.rho.c, axis=1) * g.hy * g.hz / depth / (g.y_max * depth)


def residual(x: np.ndarray, prob: Problem) -> np.ndarray:
    """Residual ``(5, ny, nz)``: the mapped flow equations, then the kinematic condition
    (``rho v . N`` on the top face, per unit depth) of every column but the last, the mass
    constraint in the last, and identity rows for the unused entries of the fifth field.  Where
    the surface folds under z_min, NaN in the surface rows of the folded columns (so the Newton
    line search rejects the step and a failure names them) and zero elsewhere."""
    g = prob.grid
    u, h = split(x)
    r = np.zeros_like(x)
    surface = Mapping.of(g, h, prob.side)
    if surface is None:
        r[4, :, -1] = np.where(folded(g, h, prob.side), np.nan, 0.0)
        return r
    depth = g.z_max - g.z_min
    r[:4] = flow_residual(u, prob, surface)
    top = mass_flux(u, prob, surface)[1][:, -1]
    damping = prob.rho.fz[:, -1] * SURFACE_DAMPING * np.sqrt(-prob.gravity[2] * depth) * g.hy
    r[4, :-1, -1] = (top + damping * _short_wave_part(h, g.hy, prob.side))[:-1] / depth
    r[4, -1, -1] = (mass(prob, h) - target_mass(prob)) / (g.y_max * depth)
    r[4, :, :-1] = x[4, :, :-1]
    return r


def padded_surface(h: np.ndarray, side: str, width: int = 1) -> np.ndarray:
    """``h`` with ``width`` ghosts on each side (even: mirrored; extrap: quadratic, one by one)."""
    lo, hi = H_GHOSTS[side]
    out = list(h)
    for _ in range(width):
        out.insert(0, _ghost(lo, out[0], out[1], out[2]) if lo == "extrap" else out[2 * _])
        out.append(_ghost(hi, out[-1], out[-2], out[-3]) if hi == "extrap" else out[-1 - 2 * _])
    return np.array(out)


def _short_wave_part(h: np.ndarray, hy: float, side: str) -> np.ndarray:
    """Compact minus wide second difference of ``h``: ``-(hy^2/4) d^4h/dy^4`` on a smooth surface,
    ``-4 h / hy^2`` on an odd-even one (the surface's analogue of the Rhie-Chow term)."""
    hp = padded_surface(h, side, 2)
    compact = (hp[3:-1] - 2.0 * hp[2:-2] + hp[1:-3]) / hy**2
    wide = (hp[4:] - 2.0 * hp[2:-2] + hp[:-4]) / (4.0 * hy**2)
    return compact - wide


def scales(prob: Problem) -> np.ndarray:
    """Row scales of the five fields: the flow's, and the mass balance's for the surface rows."""
    flow = residual_scales(prob)
    return np.append(flow, flow[3])


class SurfaceJacobian:
    """Sparse Jacobian of :func:`residual`: coloured differences for the flow unknowns, five
    colours of ``h`` columns, the exact mass row and the identity rows."""

    def __init__(self, prob: Problem):
        g = prob.grid
        self.ny, self.nz = g.ny, g.nz
        self.flow = ColouredJacobian(4, 5, g.ny, g.nz)
        self.mass_weights = _mass_weights(prob)

    def __call__(self, fun, x: np.ndarray, r0: np.ndarray | None = None) -> sp.csc_matrix:
        ny, nz = self.ny, self.nz
        n = ny * nz
        if r0 is None:
            r0 = fun(x)
        ju = self.flow(lambda u: fun(np.concatenate([u, x[4:]])), x[:4], r0).tocoo()
        data, ri, ci = [ju.data], [ju.row], [ju.col]
        rows = np.arange(5 * n).reshape(5, ny, nz)
        h_cols = 4 * n + np.arange(ny) * nz + nz - 1
        step = 1e-7 * (1.0 + np.max(np.abs(x[4, :, -1])))
        for a in range(5):
            owned = np.arange(a, ny, 5)
            xp = x.copy()
            xp[4, owned, -1] += step
            dr = (fun(xp) - r0) / step
            dr[4, -1, -1] = 0.0  # the mass row is set exactly below
            owner = np.full(ny, -1)
            for j in owned:
                owner[max(j - 2, 0):j + 3] = j
            cols = np.broadcast_to(owner[None, :, None], dr.shape)
            keep = (cols >= 0) & (dr != 0.0)
            data.append(dr[keep])
            ri.append(rows[keep])
            ci.append(h_cols[cols[keep]])
        unused = rows[4, :, :-1].ravel()
        data += [np.ones(unused.size), self.mass_weights]
        ri += [unused, np.full(ny, rows[4, -1, -1])]
        ci += [unused, h_cols]
        return sp.csc_matrix((np.concatenate(data), (np.concatenate(ri), np.concatenate(ci))),
                             shape=(5 * n, 5 * n))
