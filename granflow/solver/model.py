"""Constitutive variants of the solver: the coefficients ``c1, c2, c3`` of :mod:`.kernel`.

Granular variants use the paper's parameter functions (Section 2.3, Eqs. 16-18):
``mu1 = f1(I) Theta^(-1/6)``, ``mu2 = f2(I) Theta^(-1/6)``, ``mu3 = f3(I)``, with the inertial number
``I = gdot d / sqrt(P / rho_s)`` of the solution (reduced units d = rho_s = G = 1) and Theta from DEM.

=====================  ==============================================================
variant                stress
=====================  ==============================================================
``second_order``       Eq. 5 with mu1, mu2, mu3
``mu2_zero``           mu2 = 0
``mu3_zero``           mu3 = 0
``first_order``        mu2 = mu3 = 0
``newtonian``          ``-P 1 + 2 eta D'`` (verification)
``second_order_fluid`` constant ``c1 = 2 eta``, ``c2 = 4 alpha2``, ``c3 = 4 alpha3`` (verification)
=====================  ==============================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granflow.rheology.parameters import PAPER, ParameterFunctions
from granflow.solver.settings import SolverSettings
from granflow.solver.variants import GRANULAR_VARIANTS, VARIANTS


@dataclass(frozen=True)
class GranularLaw:
    """Second-order granular law with the paper's (or calibrated) parameter functions.

    Parameters
    ----------
    variant : str
        One of ``GRANULAR_VARIANTS``.
    params : ParameterFunctions
        ``mu(I, Theta) -> (mu1, mu2, mu3)``.
    p_floor : float
        Pressure floor used in ``I`` and in the coefficients where the solution's P drops below it
        (near the free surface), in units of rho_s G d.
    I_max : float
        Smooth cap of the inertial number fed to the parameter functions,
        ``I_eff = I (1 + (I/I_max)^4)^(-1/4)`` (1.5 % below I at I = I_max/2): the paper's fits were
        calibrated for I below about 1 and f1 turns negative near I = 12.5, which would make the
        law anti-dissipative at the free-surface corner where P -> 0.  ``inf`` disables it.
    """

    variant: str = "second_order"
    params: ParameterFunctions = field(default=PAPER)
    p_floor: float = SolverSettings.p_floor
    I_max: float = 3.0

    def __post_init__(self):
        if self.variant not in GRANULAR_VARIANTS:
            raise ValueError(f"unknown granular variant {self.variant!r}; have {tuple(GRANULAR_VARIANTS)}")

    def mu(self, gdot, P, theta):
        """``(mu1, mu2, mu3, I)`` with the variant's zeros applied."""
        Pp = np.maximum(P, self.p_floor)
        I = gdot / np.sqrt(Pp)
        I_eff = I * (1.0 + (I / self.I_max) ** 4) ** -0.25 if np.isfinite(self.I_max) else I
        mu1, mu2, mu3 = self.params.mu(I_eff, theta)
        keep2, keep3 = GRANULAR_VARIANTS[self.variant]
        return mu1, (mu2 if keep2 else 0.0), (mu3 if keep3 else 0.0), I

    def coefficients(self, gdot, P, theta):
        """``(c1, c2, c3)`` of Eq. 5 written as in :mod:`.kernel`."""
        mu1, mu2, mu3, _ = self.mu(gdot, P, theta)
        Pp = np.maximum(P, self.p_floor)
        a = 2.0 / gdot
        return mu1 * Pp * a, mu2 * Pp * a * a, mu3 * Pp * a * a

    def describe(self) -> dict:
        return {"variant": self.variant, "parameter_functions": self.params.name,
                "p1": self.params.p1, "p2": self.params.p2, "p_floor": self.p_floor,
                "I_max": self.I_max}


@dataclass(frozen=True)
class ConstantLaw:
    """Newtonian fluid or second-order fluid with constant coefficients (verification modes).

    ``sigma = -P 1 + 2 eta D' - 4 alpha2 (D^2)' - 4 alpha3 (D W - W D)``.
    """

    variant: str = "newtonian"
    eta: float = 1.0
    alpha2: float = 0.0
    alpha3: float = 0.0

    def __post_init__(self):
        if not (np.isfinite(self.eta) and self.eta > 0):
            raise ValueError(f"{self.variant}: the viscosity eta must be positive and finite "
                             f"(a negative one makes the flow unstable), got {self.eta}")
        for name in ("alpha2", "alpha3"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"{self.variant}: {name} must be finite, got {getattr(self, name)}")

    def mu(self, gdot, P, theta):
        """Equivalent ``(mu1, mu2, mu3, I)`` of the constant law (for output only)."""
        Pp = np.maximum(P, 1e-12)
        return (self.eta * gdot / Pp, self.alpha2 * gdot**2 / Pp, self.alpha3 * gdot**2 / Pp,
                gdot / np.sqrt(Pp))

    def coefficients(self, gdot, P, theta):
        return 2.0 * self.eta, 4.0 * self.alpha2, 4.0 * self.alpha3

    def describe(self) -> dict:
        return {"variant": self.variant, "eta": self.eta, "alpha2": self.alpha2, "alpha3": self.alpha3}


def make_law(variant: str = "second_order", params: ParameterFunctions = PAPER, p_floor: float = SolverSettings.p_floor,
             eta: float = 1.0, alpha2: float = 0.0, alpha3: float = 0.0):
    """The law of a variant by name (see the module table)."""
    if variant in GRANULAR_VARIANTS:
        return GranularLaw(variant, params, p_floor)
    if variant == "newtonian":
        return ConstantLaw("newtonian", eta)
    if variant == "second_order_fluid":
        return ConstantLaw("second_order_fluid", eta, alpha2, alpha3)
    raise ValueError(f"unknown variant {variant!r}; have {VARIANTS}")
