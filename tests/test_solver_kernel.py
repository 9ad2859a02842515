"""The solver's component-wise Eq. 5 kernel against granflow.rheology.second_order_stress."""

import numpy as np
import pytest

from granflow.rheology.model import second_order_stress, strain_rate_parts
from granflow.solver.kernel import SYM, deviatoric_stress, strain_parts

IDX = {"x": 0, "y": 1, "z": 2}


@pytest.mark.parametrize("reg", [0.0, 0.1])
def test_kernel_matches_second_order_stress(rng, reg):
    L = rng.normal(size=(200, 3, 3))
    P = rng.random(200) + 0.5
    mu = rng.normal(size=(3, 200))
    ref = second_order_stress(L, P, *mu, gdot_reg=reg)
    comps = [[L[:, i, j] for j in range(3)] for i in range(3)]
    D, Dp, W, gdot = strain_parts(comps, reg)
    assert np.allclose(gdot, strain_rate_parts(L, reg)[2], rtol=1e-14)
    a = 2.0 / gdot
    s = deviatoric_stress(D, Dp, W, mu[0] * P * a, mu[1] * P * a**2, mu[2] * P * a**2)
    for name in SYM:
        i, j = IDX[name[0]], IDX[name[1]]
        assert np.allclose(s[name] - (P if i == j else 0.0), ref[:, i, j], rtol=1e-12, atol=1e-12)


def test_kernel_with_vanishing_x_derivatives(rng):
    """The solver passes L_ix = 0 as scalars; the result must equal the full evaluation."""
    L = rng.normal(size=(50, 3, 3))
    L[:, :, 0] = 0.0
    P = np.ones(50)
    ref = second_order_stress(L, P, 0.4, 0.1, -0.05, gdot_reg=1e-3)
    comps = [[0.0 if j == 0 else L[:, i, j] for j in range(3)] for i in range(3)]
    D, Dp, W, gdot = strain_parts(comps, 1e-3)
    s = deviatoric_stress(D, Dp, W, 0.8 / gdot, 0.4 / gdot**2, -0.2 / gdot**2)
    for name in SYM:
        i, j = IDX[name[0]], IDX[name[1]]
        assert np.allclose(s[name] - (1.0 if i == j else 0.0), ref[:, i, j], atol=1e-12)
