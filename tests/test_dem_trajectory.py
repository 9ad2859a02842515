"""The per-particle antisymmetric contact stress from torques (granflow.dem.trajectory), against
the tensor built directly from contact branch vectors and forces (plain numpy)."""

import numpy as np

from granflow.dem.trajectory import ANTISYMMETRIC_COMPONENTS

AXIS = {"x": 0, "y": 1, "z": 2}


def test_torque_gives_the_antisymmetric_part_of_sum_r_f():
    rng = np.random.default_rng(0)
    r_c = rng.normal(size=(5, 3))           # centre -> contact vectors of five contacts
    f_c = rng.normal(size=(5, 3))           # forces on the particle at the contacts
    volume = 0.7
    sigma = np.einsum("ca,cb->ab", r_c, f_c) / volume      # sigma_i = (1/V) sum_c r_c (x) f_c
    tau = np.cross(r_c, f_c).sum(axis=0)                   # what LAMMPS accumulates as torque
    for comp, (k, sign) in ANTISYMMETRIC_COMPONENTS.items():
        a, b = AXIS[comp[0]], AXIS[comp[1]]
        expected = 0.5 * (sigma[a, b] - sigma[b, a])
        assert np.isclose(sign * tau[k] / (2.0 * volume), expected, rtol=1e-12)
