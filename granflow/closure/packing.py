"""phi laws for the closure: phi(I), phi(Theta) and phi(I, Theta) fitted on planar runs.

``phi = c0 - c1 I^e1`` (the dense-flow dilatancy law), ``phi = c0 - c1 Theta^e1`` (an equation
of state, P = rho_s T / Theta(phi)), and ``phi = c0 - c1 I^e1 - c2 Theta^e2``.  Each is fitted
by nonlinear least squares on the valid planes (cuts of Section 2.2.1), each plane weighted by
``1 / phi_se^2`` floored at :data:`PHI_SE_FLOOR` so a few very quiet planes cannot dominate.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from granflow.closure.terms import Profile

#: Floor of the phi standard error in the fit weights.
PHI_SE_FLOOR = 2e-3
#: The laws by name: the variables each one uses.
LAWS = {"I": ("I",), "Theta": ("Theta",), "I,Theta": ("I", "Theta")}


@dataclass(frozen=True)
class PackingLaw:
    """``phi = c0 - sum_k c_k x_k^e_k`` over the variables of :data:`LAWS` [name]."""

    name: str
    c0: float
    coefficients: tuple[float, ...]
    exponents: tuple[float, ...]

    def __call__(self, **fields) -> np.ndarray:
        """phi from the named fields (``I=``, ``Theta=``)."""
        out = self.c0
        for var, c, e in zip(LAWS[self.name], self.coefficients, self.exponents):
            out = out - c * np.asarray(fields[var], dtype=float) ** e
        return out


def fit_packing(profiles: Sequence[Profile], name: str) -> PackingLaw:
    """The law ``name`` (a key of :data:`LAWS`) fitted on the valid planes of ``profiles``."""
    if name not in LAWS:
        raise ValueError(f"unknown phi law {name!r}: one of {tuple(LAWS)}")
    cat = {v: np.concatenate([getattr(p, v)[p.valid] for p in profiles])
           for v in ("phi", "phi_se", "I", "Theta")}
    if cat["phi"].size < 5:
        raise ValueError(f"fewer than 5 valid planes to fit the phi law {name!r}")
    w = 1.0 / np.maximum(cat["phi_se"], PHI_SE_FLOOR)
    nvar = len(LAWS[name])

    def law(x) -> PackingLaw:
        return PackingLaw(name, float(x[0]), tuple(x[1:1 + nvar]), tuple(x[1 + nvar:]))

    def residual(x):
        return w * (law(x)(I=cat["I"], Theta=cat["Theta"]) - cat["phi"])

    x0 = np.array([0.64] + [0.3] * nvar + [0.5] * nvar)
    lower = [0.0] + [0.0] * nvar + [0.05] * nvar
    upper = [1.0] + [np.inf] * nvar + [3.0] * nvar
    return law(least_squares(residual, x0, bounds=(lower, upper)).x)


def packing_residual(law: PackingLaw, p: Profile) -> np.ndarray:
    """``phi_law - phi`` on the valid planes of ``p``."""
    return law(I=p.I[p.valid], Theta=p.Theta[p.valid]) - p.phi[p.valid]
