"""DEM-vs-solver comparisons in units of the DEM's uncertainty, on SYNTHETIC arrays."""

from __future__ import annotations

import numpy as np
import pytest
from datasets import PLANTED_Z_NOISY, PLANTED_Z_RESOLVED, uncertainty_arrays

from granflow.solver.metrics import uncertainty_comparison


def test_uncertainty_comparison_recovers_the_planted_z_scores():
    """Known answers: the planted z values give the counts, rms, bias and the fraction within
    2 SE; the relative L2 error is SE/|DEM| (0.1) times the rms z where |DEM| is constant."""
    got = uncertainty_comparison(*uncertainty_arrays())
    assert got["excluded"] == 2
    for region, planted in (("resolved", PLANTED_Z_RESOLVED), ("noise_dominated", PLANTED_Z_NOISY)):
        z = np.array(planted)
        assert got[region]["points"] == z.size
        assert got[region]["rms_z"] == pytest.approx(np.sqrt(np.mean(z**2)), rel=1e-12)
        assert got[region]["mean_z"] == pytest.approx(np.mean(z), abs=1e-12)
        assert got[region]["within_2se"] == np.mean(np.abs(z) <= 2.0)
    assert got["resolved"]["within_2se"] == 0.75
    assert got["resolved"]["rel_l2"] == pytest.approx(0.1 * np.sqrt(23.75 / 8), rel=1e-12)


def test_uncertainty_comparison_against_plain_numpy():
    """Random fields: every number equals a direct numpy computation of the same definitions."""
    rng = np.random.default_rng(8)
    dem = rng.normal(0.0, 1.0, (12, 30))
    se = rng.uniform(0.01, 0.6, dem.shape)
    sol = dem + rng.normal(0.0, 1.5, dem.shape) * se
    got = uncertainty_comparison(sol, dem, se, noise_ratio=0.3)
    noisy = se > 0.3 * np.abs(dem)
    for region, mask in (("resolved", ~noisy), ("noise_dominated", noisy)):
        z = ((sol - dem) / se)[mask]
        ref = np.linalg.norm((sol - dem)[mask]) / np.linalg.norm(dem[mask])
        assert got[region]["points"] == mask.sum()
        assert got[region]["rms_z"] == pytest.approx(np.sqrt(np.mean(z**2)))
        assert got[region]["within_2se"] == pytest.approx(np.mean(np.abs(z) <= 2))
        assert got[region]["rel_l2"] == pytest.approx(ref)


def test_uncertainty_comparison_of_an_empty_region_is_nan():
    """Every point resolved: the noise-dominated region has no point and NaN statistics."""
    dem = np.full((3, 3), 5.0)
    got = uncertainty_comparison(dem + 0.1, dem, np.full((3, 3), 0.1))
    assert got["noise_dominated"]["points"] == 0
    assert np.isnan(got["noise_dominated"]["rms_z"])
    assert got["resolved"]["within_2se"] == 1.0


def test_gaussian_smooth_leaves_a_plane_unchanged_away_from_the_edges():
    """A polynomial of degree one is unchanged wherever the kernel (4 widths) fits the grid;
    a constant is unchanged everywhere, at the truncated edges and beside missing points too."""
    from granflow.solver.metrics import gaussian_smooth

    y, z = np.arange(0.0, 12.01, 0.25), np.arange(3.0, 15.01, 0.5)
    Y, Z = np.meshgrid(y, z, indexing="ij")
    plane = 2.0 - 0.7 * Y + 1.3 * Z
    got = gaussian_smooth(plane, (0.25, 0.5), width=1.0)
    inner = (Y >= y[0] + 4) & (Y <= y[-1] - 4) & (Z >= z[0] + 4) & (Z <= z[-1] - 4)
    assert inner.sum() > 50
    np.testing.assert_allclose(got[inner], plane[inner], rtol=0, atol=1e-10)
    assert np.max(np.abs(got[~inner] - plane[~inner])) > 0.1  # the truncated kernel is biased
    const = np.full(Y.shape, 3.5)
    const[10:13, 5] = np.nan
    smooth = gaussian_smooth(const, (0.25, 0.5), width=1.0)
    assert np.all(np.isnan(smooth[10:13, 5]))
    np.testing.assert_allclose(smooth[np.isfinite(const)], 3.5, rtol=1e-12)


def test_gaussian_smooth_widens_a_gaussian_blob_in_quadrature():
    """A Gaussian of widths (s_y, s_z) smoothed with width s has widths sqrt(s_y^2 + s^2) and
    sqrt(s_z^2 + s^2) (second moments about its centre), on a grid of unequal spacings."""
    from granflow.solver.metrics import gaussian_smooth

    y, z = np.arange(-10.0, 10.001, 0.1), np.arange(-12.0, 12.001, 0.2)
    Y, Z = np.meshgrid(y, z, indexing="ij")
    sy, sz, s = 1.5, 0.8, 1.0
    blob = np.exp(-0.5 * ((Y - 0.3) / sy) ** 2 - 0.5 * ((Z + 1.0) / sz) ** 2)
    got = gaussian_smooth(blob, (0.1, 0.2), width=s)
    w = got / got.sum()
    my, mz = (w * Y).sum(), (w * Z).sum()
    assert my == pytest.approx(0.3, abs=1e-4) and mz == pytest.approx(-1.0, abs=1e-4)
    assert np.sqrt((w * (Y - my) ** 2).sum()) == pytest.approx(np.hypot(sy, s), rel=2e-3)
    assert np.sqrt((w * (Z - mz) ** 2).sum()) == pytest.approx(np.hypot(sz, s), rel=2e-3)


def _vortex_fields(y, z):
    """rho and v_z of the analytic streamfunction psi = 0.02 sin(pi y / 10) sin(pi (z - 4) / 16)
    (extremum 0.02 at y = 5, z = 12), with rho v_z = d psi / dy and a density growing with z."""
    Y, Z = np.meshgrid(y, z, indexing="ij")
    rho = 0.5 + 0.01 * Z
    flux = 0.02 * np.pi / 10.0 * np.cos(np.pi * Y / 10.0) * np.sin(np.pi * (Z - 4.0) / 16.0)
    return rho, flux / rho


@pytest.mark.parametrize("layout", ["cells", "points"])
def test_vortex_measure_converges_to_the_analytic_extremum(layout):
    """Against the analytic streamfunction: the extremum converges at second order (the error
    falls about 4 times per halving of the spacing) on cell centres (midpoint rule) and on grid
    points from y = 0 (trapezoidal rule); the centre lies within half a spacing of (5, 12)."""
    from granflow.solver.metrics import vortex_measure

    errors = []
    for n in (10, 20, 40):
        h = 10.0 / n
        y = (np.arange(n) + 0.5) * h if layout == "cells" else np.arange(n + 1) * h
        z = 4.0 + (np.arange(2 * n) + 0.5) * (16.0 / (2 * n))
        got = vortex_measure(*_vortex_fields(y, z), y, z)
        assert abs(got["y"] - 5.0) <= h / 2 + 1e-12
        assert abs(got["z"] - 12.0) <= 8.0 / (2 * n) + 1e-12
        errors.append(abs(got["psi_extremum"] - 0.02 * np.sin(np.pi * got["y"] / 10.0)
                          * np.sin(np.pi * (got["z"] - 4.0) / 16.0)))
    assert errors[-1] < 1e-3 * 0.02
    assert errors[0] / errors[1] > 3.5 and errors[1] / errors[2] > 3.5


def test_streamfunction_under_a_free_surface_follows_the_mapped_cells():
    """SYNTHETIC mapped cells under h(y) = 20 + cos(pi y / 10) (z_min = 0): the fields of the
    analytic psi = sin(pi y / 10) z^2 (h - z) / h^3, zero on the mirror plane and on the surface,
    with rho v_y = -d psi/dz and rho v_z = d psi/dy (numpy central differences of psi).  The
    integration along the cell rows with their slope matches psi at the cells at second order;
    the rectangle's integration (no slope) does not converge to it."""
    from granflow.solver.metrics import streamfunction

    def psi(Y, Z):
        h = 20.0 + np.cos(np.pi * Y / 10.0)
        return np.sin(np.pi * Y / 10.0) * Z**2 * (h - Z) / h**3

    mapped, rectangle = [], []
    for n in (20, 40, 80):
        hy = 10.0 / n
        y = (np.arange(n) + 0.5) * hy
        zeta = (np.arange(2 * n) + 0.5) / (2 * n)  # fraction of the depth
        Y = np.broadcast_to(y[:, None], (n, 2 * n))
        Z = zeta[None, :] * (20.0 + np.cos(np.pi * y / 10.0))[:, None]
        rho, eps = 0.5 + 0.01 * Z, 1e-6
        vz = (psi(Y + eps, Z) - psi(Y - eps, Z)) / (2 * eps) / rho
        vy = -(psi(Y, Z + eps) - psi(Y, Z - eps)) / (2 * eps) / rho
        exact = psi(Y, Z)
        slope = np.gradient(Z, hy, axis=0, edge_order=2)
        got = streamfunction(rho, vz, hy, vy=vy, slope=slope)
        mapped.append(np.max(np.abs(got - exact)) / np.max(np.abs(exact)))
        rectangle.append(np.max(np.abs(streamfunction(rho, vz, hy) - exact))
                         / np.max(np.abs(exact)))
    assert mapped[-1] < 1e-3
    assert mapped[0] / mapped[1] > 3.5 and mapped[1] / mapped[2] > 3.5
    assert min(rectangle) > 20 * mapped[0]
