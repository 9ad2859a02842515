"""Eq. 5: the simple-shear identities of Eq. 14, objectivity, the xarray layer."""

import numpy as np
import pytest
import xarray as xr
from datasets import PLANTED, synthetic_run

from granflow.rheology.labelled import model_stress
from granflow.rheology.model import second_order_stress, shear_rate, strain_rate_parts


def random_rotation(rng, shape=()):
    Q, R = np.linalg.qr(rng.standard_normal(shape + (3, 3)))
    Q = Q * np.sign(np.diagonal(R, axis1=-2, axis2=-1))[..., None, :]
    return Q * np.sign(np.linalg.det(Q))[..., None, None]


def spin(w):
    """Antisymmetric tensor of the axial vector w, ``Omega_ij = -eps_ijk w_k``."""
    wx, wy, wz = np.moveaxis(np.asarray(w, dtype=float), -1, 0)
    zero = np.zeros_like(wx)
    return np.stack([np.stack([zero, -wz, wy], -1), np.stack([wz, zero, -wx], -1),
                     np.stack([-wy, wx, zero], -1)], -2)


@pytest.mark.parametrize("reg", [0.0, 0.3])
def test_shear_rate_equals_the_tensor_formula(rng, reg):
    """Component by component against sqrt(2 D':D' + reg^2) with the deviator built as a tensor
    (plain numpy), on gradients with a trace and in any memory layout; and in simple shear
    gdot = |dv_x/dz|."""
    L = rng.normal(size=(4, 5, 3, 3))
    D = 0.5 * (L + np.swapaxes(L, -1, -2))
    Dp = D - np.trace(D, axis1=-2, axis2=-1)[..., None, None] / 3 * np.eye(3)
    expected = np.sqrt(2 * np.einsum("...ij,...ij->...", Dp, Dp) + reg**2)
    np.testing.assert_allclose(shear_rate(L, reg), expected, rtol=1e-14)
    np.testing.assert_allclose(shear_rate(np.asfortranarray(L), reg), expected, rtol=1e-14)
    shear = np.zeros((3, 3, 3))
    shear[:, 0, 2] = [-2.0, 0.5, 1e-3]
    np.testing.assert_allclose(shear_rate(shear), [2.0, 0.5, 1e-3], rtol=1e-15)


@pytest.fixture
def coefficients(rng):
    n = 50
    return (rng.uniform(0.1, 0.6, n), rng.uniform(0.0, 0.3, n), rng.uniform(-0.05, 0.05, n),
            rng.uniform(0.5, 3.0, n))


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_simple_shear_identities_eq14(rng, coefficients, sign):
    mu1, mu2, mu3, P = coefficients
    L = np.zeros((len(P), 3, 3))
    L[:, 0, 2] = sign * rng.uniform(1e-4, 2.0, len(P))  # v_x(z): L_xz = dv_x/dz
    s = second_order_stress(L, P, mu1, mu2, mu3)
    np.testing.assert_allclose(s[:, 0, 2], sign * mu1 * P, rtol=1e-12)
    np.testing.assert_allclose(s[:, 2, 0], s[:, 0, 2], rtol=1e-12)
    np.testing.assert_allclose(s[:, 0, 0] - s[:, 2, 2], 4 * mu3 * P, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(s[:, 2, 2] - s[:, 1, 1], -(mu2 + 2 * mu3) * P, rtol=1e-10,
                               atol=1e-14)
    np.testing.assert_allclose(s[:, 1, 1], -(1 - 2 * mu2 / 3) * P, rtol=1e-12)
    np.testing.assert_allclose(-np.trace(s, axis1=1, axis2=2) / 3, P, rtol=1e-12)
    assert np.all(s[:, 0, 1] == 0) and np.all(s[:, 1, 2] == 0)
    _, _, gdot = strain_rate_parts(L)
    np.testing.assert_allclose(gdot, np.abs(L[:, 0, 2]), rtol=1e-12)


def test_frame_rotation_rotates_stress(rng, coefficients):
    mu1, mu2, mu3, P = coefficients
    L = rng.standard_normal((len(P), 3, 3))
    Q = random_rotation(rng, (len(P),))
    Qt = np.swapaxes(Q, -1, -2)
    rotated = second_order_stress(Q @ L @ Qt, P, mu1, mu2, mu3)
    np.testing.assert_allclose(rotated, Q @ second_order_stress(L, P, mu1, mu2, mu3) @ Qt,
                               rtol=1e-10, atol=1e-12)


def test_superposed_rigid_rotation_acts_only_through_mu3(rng, coefficients):
    """L -> L + Omega leaves D and gdot alone and adds Omega to W, so the stress changes by
    exactly -mu3 P (2/gdot)^2 (D Omega - Omega D): the steady-state form of Eq. 5 (A2 with the
    material derivative of D dropped) is not indifferent to a superposed rotation, and the
    mu1 and mu2 terms are."""
    mu1, mu2, mu3, P = coefficients
    L = rng.standard_normal((len(P), 3, 3))
    Om = spin(rng.standard_normal((len(P), 3)))
    D, _, gdot = strain_rate_parts(L)
    change = second_order_stress(L + Om, P, mu1, mu2, mu3) - second_order_stress(L, P, mu1, mu2, mu3)
    expected = -(mu3 * P * (2 / gdot) ** 2)[:, None, None] * (D @ Om - Om @ D)
    np.testing.assert_allclose(change, expected, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(second_order_stress(L + Om, P, mu1, mu2, 0.0),
                               second_order_stress(L, P, mu1, mu2, 0.0), rtol=1e-12, atol=1e-12)


def test_rotation_about_vorticity_axis_scales_n1():
    """Simple shear plus a rigid spin w about y: W_xz = s/2 + w, so N1 = 4 mu3 P (1 + 2w/s) and
    N2 = -(mu2 + 2 mu3 (1 + 2w/s)) P; w = -s/2 is pure shear, with no N1 at all."""
    s, P, mu1, mu2, mu3 = 0.3, 1.5, 0.4, 0.1, -0.02
    for w in (-0.15, 0.1, 0.45):
        L = np.zeros((3, 3))
        L[0, 2], L[2, 0] = s + w, -w
        sig = second_order_stress(L, P, mu1, mu2, mu3)
        factor = 1 + 2 * w / s
        np.testing.assert_allclose(sig[0, 0] - sig[2, 2], 4 * mu3 * P * factor, atol=1e-14)
        np.testing.assert_allclose(sig[2, 2] - sig[1, 1], -(mu2 + 2 * mu3 * factor) * P, atol=1e-14)
        np.testing.assert_allclose(sig[0, 2], mu1 * P, rtol=1e-12)


def test_spin_commuting_with_d_changes_nothing():
    """A spin about the axis of an axisymmetric D commutes with D: no change even with mu3."""
    L = np.diag([0.2, 0.2, -0.4])
    base = second_order_stress(L, 1.0, 0.4, 0.1, -0.05)
    np.testing.assert_allclose(second_order_stress(L + spin([0, 0, 0.7]), 1.0, 0.4, 0.1, -0.05),
                               base, atol=1e-14)


def test_xarray_layer_matches_arrays_and_stays_lazy():
    ds = synthetic_run("simple_shear", (-3, -1), 1.0, n_z=20)
    out = model_stress(ds.chunk(z=5), PLANTED)
    assert out["sigma_xz"].chunks is not None
    L = np.zeros((20, 3, 3))
    L[:, 0, 2] = ds["L_xz"].values
    ref = second_order_stress(L, ds["P"].values, *PLANTED.mu(ds["I"].values, ds["Theta"].values))
    out = out.compute()
    for c, (i, j) in {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xz": (0, 2)}.items():
        np.testing.assert_allclose(out[f"sigma_{c}"], ref[:, i, j], rtol=1e-12)
        assert out[f"sigma_{c}"].attrs["units"] == "1"
    assert isinstance(out, xr.Dataset) and out.attrs["parameter_functions"] == PLANTED.name
