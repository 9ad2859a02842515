"""Cell-centred grid of the chute cross-section and its ghost-cell boundary conditions.

Section 3.2 of Kim & Kamrin (2023): y in [0, L_y] (L_y = 10 d), z in [z_min, z_max]; the paper's
"stress grid" has 20 x 40 points.  Layout used here::

    z_max  +-----+-----+-----+   top z-faces: the DEM traction sigma . z_hat is the flux
           |  c  |  c  |  c  |   c: cell centres (ny, nz): v_x, v_y, v_z, P, rho, Theta
           +-----+-----+-----+   vertical lines: y-faces (ny+1, nz)
           |  c  |  c  |  c  |   horizontal lines: z-faces (ny, nz+1)
    z_min  +-----+-----+-----+   stresses live on faces, velocities and P at centres
          y=0               y=L_y

Boundary conditions enter only through one layer of ghost cells, filled by :func:`pad` from a
:class:`GhostRule` per field.  The rules of the chute (PHYSICS.md section 5) are ``CHUTE``; the
verification channel with a real side wall uses ``CHANNEL``.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np

#: Ghost kinds: ``even`` mirrors the first interior value (zero normal derivative at the face; exact
#: on a symmetry plane), ``odd`` mirrors it with a sign change (zero value; exact on an
#: antisymmetry plane), ``wall`` is the second-order Dirichlet ghost ``-2 v_0 + v_1/3`` (zero value
#: on a real wall, quadratic through the wall value and the two nearest cells), ``extrap``
#: extrapolates quadratically from the three nearest cells (no condition imposed).
GHOST_KINDS = ("even", "odd", "wall", "extrap")


@dataclass(frozen=True)
class Grid:
    """Uniform cell-centred grid on ``[0, y_max] x [z_min, z_max]``.

    Parameters
    ----------
    ny, nz : int
        Number of cells in y and z (the paper: 20 x 40).
    y_max : float
        Side boundary (10 d in the paper).
    z_min, z_max : float
        Bottom and top of the domain (5.49 d and 24.25 d in the paper).

    The chute's defaults are :class:`granflow.solver.settings.SolverSettings`'s; a grid has none.
    """

    ny: int
    nz: int
    y_max: float
    z_min: float
    z_max: float

    def __post_init__(self):
        for name in ("ny", "nz"):
            count = getattr(self, name)
            if not isinstance(count, numbers.Integral) or isinstance(count, bool):
                raise ValueError(f"{name} must be a whole number of cells, got {count!r}")
        if self.ny < 3 or self.nz < 3:
            raise ValueError(f"need at least 3 x 3 cells, got {self.ny} x {self.nz}")
        if not all(np.isfinite((self.y_max, self.z_min, self.z_max))):
            raise ValueError(f"domain bounds must be finite: y_max={self.y_max}, "
                             f"z in [{self.z_min}, {self.z_max}]")
        if not (self.y_max > 0 and self.z_max > self.z_min):
            raise ValueError(f"empty domain: y_max={self.y_max}, z in [{self.z_min}, {self.z_max}]")

    @property
    def hy(self) -> float:
        return self.y_max / self.ny

    @property
    def hz(self) -> float:
        return (self.z_max - self.z_min) / self.nz

    @property
    def shape(self) -> tuple[int, int]:
        return (self.ny, self.nz)

    @property
    def y(self) -> np.ndarray:
        """Cell-centre y, shape (ny,)."""
        return (np.arange(self.ny) + 0.5) * self.hy

    @property
    def z(self) -> np.ndarray:
        """Cell-centre z, shape (nz,)."""
        return self.z_min + (np.arange(self.nz) + 0.5) * self.hz

    @property
    def y_faces(self) -> np.ndarray:
        """y of the y-faces, shape (ny+1,)."""
        return np.arange(self.ny + 1) * self.hy

    @property
    def z_faces(self) -> np.ndarray:
        """z of the z-faces, shape (nz+1,)."""
        return self.z_min + np.arange(self.nz + 1) * self.hz

    def points(self, where: str) -> tuple[np.ndarray, np.ndarray]:
        """Meshgrids ``(Y, Z)`` of the cell centres (``"c"``), y-faces (``"fy"``) or z-faces (``"fz"``)."""
        ys = {"c": self.y, "fy": self.y_faces, "fz": self.y}[where]
        zs = {"c": self.z, "fy": self.z, "fz": self.z_faces}[where]
        return np.meshgrid(ys, zs, indexing="ij")

    def as_dict(self) -> dict:
        return {"ny": self.ny, "nz": self.nz, "y_max": self.y_max, "z_min": self.z_min,
                "z_max": self.z_max, "hy": self.hy, "hz": self.hz,
                "layout": "cell-centred; stresses on faces; one ghost layer"}


@dataclass(frozen=True)
class GhostRule:
    """Ghost kinds at the four sides: ``y_lo`` (y = 0), ``y_hi`` (y = y_max), ``z_lo``, ``z_hi``."""

    y_lo: str
    y_hi: str
    z_lo: str
    z_hi: str

    def __post_init__(self):
        for side in (self.y_lo, self.y_hi, self.z_lo, self.z_hi):
            if side not in GHOST_KINDS:
                raise ValueError(f"unknown ghost kind {side!r}; have {GHOST_KINDS}")


# PHYSICS.md section 5.  y = 0: mirror plane (v_y = 0, v_x and v_z even).  y = y_max: the outer zone
# is the mirror image with x reversed, so v_x and v_y are odd (v_x = v_y = 0) and v_z even.
# z_min: no-slip wall.  z_max: the traction is imposed as a flux, so the velocity ghost only
# extrapolates (the paper's "extrapolated velocity gradient").  Pressure even across both sides,
# extrapolated at bottom and top (it carries no boundary condition of its own there).
CHUTE = (GhostRule(y_lo="even", y_hi="odd", z_lo="wall", z_hi="extrap"),
         GhostRule(y_lo="odd", y_hi="odd", z_lo="wall", z_hi="extrap"),
         GhostRule(y_lo="even", y_hi="even", z_lo="wall", z_hi="extrap"),
         GhostRule(y_lo="even", y_hi="even", z_lo="extrap", z_hi="extrap"))
# Verification channel: a real no-slip wall at y = y_max, where the pressure is extrapolated.
CHANNEL = (GhostRule(y_lo="even", y_hi="wall", z_lo="wall", z_hi="extrap"),
           GhostRule(y_lo="odd", y_hi="wall", z_lo="wall", z_hi="extrap"),
           GhostRule(y_lo="even", y_hi="wall", z_lo="wall", z_hi="extrap"),
           GhostRule(y_lo="even", y_hi="extrap", z_lo="extrap", z_hi="extrap"))
#: Ghost rules ``(v_x, v_y, v_z, P)`` by kind of side boundary at y = y_max.
RULES = {"mirror": CHUTE, "wall": CHANNEL}


def _ghost(kind: str, first, second, third):
    """Ghost value beyond ``first`` (the boundary cell), ``second`` and ``third`` further in."""
    if kind == "even":
        return first
    if kind == "odd":
        return -first
    if kind == "wall":
        return -2.0 * first + second / 3.0
    return 3.0 * first - 3.0 * second + third


def pad(a: np.ndarray, rule: GhostRule) -> np.ndarray:
    """Add one ghost layer to a cell field: ``(ny, nz) -> (ny+2, nz+2)``.

    z ghosts are filled first, then y ghosts from the z-padded columns, so the corner ghosts obey
    both rules (needed by the cross derivatives on faces next to a corner).
    """
    ny, nz = a.shape
    out = np.empty((ny + 2, nz + 2), dtype=a.dtype)
    out[1:-1, 1:-1] = a
    out[1:-1, 0] = _ghost(rule.z_lo, a[:, 0], a[:, 1], a[:, 2])
    out[1:-1, -1] = _ghost(rule.z_hi, a[:, -1], a[:, -2], a[:, -3])
    out[0, :] = _ghost(rule.y_lo, out[1, :], out[2, :], out[3, :])
    out[-1, :] = _ghost(rule.y_hi, out[-2, :], out[-3, :], out[-4, :])
    return out
