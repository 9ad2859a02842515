"""Predictive chute mode (issue #18): the shear work against an analytic Couette value, the 2-d
energy balance against a manufactured solution at second order, the face interpolation."""

import numpy as np
import pytest

from granflow.closure import EnergyClosure
from granflow.closure.chute import (
    heat_flux_divergence,
    jacobian_pattern,
    on_faces,
    shear_work,
    solve_energy_2d,
    solve_predictive,
)
from granflow.solver.grid import Grid
from granflow.solver.model import make_law
from granflow.solver.problem import Problem, Staggered, gravity
from granflow.solver.surface import Mapping


def test_shear_work_of_a_newtonian_shear_flow_is_eta_gammadot_squared():
    grid = Grid(6, 10, 10.0, 2.0, 12.0)
    ones = Staggered.sample(grid, lambda Y, Z: np.ones_like(Y))
    prob = Problem(grid=grid, rho=ones, theta=ones, traction=np.zeros((3, grid.ny)),
                   gravity=gravity(0.5), law=make_law("newtonian", eta=0.7), gdot_reg=1e-9)
    Y, Z = grid.points("c")
    a = 0.3
    u = np.stack([a * (Z - grid.z_min), 0 * Y, 0 * Y, 2.0 + 0 * Y])
    # the last column of cells sees the side's odd ghost of v_x (v_x = 0 at y = y_max), which
    # this field does not satisfy
    np.testing.assert_allclose(shear_work(u, prob)[:-1], 0.7 * a**2, rtol=1e-9)


def _manufactured(n):
    """T^(m+1) = S = 2 + cos(pi y/Ly) cos(pi (z - z0)/H), P = 1, k = c T^m: zero flux on all
    sides, div(k grad T) = c/(m+1) lap S."""
    closure = EnergyClosure(a=(1.0, -0.5, 0.0), b=(0.5, -0.2))
    m, c = 0.5 - 0.2, np.exp(0.5)
    grid = Grid(n, 2 * n, 10.0, 0.0, 20.0)
    Y, Z = grid.points("c")
    S = 2 + np.cos(np.pi * Y / 10.0) * np.cos(np.pi * Z / 20.0)
    lap = -((np.pi / 10.0) ** 2 + (np.pi / 20.0) ** 2) * (S - 2)
    T = S ** (1 / (m + 1))
    P, phi = np.ones_like(T), np.full_like(T, 0.6)
    work = closure.dissipation(T, P, phi) - c / (m + 1) * lap
    return closure, grid, work, P, phi, T


def test_energy_2d_converges_at_second_order_to_a_manufactured_solution():
    errors = []
    for n in (8, 16):
        closure, grid, work, P, phi, T = _manufactured(n)
        got = solve_energy_2d(closure, grid, work, P, phi, np.full_like(T, 1.0))
        errors.append(np.max(np.abs(got / T - 1)))
    assert errors[1] < 2e-3
    assert 3.3 < errors[0] / errors[1] < 4.7, errors


def test_energy_2d_with_base_and_top_held_at_the_exact_values_converges_too():
    errors = []
    for n in (8, 16):
        closure, grid, work, P, phi, T = _manufactured(n)
        m = 0.5 - 0.2
        ends = {k: (2 + np.cos(np.pi * grid.y / 10.0) * c) ** (1 / (m + 1))
                for k, c in (("z_lo", 1.0), ("z_hi", -1.0))}
        got = solve_energy_2d(closure, grid, work, P, phi, np.full_like(T, 1.0), ends)
        errors.append(np.max(np.abs(got / T - 1)))
    # the held faces take k from the cell beside them (first order there): the observed ratio
    # is 2.66 from 8 to 16 cells, against 4 with zero flux
    assert errors[1] < 1e-3
    assert 2.5 < errors[0] / errors[1] < 5.0, errors
    with pytest.raises(ValueError, match=r"fixed T only on z_lo or z_hi, got \['y_lo'\]"):
        solve_energy_2d(closure, grid, work, P, phi, T, {"y_lo": T[0]})


def test_on_faces_reproduces_linear_fields_and_log_linear_ones():
    grid = Grid(5, 7, 10.0, 3.0, 17.0)
    field = lambda Y, Z: 0.5 + 0.01 * Y - 0.02 * Z  # noqa: E731
    got = on_faces(grid, field(*grid.points("c")))
    for where in ("c", "fy", "fz"):
        np.testing.assert_allclose(getattr(got, where), field(*grid.points(where)), rtol=1e-12)
    got = on_faces(grid, np.exp(field(*grid.points("c"))), log=True)
    np.testing.assert_allclose(got.fz, np.exp(field(*grid.points("fz"))), rtol=1e-12)


def test_predictive_chute_refuses_a_local_closure():
    with pytest.raises(ValueError, match="needs an energy closure with a conductivity"):
        solve_predictive(None, 0.6, EnergyClosure(a=(0.0, 0.0, 0.0)), None)


def test_energy_2d_under_a_flat_surface_is_the_rectangles_to_round_off():
    """The mapped operator with h = z_max is the rectangle's exactly; with a flat h below
    z_max it is the rectangle [z_min, h]'s (the same cells, shrunk) to round-off."""
    closure, grid, work, P, phi, T = _manufactured(8)
    flat = Mapping.of(grid, np.full(grid.ny, grid.z_max), "mirror")
    k = closure.conductivity(T, P)
    np.testing.assert_array_equal(heat_flux_divergence(T, k, grid, surface=flat),
                                  heat_flux_divergence(T, k, grid))
    low = Grid(grid.ny, grid.nz, grid.y_max, grid.z_min, 15.0)
    shrunk = Mapping.of(grid, np.full(grid.ny, 15.0), "mirror")
    ends = {"z_lo": np.full(grid.ny, 1.3)}
    np.testing.assert_allclose(heat_flux_divergence(T, k, grid, ends, shrunk),
                               heat_flux_divergence(T, k, low, ends), rtol=1e-12, atol=1e-14)
    got = solve_energy_2d(closure, grid, work, P, phi, np.ones_like(T), ends, shrunk)
    want = solve_energy_2d(closure, low, work, P, phi, np.ones_like(T), ends)
    np.testing.assert_allclose(got, want, rtol=1e-9)


def _surface(y):
    """A bulged surface, even about y = 0 and y = 10 (h' = 0 on both side planes)."""
    return 20.0 + 1.5 * np.cos(np.pi * y / 10.0)


def _mapped_exact(y, z):
    """S(y, z) with zero normal flux on the base, the sides and the curved surface but a
    gradient along the surface: ``S = 2 + A + c (z - h) w + 0.3 cos(pi zeta)``, ``zeta = z/h``,
    ``A = cos(pi y/10)/2``, ``c = h' A' / (1 + h'^2)`` (so ``S_z - h' S_y = 0`` on z = h) and
    ``w = 3 zeta^2 - 2 zeta^3`` (so ``S_z = 0`` on the base)."""
    h, zeta = _surface(y), z / _surface(y)
    dh = -0.15 * np.pi * np.sin(np.pi * y / 10.0)
    A, dA = 0.5 * np.cos(np.pi * y / 10.0), -0.05 * np.pi * np.sin(np.pi * y / 10.0)
    w = 3 * zeta**2 - 2 * zeta**3
    return 2 + A + dh * dA / (1 + dh**2) * (z - h) * w + 0.3 * np.cos(np.pi * zeta)


def test_manufactured_field_has_no_flux_through_the_surface_but_flows_along_it():
    y = np.linspace(0.5, 9.5, 7)
    h, e = _surface(y), 1e-5
    gy = (_mapped_exact(y + e, h) - _mapped_exact(y - e, h)) / (2 * e)
    gz = (_mapped_exact(y, h + e) - _mapped_exact(y, h - e)) / (2 * e)
    dh = (_surface(y + e) - _surface(y - e)) / (2 * e)
    np.testing.assert_allclose(gz - dh * gy, 0.0, atol=1e-9)
    assert np.max(np.abs(gy)) > 0.1


@pytest.mark.parametrize("curved", [False, True])
def test_jacobian_pattern_is_the_operators_dependencies(curved):
    """The declared pattern against the dense finite-difference Jacobian of
    :func:`heat_flux_divergence` on random T: every dependency declared, none to spare."""
    closure = EnergyClosure(a=(1.0, -0.5, 0.0), b=(0.5, -0.2))
    grid = Grid(5, 7, 10.0, 0.0, 20.0)
    surface = Mapping.of(grid, _surface(grid.y), "mirror") if curved else None
    T = 1.0 + 0.3 * np.random.default_rng(1).random(grid.shape)

    def div(x):
        x = x.reshape(grid.shape)
        return heat_flux_divergence(x, closure.conductivity(x, 1.0), grid, None, surface).ravel()

    f0, e = div(T), 1e-6
    dense = np.stack([(div(T.ravel() + e * np.eye(T.size)[i]) - f0) / e
                      for i in range(T.size)], axis=1)
    np.testing.assert_array_equal(np.abs(dense) > 1e-8, jacobian_pattern(grid, surface).toarray())


def test_energy_2d_under_a_curved_surface_converges_at_second_order():
    """T^(m+1) = S of :func:`_mapped_exact` on the domain under h(y) = 20 + 1.5 cos(pi y/10),
    zero flux on every side, the Laplacian of S the plain 5-point one of the exact function
    at the cells' physical points (step 1e-3, error ~1e-7)."""
    closure = EnergyClosure(a=(1.0, -0.5, 0.0), b=(0.5, -0.2))
    m, c, e = 0.5 - 0.2, np.exp(0.5), 1e-3
    errors = []
    for n in (8, 16):
        grid = Grid(n, 2 * n, 10.0, 0.0, 20.0)
        surface = Mapping.of(grid, _surface(grid.y), "mirror")
        Y = grid.points("c")[0]
        Z = (grid.z - grid.z_min)[None, :] * surface.s_c[:, None] + grid.z_min
        S = _mapped_exact(Y, Z)
        lap = (_mapped_exact(Y + e, Z) + _mapped_exact(Y - e, Z) + _mapped_exact(Y, Z + e)
               + _mapped_exact(Y, Z - e) - 4 * S) / e**2
        T = S ** (1 / (m + 1))
        P, phi = np.ones_like(T), np.full_like(T, 0.6)
        work = closure.dissipation(T, P, phi) - c / (m + 1) * lap
        assert np.all(work > 0)
        got = solve_energy_2d(closure, grid, work, P, phi, np.ones_like(T), surface=surface)
        errors.append(np.max(np.abs(got / T - 1)))
        # the rectangle's operator on the same cells is not this one (the test can fail)
        rect = solve_energy_2d(closure, grid, work, P, phi, np.ones_like(T))
        assert np.max(np.abs(rect / T - 1)) > 5 * errors[-1]
    # 1.0e-3, 3.0e-4 (7.6e-5 on 32 x 64); an even ghost above the surface gave 1.3e-3,
    # 7.2e-4, 4.4e-4 (first order at best)
    assert errors[1] < 4e-4
    assert 3.3 < errors[0] / errors[1] < 4.7, errors
