"""The contact model of Section 2.2.1 against its formulas, and LAMMPS against the model."""

import math

import pytest

from granflow.dem.collision import binary_collision
from granflow.material import Material


def test_damping_and_collision_time_formulas():
    m = Material(k_n=2.0e5)
    # independent evaluation of the paper's expressions with m_eff = m/2
    mass = math.pi / 6.0
    gamma = math.sqrt(4 * (mass / 2) * 2.0e5 / (1 + (math.pi / math.log(0.24)) ** 2))
    assert m.gamma_n == pytest.approx(gamma, rel=1e-12)
    # damped half period of the two-grain oscillator
    omega0 = math.sqrt(2.0e5 / (mass / 2))
    zeta = gamma / (2 * math.sqrt(2.0e5 * mass / 2))
    assert m.tau_c == pytest.approx(math.pi / (omega0 * math.sqrt(1 - zeta**2)), rel=1e-12)
    assert m.dt == pytest.approx(0.06 * m.tau_c)
    assert m.k_t == pytest.approx(2.0 / 7.0 * 2.0e5)


@pytest.mark.lammps
def test_binary_collision_reproduces_restitution_and_contact_time():
    """At a converged step LAMMPS's gran/hooke/history, fed our constants, gives epsilon and
    tau_c of the formulas within 2 % (a wrong damping mapping, e.g. gamma_n not divided by
    m_eff, misses by far more)."""
    m = Material(k_n=1.0e4, dt_over_tau_c=0.005)
    r = binary_collision(m, v0=0.1)
    assert r["restitution"] == pytest.approx(0.24, rel=0.02)
    assert r["contact_time"] == pytest.approx(m.tau_c, rel=0.02)


@pytest.mark.lammps
def test_binary_collision_at_production_step_matches_stored_values():
    """At dt = 0.06 tau_c the discretisation lowers epsilon to 0.223 and the contact time to
    0.962 tau_c (stored from the first measurement; documented in granflow.dem.collision)."""
    m = Material(k_n=1.0e4)
    r = binary_collision(m, v0=0.1)
    assert r["restitution"] == pytest.approx(0.2233, abs=0.002)
    assert r["contact_time"] / m.tau_c == pytest.approx(0.9622, abs=0.002)
    assert r["steps_in_contact"] == 16


@pytest.mark.parametrize("kwargs", [dict(k_n=-1), dict(restitution=1.2), dict(mu_p=-0.1),
                                    dict(d_min=1.3), dict(dt_over_tau_c=0.5)])
def test_material_refuses_bad_values(kwargs):
    key = next(iter(kwargs))
    with pytest.raises(ValueError, match=key):
        Material(**kwargs)
