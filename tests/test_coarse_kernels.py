"""Deposit kernels against spheres placed by hand and against the np.bincount reference; the
compiled fields against plain numpy; the fused sums' plain-numpy path against the compiled
kernel, to the bit."""

import numpy as np
import pytest
from conftest import force_path

from granflow import _lazy
from granflow.coarse import kernels, plain, reference
from granflow.coarse.fields import ANTISYMMETRIC, TENSOR, FieldPlan

PAIRS = FieldPlan.from_request("T").pairs


def test_single_sphere_plane_cross_sections():
    z0, dz, nz, zi, r = 0.0, 0.1, 31, 1.33, 0.5
    sums = kernels.deposit_planes([[zi]], [r], np.array([[[2.0]]]), np.zeros((0, 2)), z0, dz, nz)
    zk = z0 + dz * np.arange(nz)
    expected = np.pi * np.clip(r**2 - (zi - zk) ** 2, 0, None)
    np.testing.assert_allclose(sums[0, 0], expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(sums[1, 0], 2 * r * expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(sums[2, 0], 2.0 * expected, rtol=1e-12, atol=1e-15)
    assert np.count_nonzero(expected) == 10


def test_single_sphere_line_chords():
    y0, dy, ny, z0, dz, nz = -1.0, 0.25, 9, 0.0, 0.25, 9
    yi, zi, r = 0.1, 1.05, 0.45
    sums = kernels.deposit_lines([[yi]], [[zi]], [r], np.zeros((0, 1, 1)), np.zeros((0, 2)),
                                 y0, dy, ny, z0, dz, nz)
    yk = (y0 + dy * np.arange(ny))[:, None]
    zk = (z0 + dz * np.arange(nz))[None, :]
    chord = 2 * np.sqrt(np.clip(r**2 - (yi - yk) ** 2 - (zi - zk) ** 2, 0, None))
    np.testing.assert_allclose(sums[0, 0], chord, rtol=1e-12, atol=1e-15)


def test_line_weights_use_the_minimum_image_in_y():
    # sphere near y = +20 of a box [-20, 20): the line at y = -20 is 0.1 away through the boundary
    sums = kernels.deposit_lines([[19.9]], [[5.0]], [0.5], np.zeros((0, 1, 1)), np.zeros((0, 2)),
                                 -20.0, 0.25, 3, 5.0, 0.25, 1, period_y=40.0)
    distance = np.array([0.1, 0.35, 0.6])
    expected = 2 * np.sqrt(np.clip(0.25 - distance**2, 0, None))
    np.testing.assert_allclose(sums[0, 0, :, 0], expected, rtol=1e-12)
    without = kernels.deposit_lines([[19.9]], [[5.0]], [0.5], np.zeros((0, 1, 1)),
                                    np.zeros((0, 2)), -20.0, 0.25, 3, 5.0, 0.25, 1)
    assert not without[0].any()


def test_two_spheres_on_one_plane_by_hand():
    # both spheres cut by z = 1: areas pi(0.25 - 0.01) and pi(0.36 - 0.04)
    z = np.array([[1.1, 0.8]])
    v = np.array([[1.0, -2.0], [0.5, 0.0], [0.0, 3.0]])[:, None, :]
    sums = kernels.deposit_planes(z, [0.5, 0.6], v, PAIRS, 1.0, 0.5, 1)[:, 0, 0]
    a = np.pi * np.array([0.24, 0.32])
    assert sums[0] == pytest.approx(a.sum(), rel=1e-12)
    assert sums[1] == pytest.approx(a @ [1.0, 1.2], rel=1e-12)
    np.testing.assert_allclose(sums[2:5], v[:, 0, :] @ a, rtol=1e-12)
    second = [v[i, 0] * v[j, 0] @ a for i, j in PAIRS]
    np.testing.assert_allclose(sums[5:], second, rtol=1e-12)


def test_zero_radius_particles_are_skipped():
    sums = kernels.deposit_planes([[1.0, 1.0]], [0.5, 0.0], np.ones((1, 1, 2)), np.zeros((0, 2)),
                                  0.0, 0.25, 9)
    single = kernels.deposit_planes([[1.0]], [0.5], np.ones((1, 1, 1)), np.zeros((0, 2)),
                                    0.0, 0.25, 9)
    np.testing.assert_array_equal(sums, single)


@pytest.mark.parametrize("geometry", ["planes", "lines"])
def test_fused_kernel_equals_bincount_reference(rng, geometry):
    n = 3000
    r = rng.uniform(0.4, 0.6, n)
    y, z = rng.uniform(-20, 20, n), rng.uniform(0, 30, n)
    cols = rng.normal(size=(9, n))
    if geometry == "planes":
        got = kernels.deposit_planes(z[None], r, cols[:, None], PAIRS, 0.1, 0.3, 90)[:, 0].T
        p, i, w = reference.plane_triples(z, r, 0.1, 0.3, 90)
        ref = reference.bincount_sums(p, i, w, 90, r, cols, PAIRS)
    else:
        got = kernels.deposit_lines(y[None], z[None], r, cols[:, None], PAIRS, -12, 0.25, 97,
                                    3, 0.25, 97, 40.0)[:, 0].reshape(-1, 97 * 97).T
        p, i, w = reference.line_triples(y, z, r, -12, 0.25, 97, 3, 0.25, 97, 40.0)
        ref = reference.bincount_sums(p, i, w, 97 * 97, r, cols, PAIRS)
    assert got.shape == ref.shape
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("fields", ["phi", "phi,v", "T", "sigma", "phi,v,T,sigma,sigma_a",
                                    "sigma_a"])
def test_finalize_equals_plain_numpy(fields):
    """The compiled fields of Eqs. 6-9 against the same formulas in plain numpy, where some grid
    points have no weight (NaN means, zero phi)."""
    plan = FieldPlan.from_request(fields)
    rng = np.random.default_rng(len(fields))
    sums = rng.normal(size=(3, plan.n_sums, 4, 5))
    sums[:, 0] = np.abs(sums[:, 0])
    sums[0, 0, 1, :2] = 0.0                      # two empty points in frame 0
    norm, rho_s = 2.5, 1.3
    w = sums[:, 0]
    inv = np.where(w > 0, 1 / np.where(w > 0, w, 1), np.nan)
    ncol = len(plan.columns)
    expected = {"phi": w / norm, "d_bar": sums[:, 1] * inv}
    for k, a in enumerate("xyz" if plan.velocity else ""):
        expected[f"v_{a}"] = sums[:, 2 + k] * inv
    for p, (a, b) in enumerate(plan.pairs):
        c = TENSOR[p]
        expected[f"T_{c}"] = sums[:, 2 + ncol + p] * inv - expected[f"v_{'xyz'[a]}"] * \
            expected[f"v_{'xyz'[b]}"]
        if plan.stress:
            expected[f"sigma_c_{c}"] = sums[:, 5 + p] / norm
            expected[f"sigma_k_{c}"] = -rho_s * expected["phi"] * expected[f"T_{c}"]
            expected[f"sigma_{c}"] = expected[f"sigma_c_{c}"] + expected[f"sigma_k_{c}"]
    for k, c in enumerate(ANTISYMMETRIC if plan.antisymmetric else ()):
        expected[f"sigma_a_{c}"] = sums[:, 2 + ncol - 3 + k] / norm
    assert set(expected) == set(plan.outputs)
    got = np.stack([plan.finalize(s, norm, rho_s) for s in sums])
    for k, name in enumerate(plan.outputs):
        np.testing.assert_allclose(got[:, k], expected[name], rtol=1e-14, atol=1e-15,
                                   err_msg=name)
    assert np.isnan(got[0, 1, 1, :2]).all() and (got[0, 0, 1, :2] == 0).all()
    with pytest.raises(ValueError, match="out must be"):   # the kernel never writes past it
        plan.finalize(sums[0], norm, rho_s, out=np.empty((len(plan.outputs) - 1, 4, 5)))


@pytest.mark.parametrize("geometry", ["planes", "lines"])
@pytest.mark.parametrize("fields", ["phi", "phi,v", "T", "phi,v,T,sigma,sigma_a"])
def test_field_sums_equal_deposit_finalize_accumulate(rng, geometry, fields, kernel_path):
    """The fused sums over frames of the finite fields (compiled, and on the plain-numpy path)
    equal depositing each frame, computing its fields and adding the finite ones (plain numpy),
    on grids wider than the particles so that some points are empty in some frames (NaN fields,
    counted out)."""
    plan = FieldPlan.from_request(fields)
    nf, n = 5, 400
    r = rng.uniform(0.4, 0.6, n)
    y, z = rng.uniform(-8, 8, (nf, n)), rng.uniform(2, 10, (nf, n))
    z[1, :] += 4.0                       # frame 1 leaves the lowest planes empty
    cols = rng.normal(size=(len(plan.columns), nf, n)).astype(np.float32)
    norm, rho_s = 3.0, 1.2
    request = {"layout": plan.layout, "norm": norm, "rho_s": rho_s}
    pieces = [(0, 2), (2, 2), (2, 5)]    # an empty piece too
    if geometry == "planes":
        grid = (0.5, 0.25, 48)
        # columns as a list of (frame, particle) arrays, read in place
        got = kernels.field_sums_planes(z, r, list(cols), plan.pairs, *grid, **request,
                                        pieces=pieces)
        sums = kernels.deposit_planes(z, r, cols, plan.pairs, *grid)
    else:
        grid = (-10.0, 0.5, 41, 0.5, 0.5, 24, 16.0)
        got = kernels.field_sums_lines(y, z, r, cols, plan.pairs, *grid, **request,
                                       pieces=pieces)
        sums = kernels.deposit_lines(y, z, r, cols, plan.pairs, *grid)
    fields_per_frame = np.stack([plan.finalize(sums[:, f], norm, rho_s) for f in range(nf)])
    finite = np.isfinite(fields_per_frame)
    assert not finite.all()              # the test covers empty points
    assert got.shape == (len(pieces), 2) + fields_per_frame.shape[1:]
    for (lo, hi), piece in zip(pieces, got):
        expected = np.where(finite, fields_per_frame, 0)[lo:hi].sum(0)
        np.testing.assert_allclose(piece[0], expected, rtol=1e-13,
                                   atol=1e-13 * np.abs(got[:, 0]).max())
        np.testing.assert_array_equal(piece[1], finite[lo:hi].sum(0))
    with pytest.raises(ValueError, match="pieces"):
        kernels.field_sums_planes(z, r, cols, plan.pairs, 0.5, 0.25, 48, **request,
                                  pieces=[(3, 6)])
    if len(cols):
        with pytest.raises(ValueError, match="columns have shapes"):
            kernels.field_sums_planes(z, r, [c[:-1] for c in cols], plan.pairs, 0.5, 0.25, 48,
                                      **request)


@pytest.mark.parametrize("geometry", ["planes", "lines", "lines-two-periods", "lines-open"])
@pytest.mark.parametrize("fields", ["phi", "T", "phi,v,T,sigma,sigma_a"])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_plain_path_is_bit_identical_to_the_compiled_kernel(rng, monkeypatch, geometry, fields,
                                                          dtype):
    """The fused sums in plain numpy (small inputs) equal the compiled kernel's to the bit:
    particles left out (r = 0), empty points and an empty piece, particles whose periodic images
    reach the grid on both sides of the box (and a grid two periods wide, where one particle
    reaches a line through two images), float32 and float64 particle data."""
    plan = FieldPlan.from_request(fields)
    nf, n = 9, 300
    r = rng.uniform(0.3, 0.7, n)
    r[::17] = 0.0
    y = rng.uniform(-8, 8, (nf, n)).astype(dtype)
    z = rng.uniform(1, 9, (nf, n)).astype(dtype)
    z[2] += 3.0
    cols = list(rng.normal(size=(len(plan.columns), nf, n)).astype(dtype))
    request = {"layout": plan.layout, "norm": 2.7, "rho_s": 1.3,
               "pieces": [(0, 3), (3, 3), (3, 8), (8, 9)]}
    if geometry == "planes":
        def run():
            return kernels.field_sums_planes(z, r, cols, plan.pairs, 0.3, 0.2, 60, **request)
    else:
        grid = {"lines": (-8.0, 0.4, 41, 0.5, 0.3, 34, 16.0),
                "lines-two-periods": (-8.0, 0.35, 93, 0.5, 0.3, 34, 16.0),
                "lines-open": (-9.0, 0.5, 37, 0.5, 0.3, 34, 0.0)}[geometry]

        def run():
            return kernels.field_sums_lines(y, z, r, cols, plan.pairs, *grid, **request)
    force_path(monkeypatch, "compiled")
    compiled = run()
    force_path(monkeypatch, "plain")
    numpy_sums = run()
    frames = np.diff(request["pieces"]).reshape((-1,) + (1,) * (compiled.ndim - 2))
    assert (compiled[:, 1] < frames).any()          # some points empty in some frames
    np.testing.assert_array_equal(numpy_sums, compiled)


def test_inputs_choose_the_plain_path_by_their_candidates(monkeypatch):
    """A fused input of at most PLAIN_CANDIDATES (frame, particle, grid point) candidates is
    computed in numpy, a larger one by the compiled kernel, and so is a small one once numba is
    started in this process."""
    monkeypatch.setattr(_lazy, "numba_started", lambda: False)
    called = []
    monkeypatch.setattr(plain, "field_sums", lambda *args: called.append(args[1].shape))
    plan = FieldPlan.from_request("phi")
    z, r = np.ones((4, 10)), np.full(10, 0.5)       # 5 planes 0.25 apart within 2 r
    assert plain.stencil(r, kernels._plane_grid(0.0, 0.25, 40)) == 5
    monkeypatch.setattr(kernels, "PLAIN_CANDIDATES", 4 * 10 * 5)
    kernels.field_sums_planes(z, r, [], plan.pairs, 0.0, 0.25, 40, plan.layout, 1.0, 1.0)
    assert called == [(4, 10)]
    monkeypatch.setattr(kernels, "PLAIN_CANDIDATES", 4 * 10 * 5 - 1)
    kernels.field_sums_planes(z, r, [], plan.pairs, 0.0, 0.25, 40, plan.layout, 1.0, 1.0)
    assert called == [(4, 10)]
    monkeypatch.setattr(kernels, "PLAIN_CANDIDATES", 2**62)
    monkeypatch.setattr(_lazy, "numba_started", lambda: True)
    kernels.field_sums_planes(z, r, [], plan.pairs, 0.0, 0.25, 40, plan.layout, 1.0, 1.0)
    assert called == [(4, 10)]
