"""Theta at a rough frozen wall, measured on the planar runs: the chute's base condition (#18).

What a wall does to the fluctuation energy is read, for each of the two walls of a planar run,
on the plane at :data:`BASE_DISTANCE` from the wall surface (the top of its frozen particles,
``wall_surface_bottom`` / ``wall_surface_top``): the chute's base z_min lies 2 d above the mean
height of its lowest mobile particles, which sit 0.09 d below the base's wall surface in the
four chute runs, so the chute's base faces are 1.9 d from its wall.  There (:func:`wall_samples`):
T, P, Theta, phi, I, mu = |sigma_xz| / P, the slip |v_x - V_wall|, the log-gradient of T into
the bulk ``g = d ln T / dn`` (n the distance from the wall surface; a straight-line fit of
ln T over :data:`GRADIENT_WINDOW` about the plane) and the fluctuation-energy flux into the
wall ``q = k T g`` (k of the energy closure, :mod:`.energy`).

Two wall laws (:data:`FORMS`), each a boundary condition on the face of the lowest cells:

- ``"theta_I"``: Theta on the wall face from I there, ``ln Theta_w = c0 + c1 ln I_w``
  (Dirichlet), fitted on every wall by least squares in ln Theta;
- ``"robin"``: ``d ln T / dn = g_w`` on the face, a constant: an absorbing wall (the flux
  into it ``q = k g_w T``) over which T decays within ``1 / g_w``; fitted as the mean of g over
  the walls that slip by less than :data:`SLIP_MAX`, where the wall absorbs (at faster walls g
  is negative: the slip heats the flow) and which the chute's base (v = 0 on z_min) is.

:meth:`WallLaw.face_temperature` turns either into T on the face from the adjacent cells, as
a ghost value ``2 T_face - T_1`` needs it; :func:`wall_scores` scores each form fitted on all
walls and leave-one-geometry-out.  Reduced units rho_s = d = 1.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from granflow.closure.energy import EnergyClosure

#: Distance (d) from the wall surface of the plane where a wall law holds (module doc).
BASE_DISTANCE = 1.9
#: Width (d) of the straight-line fit of ln T that gives the log-gradient g.
GRADIENT_WINDOW = 1.0
#: Walls slipping less than this (sqrt(G d), or d sqrt(P/rho_s)) count as absorbing for
#: ``"robin"``.
SLIP_MAX = 0.05
#: Smallest I passed to ``"theta_I"`` (below the slowest planar wall's 2e-5 by a decade and
#: more; I = 0 would give Theta = 0).
I_FLOOR = 1e-8
#: The wall laws by name: what each one fits (module doc).
FORMS = {"theta_I": "ln Theta_w = c0 + c1 ln I_w", "robin": "d ln T / dn = g_w"}
#: The form the catalog's predictive chute takes at its base (``granflow solve --theta
#: closure_wall``): on DEM's chute flow it brings the lowest cells' Theta closer to DEM's than
#: ``"theta_I"`` at every angle, and it does not feed the flow's error in I back into the base.
CHUTE_FORM = "robin"
#: Fields a planar run must hold for :func:`wall_samples`.
REQUIRED = ("z", "T", "P", "phi", "I", "v_x", "sigma_xz", "wall_surface_bottom",
            "wall_surface_top")


@dataclass(frozen=True)
class WallSample:
    """One wall of a planar run on the plane at ``distance`` from its surface (module doc)."""

    run: str
    geometry: str
    side: str
    distance: float
    T: float
    P: float
    Theta: float
    phi: float
    I: float
    mu: float
    slip: float
    g: float
    q: float


def wall_samples(name: str, ds: xr.Dataset, closure: EnergyClosure,
                 distance: float = BASE_DISTANCE) -> list[WallSample]:
    """The two :class:`WallSample` (``"bottom"``, ``"top"``) of planar run ``name``.

    Parameters
    ----------
    name : str
        Run name (for messages and tables).
    ds : xarray.Dataset
        Time-averaged planar fields of dims ``(z,)`` with :data:`REQUIRED`, the geometry (a
        ``geometry`` coordinate or attribute) and ``V_wall`` (coordinate or attribute; the top
        wall's velocity, the bottom one is at rest).
    closure : EnergyClosure
        Gives k for the flux ``q`` (a conductivity is needed).
    distance : float
        Distance (d) of the plane from each wall surface.

    Returns
    -------
    list of WallSample
    """
    missing = [v for v in REQUIRED if v not in ds.variables]
    if missing:
        raise ValueError(f"run {name!r} lacks the fields {missing}")
    if closure.b is None:
        raise ValueError("wall samples need an energy closure with a conductivity (b)")
    geo = str(ds["geometry"].values) if "geometry" in ds.variables else ds.attrs.get("geometry")
    if not geo:
        raise ValueError(f"run {name!r}: no geometry coordinate or attribute")
    v_wall = float(ds["V_wall"].values) if "V_wall" in ds.variables else ds.attrs.get("V_wall")
    if v_wall is None:
        raise ValueError(f"run {name!r}: no V_wall coordinate or attribute")
    z = np.asarray(ds["z"].values, dtype=float)
    a = {v: np.asarray(ds[v].values, dtype=float) for v in ("T", "P", "phi", "I", "v_x",
                                                             "sigma_xz")}
    out = []
    for side, surface, sign, velocity in (
            ("bottom", float(ds["wall_surface_bottom"]), 1.0, 0.0),
            ("top", float(ds["wall_surface_top"]), -1.0, v_wall)):
        n = sign * (z - surface)
        order = np.argsort(n)
        at = {v: float(np.interp(distance, n[order], x[order])) for v, x in a.items()}
        window = (np.abs(n - distance) <= GRADIENT_WINDOW / 2) & (a["T"] > 0)
        if window.sum() < 3 or not at["T"] > 0 or not at["P"] > 0:
            raise ValueError(f"run {name!r}: no resolved T at {distance} d from its {side} wall")
        g = float(np.polyfit(n[window], np.log(a["T"][window]), 1)[0])
        k = float(closure.conductivity(at["T"], at["P"]))
        out.append(WallSample(run=name, geometry=str(geo), side=side, distance=distance,
                              T=at["T"], P=at["P"], Theta=at["T"] / at["P"], phi=at["phi"],
                              I=at["I"], mu=abs(at["sigma_xz"]) / at["P"],
                              slip=abs(at["v_x"] - velocity), g=g, q=k * at["T"] * g))
    return out


@dataclass(frozen=True)
class WallLaw:
    """A wall law of :data:`FORMS` [``form``] with its ``coefficients`` (``(c0, c1)`` for
    ``"theta_I"``, ``(g_w,)`` for ``"robin"``), holding at ``distance`` from the wall."""

    form: str
    coefficients: tuple[float, ...]
    distance: float = BASE_DISTANCE

    def __post_init__(self):
        if self.form not in FORMS:
            raise ValueError(f"unknown wall law {self.form!r}: one of {tuple(FORMS)}")
        size = {"theta_I": 2, "robin": 1}[self.form]
        if len(self.coefficients) != size:
            raise ValueError(f"wall law {self.form!r} takes {size} coefficients, got "
                             f"{len(self.coefficients)}")

    def theta(self, I) -> np.ndarray:
        """Theta on the wall of ``"theta_I"`` at I (floored at :data:`I_FLOOR`)."""
        if self.form != "theta_I":
            raise ValueError(f"wall law {self.form!r} gives a gradient, not Theta")
        c0, c1 = self.coefficients
        return np.exp(c0 + c1 * np.log(np.maximum(np.asarray(I, dtype=float), I_FLOOR)))

    def face_temperature(self, T1, P, I, h: float) -> np.ndarray:
        """T on the wall face from the cells next to it.

        Parameters
        ----------
        T1 : array_like
            T at the centres of the cells next to the wall, ``h / 2`` from the face.
        P, I : array_like
            P and I on the face (``"theta_I"`` reads them; ``"robin"`` does not).
        h : float
            The cells' size normal to the wall.

        Returns
        -------
        ndarray
            ``"theta_I"``: ``P Theta_w(I)``.  ``"robin"``: ``T1 / (1 + g_w h / 2)``, the face
            value whose compact gradient ``(T1 - T_face) / (h / 2)`` is ``g_w T_face``, so the
            ghost ``2 T_face - T1`` gives the Robin condition at second order.
        """
        if self.form == "theta_I":
            return np.asarray(P, dtype=float) * self.theta(I)
        (g,) = self.coefficients
        return np.asarray(T1, dtype=float) / (1.0 + 0.5 * g * h)

    def as_dict(self) -> dict:
        """The law as JSON-ready values (form, its equation, coefficients, distance)."""
        return {"form": self.form, "law": FORMS[self.form],
                "coefficients": [float(c) for c in self.coefficients],
                "distance": float(self.distance)}


def _training(samples: Sequence[WallSample], form: str) -> list[WallSample]:
    return [s for s in samples if form != "robin" or s.slip < SLIP_MAX]


def fit_wall(samples: Sequence[WallSample], form: str) -> WallLaw:
    """The wall law ``form`` (a key of :data:`FORMS`) fitted on ``samples`` (module doc)."""
    if form not in FORMS:
        raise ValueError(f"unknown wall law {form!r}: one of {tuple(FORMS)}")
    train = _training(samples, form)
    distances = {s.distance for s in train}
    if len(distances) > 1:
        raise ValueError(f"wall samples at several distances {sorted(distances)}")
    if len(train) < 3:
        raise ValueError(f"fewer than 3 wall samples to fit the wall law {form!r}"
                         + (f" (slip < {SLIP_MAX})" if form == "robin" else ""))
    if form == "robin":
        coefficients = (float(np.mean([s.g for s in train])),)
    else:
        lnI = np.log([s.I for s in train])
        X = np.column_stack([np.ones_like(lnI), lnI])
        c = np.linalg.lstsq(X, np.log([s.Theta for s in train]), rcond=None)[0]
        coefficients = (float(c[0]), float(c[1]))
    return WallLaw(form, coefficients, distances.pop())


def wall_residual(law: WallLaw, samples: Sequence[WallSample]) -> np.ndarray:
    """Measured minus law on the samples ``law`` applies to: ln Theta for ``"theta_I"``, g
    (1/d) for ``"robin"`` (only the walls slipping less than :data:`SLIP_MAX`)."""
    used = _training(samples, law.form)
    if law.form == "robin":
        return np.array([s.g - law.coefficients[0] for s in used])
    return np.log([s.Theta for s in used]) - np.log(law.theta([s.I for s in used]))


def wall_scores(samples: Sequence[WallSample], forms: Sequence[str] = tuple(FORMS)) -> list[dict]:
    """Each wall law per geometry, fitted on all walls (``mode`` ``"fit"``) and without the
    geometry scored (``"logo"``): ``walls`` scored, ``rms`` and ``bias`` of
    :func:`wall_residual`, and the coefficients of the law used."""
    geos = list(dict.fromkeys(s.geometry for s in samples))
    out = []
    for form in forms:
        laws = {"fit": dict.fromkeys(geos, fit_wall(samples, form))}
        laws["logo"] = {g: fit_wall([s for s in samples if s.geometry != g], form) for g in geos}
        for mode, by_geo in laws.items():
            for g in geos:
                r = wall_residual(by_geo[g], [s for s in samples if s.geometry == g])
                if r.size == 0:
                    continue
                out.append({"form": form, "mode": mode, "geometry": g, "walls": int(r.size),
                            "rms": float(np.sqrt(np.mean(r**2))), "bias": float(np.mean(r)),
                            "coefficients": list(by_geo[g].coefficients)})
    return out
