"""Parameter functions of the second-order model (Section 2.3).

``mu1 = f1(I) Theta^(-p1)``, ``mu2 = f2(I) Theta^(-p2)``, ``mu3 = f3(I)``.  Any set of parameter
functions, the paper's or one fitted from our data, shares the :class:`ParameterFunctions`
interface: ``params.mu(I, Theta) -> (mu1, mu2, mu3)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class PowerSum:
    """``f(I) = sum_k c_k I^e_k``, held at ``f(I_max)`` above ``I_max`` (default: nowhere)."""

    coefficients: tuple[float, ...]
    exponents: tuple[float, ...]
    I_max: float = np.inf

    def __call__(self, I):
        I = np.minimum(np.asarray(I, dtype=float), self.I_max)
        return sum(c * I**e for c, e in zip(self.coefficients, self.exponents))


@dataclass(frozen=True)
class ParameterFunctions:
    """``mu_k(I, Theta)`` of the second-order model.

    Parameters
    ----------
    f1, f2, f3 : callable
        Master curves of I.
    p1, p2 : float
        Theta exponents: ``mu1 = f1(I) Theta^(-p1)``, ``mu2 = f2(I) Theta^(-p2)``.
    name : str
        Label recorded with every result that uses these functions.
    """

    f1: PowerSum
    f2: PowerSum
    f3: PowerSum
    p1: float = 1.0 / 6.0
    p2: float = 1.0 / 6.0
    name: str = "custom"
    meta: dict = field(default_factory=dict, compare=False)

    def mu(self, I, Theta):
        """Return ``(mu1, mu2, mu3)`` at inertial number ``I`` and dimensionless temperature ``Theta``."""
        Theta = np.asarray(Theta, dtype=float)
        return self.f1(I) * Theta ** (-self.p1), self.f2(I) * Theta ** (-self.p2), self.f3(I)


#: The paper's fits for mu_p = 0.4, used by its FDM runs (Section 2.3; f3 without chute data).
PAPER = ParameterFunctions(
    f1=PowerSum((0.141, 0.132, 0.29, -0.050), (0.21, 0.4, 0.8, 1.6)),
    f2=PowerSum((0.093, 0.195, -0.035), (0.29, 1.2, 2.0)),
    f3=PowerSum((-0.045,), (1.0,)),
    p1=1.0 / 6.0,
    p2=1.0 / 6.0,
    name="kim_kamrin_2023",
)


def from_calibration(cal, name: str | None = None) -> ParameterFunctions:
    """Parameter functions from a calibration Dataset of :func:`granflow.calibrate.calibrate`.

    Reads ``f1_coefficient``/``f1_exponent`` (likewise f2, f3) and the exponents ``p1``, ``p2``
    with which f1 and f2 were fitted.  f2 and f3 are held at their values at the largest I they
    were fitted to (``f2_I_max``, ``f3_I_max``, where the calibration records them): a power sum
    fitted up to there can change sign soon after (granflow's f2 of 2026-12-18 near I = 0.95,
    data up to 0.31), and the chute's free surface reaches I of order 1.  f1 is extrapolated:
    the flow needs mu1 to keep growing with I (with f1 held too, every solver variant diverged
    at the free surface: a capped mu1 cannot carry its stress ratio).
    """

    def power_sum(k, hold: bool = False):
        top = f"f{k}_I_max"
        return PowerSum(tuple(float(c) for c in np.asarray(cal[f"f{k}_coefficient"])),
                        tuple(float(e) for e in np.asarray(cal[f"f{k}_exponent"])),
                        float(cal[top]) if hold and top in cal else np.inf)

    return ParameterFunctions(
        f1=power_sum(1), f2=power_sum(2, hold=True), f3=power_sum(3, hold=True),
        p1=float(cal["p1"]), p2=float(cal["p2"]),
        name=name or cal.attrs.get("calibration_name", "calibrated"),
        meta={"source": cal.attrs.get("title", ""), "history": cal.attrs.get("history", "")},
    )
