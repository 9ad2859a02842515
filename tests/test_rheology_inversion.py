"""Eq. 15 and the general projection: exact round trips, where orthogonality fails, N1 and N2."""

import numpy as np
import pytest
import xarray as xr
from datasets import PLANTED, synthetic_run

from granflow.rheology.inversion import basis_tensors, planar_inversion, project_stress
from granflow.rheology.labelled import invert_general, invert_planar, normal_stresses
from granflow.rheology.model import second_order_stress
from granflow.rheology.parameters import from_calibration


def ddot(A, B):
    return np.einsum("...ij,...ij->...", A, B)


@pytest.fixture
def mus(rng):
    n = 200
    return (rng.uniform(0.05, 0.7, n), rng.uniform(0.0, 0.3, n), rng.uniform(-0.05, 0.05, n),
            rng.uniform(0.2, 5.0, n))


def test_planar_round_trip_is_exact(rng, mus):
    mu1, mu2, mu3, P = mus
    L = np.zeros((len(P), 3, 3))
    L[:, 0, 2] = rng.choice([-1, 1], len(P)) * 10 ** rng.uniform(-5, 0, len(P))
    s = second_order_stress(L, P, mu1, mu2, mu3)
    P_meas = -np.trace(s, axis1=1, axis2=2) / 3
    got = planar_inversion(s[:, 0, 0], s[:, 1, 1], s[:, 2, 2], s[:, 0, 2], P_meas)
    for g, want in zip(got, (mu1, mu2, mu3)):
        np.testing.assert_allclose(g, want, rtol=1e-11, atol=1e-13)
    # the general projection reduces to Eq. 15 in planar shear, where the basis is orthogonal
    p1, p2, p3, _, cos12, residual = project_stress(s, L)
    np.testing.assert_allclose(np.stack([p1, p2, p3]), np.stack(got), rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(cos12, 0, atol=1e-12)
    np.testing.assert_allclose(residual, 0, atol=1e-12)


def test_general_projection_round_trip(rng, mus):
    """Several non-zero gradient components (random L): B1 and B2 are not orthogonal, yet the
    Gram solve recovers mu1, mu2, mu3 exactly; the plain projections s:B_k/|B_k|^2 do not."""
    mu1, mu2, mu3, P = mus
    L = rng.standard_normal((len(P), 3, 3))
    s = second_order_stress(L, P, mu1, mu2, mu3)
    g1, g2, g3, P_meas, cos12, residual = project_stress(s, L)
    np.testing.assert_allclose(P_meas, P, rtol=1e-12)
    for g, want in zip((g1, g2, g3), (mu1, mu2, mu3)):
        np.testing.assert_allclose(g, want, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(residual, 0, atol=1e-10)
    assert np.median(np.abs(cos12)) > 0.1
    B = basis_tensors(L)
    plain1 = ddot(s + P[:, None, None] * np.eye(3), B[:, 0]) / (P * ddot(B[:, 0], B[:, 0]))
    np.testing.assert_allclose(plain1 - mu1, mu2 * ddot(B[:, 0], B[:, 1]) / ddot(B[:, 0], B[:, 0]),
                               rtol=1e-8, atol=1e-12)


def test_orthogonality_of_the_basis(rng):
    """1 and B3 are orthogonal to everything for any L; B1 . B2 = 0 iff det D' = 0 (isochoric)."""
    L = rng.standard_normal((500, 3, 3))
    L -= np.trace(L, axis1=1, axis2=2)[:, None, None] / 3 * np.eye(3)
    B = basis_tensors(L)
    norms = np.sqrt(ddot(B, B))
    for k in range(3):
        np.testing.assert_allclose(np.trace(B[:, k], axis1=1, axis2=2), 0, atol=1e-12)
    for k in (0, 1):
        np.testing.assert_allclose(ddot(B[:, k], B[:, 2]) / (norms[:, k] * norms[:, 2]), 0,
                                   atol=1e-12)
    Dp = 0.5 * (L + np.swapaxes(L, 1, 2))
    gdot = np.sqrt(2 * ddot(Dp, Dp))
    np.testing.assert_allclose(ddot(B[:, 0], B[:, 1]), -24 * np.linalg.det(Dp) / gdot**3,
                               rtol=1e-9, atol=1e-12)


def test_degenerate_bases_give_nan():
    """Uniaxial extension: B2 is parallel to B1 and W = 0, so nothing can be separated;
    pure shear: W = 0, so mu3 alone is undetermined."""
    s = second_order_stress(np.diag([2.0, -1.0, -1.0]), 1.0, 0.4, 0.1, 0.02)
    mu1, mu2, mu3, _, cos12, _ = project_stress(s, np.diag([2.0, -1.0, -1.0]))
    assert np.isnan(mu1) and np.isnan(mu2) and np.isnan(mu3)
    np.testing.assert_allclose(abs(cos12), 1, rtol=1e-12)
    L = np.diag([0.5, 0.0, -0.5])
    mu1, mu2, mu3, *_ = project_stress(second_order_stress(L, 1.0, 0.4, 0.1, 0.02), L)
    np.testing.assert_allclose([mu1, mu2], [0.4, 0.1], rtol=1e-12)
    assert np.isnan(mu3)


def test_residual_measures_stress_outside_the_model(rng):
    L = np.zeros((3, 3))
    L[0, 2] = 1.0
    s = second_order_stress(L, 1.0, 0.4, 0.1, 0.0)
    s[0, 1] = s[1, 0] = 0.05  # sigma_xy cannot come from a v_x(z) flow in Eq. 5
    *_, residual = project_stress(s, L)
    assert residual > 0.05


def test_xarray_inversion_and_normal_stresses_recover_planted():
    ds = synthetic_run("shear_gravity", (-4, -0.5), 2.0, n_z=30)
    mu = invert_planar(ds)
    want = PLANTED.mu(ds["I"].values, ds["Theta"].values)
    for k, w in enumerate(want, start=1):
        np.testing.assert_allclose(mu[f"mu{k}"], w, rtol=1e-10, atol=1e-14)
        assert mu[f"mu{k}"].attrs["units"] == "1" and "long_name" in mu[f"mu{k}"].attrs
    gen = invert_general(ds)
    np.testing.assert_allclose(gen["mu2"], want[1], rtol=1e-9)
    ns = normal_stresses(ds)
    P = ds["P"]
    np.testing.assert_allclose(ns["N1"], 4 * want[2] * P, rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(ns["N2"], -(want[1] + 2 * want[2]) * P, rtol=1e-9)
    np.testing.assert_allclose(ns["N1_plus_N2"], ds["sigma_xx"] - ds["sigma_yy"], rtol=1e-12)
    np.testing.assert_allclose(ns["N1_minus_N2"], ns["N1"] - ns["N2"], rtol=1e-12)
    np.testing.assert_allclose(ns["sigma_yy_over_sigma_zz"], ds["sigma_yy"] / ds["sigma_zz"])
    assert all(v.attrs["units"] == "1" for v in ns.data_vars.values())


def test_parameter_functions_from_calibration_dataset():
    def terms(f, k):
        return {f"f{k}_coefficient": (f"f{k}_term", list(f.coefficients)),
                f"f{k}_exponent": (f"f{k}_term", list(f.exponents))}

    data = {**terms(PLANTED.f1, 1), **terms(PLANTED.f2, 2), **terms(PLANTED.f3, 3),
            "p1": PLANTED.p1, "p2": PLANTED.p2}
    params = from_calibration(xr.Dataset(data), name=PLANTED.name)
    assert params == PLANTED
    I, Th = np.array([1e-3, 0.1]), np.array([1e-3, 0.05])
    np.testing.assert_allclose(np.stack(params.mu(I, Th)), np.stack(PLANTED.mu(I, Th)))


def test_projection_is_frame_independent(rng, mus):
    """The coefficients are scalars: rotating stress and velocity gradient together leaves them."""
    mu1, mu2, mu3, P = mus
    L = rng.standard_normal((len(P), 3, 3))
    s = second_order_stress(L, P, mu1, mu2, mu3)
    Q = np.linalg.qr(rng.standard_normal((len(P), 3, 3)))[0]  # rotations and reflections
    Qt = np.swapaxes(Q, 1, 2)
    got = project_stress(Q @ s @ Qt, Q @ L @ Qt)
    ref = project_stress(s, L)
    for g, r in zip(got, ref):
        np.testing.assert_allclose(g, r, rtol=1e-8, atol=1e-10)
