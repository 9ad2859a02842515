"""The granular material of Section 2.2.1 in reduced units, and the contact model's constants.

Reduced units (PHYSICS.md section 1): mean diameter ``d = 1`` and solid density ``rho_s = 1``.
Scenes with gravity use ``G = 1`` (time unit sqrt(d/G), stress unit rho_s G d); scenes without
use ``P_wall = 1`` (time unit d sqrt(rho_s/P_wall)).

Contact model (Cundall & Strack, as the paper): a linear spring-dashpot in the normal direction,
``F_n = k_n delta_n - gamma_n v_n``, a tangential spring ``k_t = (2/7) k_n`` with history, capped at
``mu_p F_n`` (``mu_p = 0.4``), no tangential dashpot.  LAMMPS's ``gran/hooke/history`` scales the
normal dashpot by each pair's effective mass, ``F_damp = m_ij gamma_n' v_n`` with
``m_ij = m_i m_j / (m_i + m_j)``; our choice is ``gamma_n' = gamma_n / m_eff`` with the paper's
``m_eff = m/2`` of the mean grain, so a pair of mean grains rebounds with exactly ``epsilon`` and
every pair's damping ratio stays within a few per cent of it.  The binary collision test
(`tests/test_material.py`) measures restitution and contact time against these formulas.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

#: Paper's physical values for mapping reduced results back to SI (Section 2.2.1).
PAPER_SI = {"d_m": 0.8e-3, "rho_s_kg_m3": 2500.0, "k_n_N_m": 2.63e5}


def sphere_volume(diameter):
    """Volume ``(pi/6) d^3`` of a sphere of the given diameter."""
    return math.pi / 6.0 * diameter**3


@dataclass(frozen=True)
class Material:
    """Grains and contacts of Section 2.2.1.

    Parameters
    ----------
    k_n : float
        Normal spring constant in reduced units (force per length, rho_s G d^2 or P_wall d).
    restitution : float
        Normal coefficient of restitution ``epsilon`` of a binary collision.
    mu_p : float
        Interparticle (Coulomb) friction coefficient.
    kt_over_kn : float
        Tangential spring constant over ``k_n``.
    d_min, d_max : float
        Diameters are uniform in ``[d_min, d_max]`` (in units of the mean diameter ``d``).
    rho_s : float
        Solid density.
    dt_over_tau_c : float
        Time step as a fraction of the binary collision time ``tau_c``.
    """

    k_n: float = 2.0e5
    restitution: float = 0.24
    mu_p: float = 0.4
    kt_over_kn: float = 2.0 / 7.0
    d_min: float = 0.8
    d_max: float = 1.2
    rho_s: float = 1.0
    dt_over_tau_c: float = 0.06

    def __post_init__(self):
        if not self.k_n > 0:
            raise ValueError(f"material: k_n must be positive, got {self.k_n}")
        if not 0 < self.restitution < 1:
            raise ValueError(f"material: restitution must lie in (0, 1), got {self.restitution}")
        if not self.mu_p >= 0:
            raise ValueError(f"material: mu_p must be non-negative, got {self.mu_p}")
        if not 0 < self.d_min <= self.d_max:
            raise ValueError(f"material: need 0 < d_min <= d_max, got {self.d_min}, {self.d_max}")
        if not 0 < self.dt_over_tau_c <= 0.2:
            raise ValueError(f"material: dt_over_tau_c must lie in (0, 0.2], got {self.dt_over_tau_c}")

    @property
    def d_mean(self) -> float:
        return 0.5 * (self.d_min + self.d_max)

    @property
    def mass(self) -> float:
        """Mass ``m = (pi/6) d^3 rho_s`` of the mean grain."""
        return sphere_volume(self.d_mean) * self.rho_s

    @property
    def m_eff(self) -> float:
        """Effective mass ``m/2`` of a collision of two mean grains."""
        return 0.5 * self.mass

    @property
    def k_t(self) -> float:
        return self.kt_over_kn * self.k_n

    @property
    def gamma_n(self) -> float:
        """Normal damping ``gamma_n = sqrt(4 m_eff k_n / (1 + (pi / ln eps)^2))`` (force/velocity)."""
        return math.sqrt(4.0 * self.m_eff * self.k_n / (1.0 + (math.pi / math.log(self.restitution)) ** 2))

    @property
    def gamma_n_per_mass(self) -> float:
        """LAMMPS ``gran/hooke/history`` damping ``gamma_n / m_eff`` (1/time)."""
        return self.gamma_n / self.m_eff

    @property
    def tau_c(self) -> float:
        """Binary collision time ``pi sqrt(m/(2 k_n)) sqrt(1 + (ln eps / pi)^2)``.

        Half the period of the damped oscillator of two mean grains (the paper prints the factor
        without the square root; the damped frequency needs it, PHYSICS.md section 1).
        """
        return math.pi * math.sqrt(self.mass / (2.0 * self.k_n)) * math.sqrt(
            1.0 + (math.log(self.restitution) / math.pi) ** 2
        )

    @property
    def dt(self) -> float:
        """Time step ``0.06 tau_c``."""
        return self.dt_over_tau_c * self.tau_c

    def stiffness_number(self, pressure: float) -> float:
        """``k_n / (P d)`` at a pressure ``P``."""
        return self.k_n / (pressure * self.d_mean)

    def lammps_pair_commands(self) -> list[str]:
        """``pair_style``/``pair_coeff`` lines for LAMMPS's ``gran/hooke/history``.

        Arguments: ``Kn Kt gamma_n gamma_t xmu dampflag``; ``gamma_t = 0`` (the paper's tangential
        force has no dashpot) and ``dampflag = 1``.
        """
        return [
            f"pair_style gran/hooke/history {self.k_n:.10g} {self.k_t:.10g} "
            f"{self.gamma_n_per_mass:.10g} 0.0 {self.mu_p:.10g} 1",
            "pair_coeff * *",
        ]

    def to_dict(self) -> dict:
        out = asdict(self)
        out.update(gamma_n=self.gamma_n, tau_c=self.tau_c, dt=self.dt, mass=self.mass)
        return out
