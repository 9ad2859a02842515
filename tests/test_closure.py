"""Theta closures (issue #18): measured terms against plain numpy, regressions recover planted
coefficients from synthetic profiles, forward solves against analytic or planted solutions."""

import dataclasses

import numpy as np
import pytest
import xarray as xr

from granflow.closure import (
    CANDIDATES,
    EnergyClosure,
    PackingLaw,
    Profile,
    evaluate,
    fit_energy,
    fit_fluidity,
    fit_packing,
    flux_divergence,
    local_temperature,
    planar_profile,
    solve_energy,
    solve_fluidity,
)
from granflow.closure.fluidity import fit_fluctuation_link, fit_local_law

PLANTED = EnergyClosure(a=(4.0, -0.7, -3.0), b=(1.0, -0.3))


def synthetic_profile(name, geometry, T, P, phi, closure=PLANTED, step=1, h=0.25, I=None):
    """A Profile (synthetic, not DEM) whose shear work closes ``closure``'s balance exactly at
    the given T on the stencil ``step`` (the 3-point stencil where that one does not reach, the
    work 0 on the end planes); SE 2 % of Theta, mu from mu = 0.36 + 0.6 I."""
    n = T.size
    z = h * np.arange(n)
    k = closure.conductivity(T, P)
    div = flux_divergence(k, T, h, step)
    div = np.where(np.isnan(div), flux_divergence(k, T, h, 1), div)
    work = np.nan_to_num(closure.dissipation(T, P, phi) - div)
    Theta = T / P
    I = np.full(n, 0.05) if I is None else I
    return Profile(name=name, geometry=geometry, z=z, T=T, T_se=0.02 * T, Theta=Theta,
                   Theta_se=0.02 * Theta, phi=phi, phi_se=np.full(n, 0.003), P=P, work=work,
                   gdot=I * np.sqrt(P), gdot_se=0.01 * I * np.sqrt(P), I=I,
                   mu=0.36 + 0.6 * I, valid=np.ones(n, bool))


def planted_runs(step=1):
    """Three synthetic runs in three geometries, Theta and phi varying independently."""
    z = 0.25 * np.arange(60)
    runs = []
    for i, (T0, ell, P0, dphi) in enumerate([(1e-2, 4.0, 1.0, 0.01), (3e-3, 2.5, 5.0, -0.02),
                                             (5e-2, 6.0, 2.0, 0.0)]):
        T = T0 * (np.exp(-z / ell) + 0.05 * np.cos(z / 3.0) + 0.1)
        P = P0 * (1 + 0.02 * z)
        phi = 0.6 + dphi + 0.01 * np.sin(z / 2.0)
        runs.append(synthetic_profile(f"run{i}", f"geo{i}", T, P, phi, step=step))
    return runs


def test_flux_divergence_matches_plain_numpy_and_is_exact_for_quadratics():
    h, z = 0.25, 0.25 * np.arange(40)
    T, k = z**2, 1.0 + z
    for step in (1, 4):
        got = flux_divergence(k, T, h, step)
        np.testing.assert_allclose(got[step:-step], (2 + 4 * z)[step:-step], rtol=1e-12)
        assert np.isnan(got[:step]).all() and np.isnan(got[-step:]).all()
    rng = np.random.default_rng(0)
    T, k = rng.random(30), rng.random(30)
    H = 3 * h
    ref = np.array([((k[i + 3] + k[i]) / 2 * (T[i + 3] - T[i]) / H
                     - (k[i] + k[i - 3]) / 2 * (T[i] - T[i - 3]) / H) / H for i in range(3, 27)])
    np.testing.assert_allclose(flux_divergence(k, T, h, 3)[3:27], ref, rtol=1e-12)


def test_energy_regression_recovers_planted_coefficients():
    fitted = fit_energy(planted_runs(step=4), step=4)
    np.testing.assert_allclose(fitted.a, PLANTED.a, atol=1e-5)
    np.testing.assert_allclose(fitted.b, PLANTED.b, atol=1e-5)


def test_energy_forward_solve_recovers_the_planted_profile():
    for p in planted_runs(step=1):
        np.testing.assert_allclose(solve_energy(PLANTED, p), p.T, rtol=1e-6)


def solved_runs():
    """Three synthetic runs whose T is :func:`solve_energy`'s for PLANTED on made-up work, P
    and phi (the end T given): the work decays into a creeping zone, Theta down to 3e-11."""
    z = 0.25 * np.arange(60)
    runs = []
    for i, (W0, ell, P0, dphi, T0) in enumerate([(1e-2, 3.0, 1.0, 0.01, 1e-3),
                                                 (3e-3, 2.0, 5.0, -0.02, 5e-3),
                                                 (5e-2, 6.0, 2.0, 0.0, 2e-2)]):
        P, phi = P0 * (1 + 0.02 * z), 0.6 + dphi + 0.01 * np.sin(z / 2.0)
        p = synthetic_profile(f"run{i}", f"geo{i}", T0 * np.exp(-z / 4), P, phi)
        p = dataclasses.replace(p, work=W0 * (np.exp(-z / ell) + 0.02 * np.cos(z) ** 2))
        T = solve_energy(PLANTED, p)
        runs.append(dataclasses.replace(p, T=T, T_se=0.02 * T, Theta=T / P,
                                        Theta_se=0.02 * T / P))
    return runs


def test_profile_fit_recovers_planted_coefficients_where_the_balance_fit_misses_them():
    """On solved profiles the balance fit (step-4 stencil against the step-1 solve) is off by
    up to 5.8 in ln T on the steep creeping planes; the profile fit started there finds the
    planted coefficients (to 1e-12 here; asserted to 1e-8) and T."""
    runs = solved_runs()
    balance, profile = fit_energy(runs), fit_energy(runs, objective="profile")
    np.testing.assert_allclose(profile.a + profile.b, PLANTED.a + PLANTED.b, atol=1e-8)
    for p in runs:
        np.testing.assert_allclose(solve_energy(profile, p), p.T, rtol=1e-8)
    assert max(np.max(np.abs(np.log(solve_energy(balance, p) / p.T))) for p in runs) > 1.0


def test_profile_fit_names_bad_input():
    runs = solved_runs()
    with pytest.raises(ValueError, match="no training runs"):
        fit_energy([], objective="profile")
    with pytest.raises(ValueError, match="unknown objective 'output'"):
        fit_energy(runs, objective="output")
    with pytest.raises(ValueError, match="needs the flux"):
        fit_energy(runs, diffusion=False, objective="profile")
    # a run whose balance cannot be solved (no work on one plane): the error names it
    work = runs[1].work.copy()
    work[30] = np.nan
    broken = dataclasses.replace(runs[1], name="broken", work=work)
    with pytest.raises(RuntimeError, match="run 'broken': the energy balance did not converge"):
        fit_energy([runs[0], broken, runs[2]], objective="profile")


def test_energy_solve_needs_positive_end_temperatures():
    p = planted_runs()[0]
    with pytest.raises(RuntimeError, match="run 'run0': the end planes' T"):
        solve_energy(PLANTED, dataclasses.replace(p, T=np.r_[p.T[:-1], 0.0]))


def test_local_temperature_balances_work_and_dissipation():
    local = EnergyClosure(a=PLANTED.a)
    T = np.array([1e-4, 3e-3, 0.2])
    P, phi = np.array([1.0, 4.0, 0.5]), np.array([0.62, 0.58, 0.55])
    work = local.dissipation(T, P, phi)
    np.testing.assert_allclose(local_temperature(local, work, P, phi), T, rtol=1e-12)
    assert np.isnan(local_temperature(local, np.array([-1.0]), P[:1], phi[:1])).all()


def test_fluidity_solve_converges_to_the_analytic_profile_at_second_order():
    """Constant mu > mu_s and P: g = g_loc + C1 exp(z/xi) + C2 exp(-z/xi), xi = A/sqrt(mu-mu_s)."""
    mu_s, b, A, mu, P = 0.36, 0.6, 0.5, 0.4, 2.0
    xi, g_loc = A / np.sqrt(mu - mu_s), np.sqrt(P) * (mu - mu_s) / (b * mu)
    errors = []
    for n in (41, 81):
        z = np.linspace(0.0, 10.0, n)
        g_ends = np.array([3 * g_loc, 0.5 * g_loc])
        M = np.array([[1, 1], [np.exp(z[-1] / xi), np.exp(-z[-1] / xi)]])
        C = np.linalg.solve(M, g_ends - g_loc)
        exact = g_loc + C[0] * np.exp(z / xi) + C[1] * np.exp(-z / xi)
        gdot = exact * mu
        p = Profile(name="syn", geometry="g", z=z, T=np.ones(n), T_se=np.ones(n),
                    Theta=np.ones(n), Theta_se=np.ones(n), phi=np.full(n, 0.6),
                    phi_se=np.ones(n), P=np.full(n, P), work=np.ones(n), gdot=gdot,
                    gdot_se=0 * gdot, I=np.ones(n), mu=np.full(n, mu), valid=np.ones(n, bool))
        errors.append(np.max(np.abs(solve_fluidity(p, mu_s, b, A) - exact)))
    assert errors[1] < 1e-3 * g_loc
    assert 3.5 < errors[0] / errors[1] < 4.5


def test_fluidity_fits_recover_planted_local_law_and_link():
    z = 0.25 * np.arange(50)
    runs = []
    for i, I0 in enumerate((0.02, 0.1, 0.3)):
        I = I0 * (1 + 0.3 * np.sin(z))
        P = np.full(z.size, 1.0 + i)
        phi = 0.6 - 0.05 * I / 0.3 + 0.01 * np.cos(z)
        p = synthetic_profile(f"r{i}", f"geo{i}", np.ones(z.size), P, phi, I=I)
        g = p.gdot / p.mu
        c = (0.4, -20.0, -100.0)
        x = phi - 0.6
        T = (g / np.exp(c[0] + c[1] * x + c[2] * x**2)) ** 2
        runs.append(dataclasses.replace(p, T=T, Theta=T / P))
    np.testing.assert_allclose(fit_local_law(runs), (0.36, 0.6), atol=1e-12)
    np.testing.assert_allclose(fit_fluctuation_link(runs), c, rtol=1e-8)


def test_fluidity_fit_recovers_a_planted_nonlocal_amplitude():
    """g solved with A = 0.7 from raised end values: the scan finds A again."""
    z = 0.25 * np.arange(60)
    runs = []
    for i, I0 in enumerate((0.02, 0.1)):
        I = I0 * (1 + 0.5 * np.sin(z / 2))
        p = synthetic_profile(f"r{i}", f"geo{i}", np.ones(z.size), np.full(z.size, 2.0),
                              np.full(z.size, 0.6), I=I)
        p = dataclasses.replace(p, gdot=p.gdot * np.r_[3.0, np.ones(z.size - 2), 0.3])
        g = solve_fluidity(p, 0.36, 0.6, 0.7)
        runs.append(dataclasses.replace(p, gdot=g * p.mu, gdot_se=0 * g))
    assert fit_fluidity(runs).A == pytest.approx(0.7, abs=2e-3)


def test_packing_law_recovers_planted_parameters():
    runs = planted_runs()
    law = PackingLaw("I", 0.65, (0.2,), (0.4,))
    rng = np.random.default_rng(1)
    runs = [dataclasses.replace(p, I=I, phi=law(I=I))
            for p, I in ((p, 10 ** rng.uniform(-4, -0.5, p.z.size)) for p in runs)]
    fitted = fit_packing(runs, "I")
    assert fitted.c0 == pytest.approx(0.65, abs=1e-6)
    np.testing.assert_allclose(fitted.coefficients + fitted.exponents, (0.2, 0.4), rtol=1e-5)
    with pytest.raises(ValueError, match="unknown phi law 'I2'"):
        fit_packing(runs, "I2")


def test_evaluate_scores_the_planted_closure_as_exact_and_needs_two_geometries():
    runs = planted_runs(step=4)
    only_energy = {"energy": CANDIDATES["energy"]}
    rec = evaluate(runs, only_energy)
    pooled = [r for r in rec if r["run"] == "all"]
    assert {r["mode"] for r in pooled} == {"fit", "logo"} and len(pooled) == 6
    for r in pooled:
        # step-4 regression, step-1 forward solve: the stencils differ by O(h^2) only
        assert r["rms_log"] < 0.02, r
    with pytest.raises(ValueError, match="two geometries"):
        evaluate([dataclasses.replace(p, geometry="one") for p in runs], only_energy)


def test_planar_profile_reads_the_interior_and_names_missing_fields():
    n = 30
    z = 0.25 * np.arange(n)
    wall = (z < 1.0) | (z > 6.0)
    data = {v: ("z", np.full(n, 0.5)) for v in ("phi", "phi_se", "P", "T", "T_se", "Theta",
                                                  "Theta_se", "sigma_yz", "sigma_zz", "L_yz",
                                                  "L_zz", "gdot", "gdot_se", "I")}
    data |= {"sigma_xz": ("z", np.full(n, -0.2)), "L_xz": ("z", np.full(n, -0.4)),
             "mask_wall": ("z", wall), "valid": ("z", ~wall)}
    ds = xr.Dataset(data, coords={"z": z}, attrs={"geometry": "simple_shear"})
    p = planar_profile("syn", ds)
    np.testing.assert_array_equal(p.z, z[~wall])
    np.testing.assert_allclose(p.work, 0.08 + 2 * 0.25)
    np.testing.assert_allclose(p.mu, 0.4)
    assert p.geometry == "simple_shear"
    with pytest.raises(ValueError, match=r"lacks the fields \['L_xz'\]"):
        planar_profile("syn", ds.drop_vars("L_xz"))
