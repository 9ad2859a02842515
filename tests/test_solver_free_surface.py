"""The free-surface mode of the steady solver (granflow.solver.surface) against the flat-top
solver, the first-order free surface of the second-order fluid in an open channel, exact mass
conservation, and its refusals."""

from dataclasses import replace

import numpy as np
import pytest

from granflow.solver import surface
from granflow.solver.api import initial_state
from granflow.solver.diagnostics import SolverDivergence
from granflow.solver.equations import residual
from granflow.solver.grid import Grid
from granflow.solver.model import make_law
from granflow.solver.problem import Problem, Staggered, gravity
from granflow.solver.problems import manufactured, open_channel, second_order_fluid
from granflow.solver.projection import solve_projection
from granflow.solver.steady import solve_steady


def free(prob):
    return replace(prob, free_surface=True)


def solve_free(prob, h0=None, **kw):
    x, info = solve_steady(prob, surface.initial_state(prob, initial_state(prob), h0), **kw)
    return (*surface.split(x), info)


def mass_preserving_bump(prob, amplitude):
    g = prob.grid
    h = g.z_max + amplitude * np.cos(np.pi * g.y / g.y_max)
    return h + g.z_max - h.mean()


@pytest.mark.parametrize("bump", [0.0, 0.5])
def test_newtonian_surface_stays_flat_with_the_flat_top_velocity(bump):
    """A Newtonian fluid has no normal-stress differences: from a flat or a bumped start the
    surface ends flat and the flow is the flat-top solver's."""
    prob = open_channel.problem(16, 16)
    flat, _ = solve_steady(prob, initial_state(prob))
    u, h, _ = solve_free(free(prob), mass_preserving_bump(prob, bump))
    assert np.max(np.abs(h - prob.grid.z_max)) < 1e-10
    assert np.max(np.abs(u - flat)) < 1e-9 * np.max(flat[0])


def test_second_order_fluid_surface_matches_first_order_theory_and_flips_with_n2():
    """The surface of the constant-coefficient second-order fluid: its part odd in
    k = alpha2 + 2 alpha3 (N2 = -(mu2 + 2 mu3) P is proportional to -k) converges to the
    first-order theory at second order in the grid; it bulges up at the centre for N2 < 0 and
    down for N2 > 0 (Tanner 1970)."""
    k = 0.125
    errors = []
    for n in (8, 16, 32):
        shapes = {}
        for sign in (1.0, -1.0):
            prob = free(second_order_fluid.problem(n, n, alpha2=sign * k, alpha3=0.0))
            _, h, _ = solve_free(prob)
            shapes[sign] = h - h.mean()
            bulge = shapes[sign][0] - shapes[sign][-1]
            assert np.sign(bulge) == sign and abs(bulge) > 0.02  # up for k > 0, i.e. N2 < 0
        theory = -second_order_fluid.first_order_surface(prob)  # the last problem has -k
        odd, even = 0.5 * (shapes[1.0] - shapes[-1.0]), 0.5 * (shapes[1.0] + shapes[-1.0])
        errors.append(np.sqrt(np.mean((odd - theory) ** 2)) / np.ptp(theory))
        assert np.max(np.abs(even)) < 0.03 * np.ptp(theory)  # second order in k: small
    errors = np.array(errors)
    observed = np.log2(errors[:-1] / errors[1:])
    assert errors[-1] < 1e-3 and np.all(observed > 1.8), (errors, observed)


def test_surface_depends_on_n2_alone():
    """alpha3 = k/2 with alpha2 = 0 has the same N2, so to first order the same surface as
    alpha2 = k with alpha3 = 0, although N1 and the pressure differ."""
    k = 0.125
    _, h2, _ = solve_free(free(second_order_fluid.problem(16, 16, alpha2=k, alpha3=0.0)))
    _, h3, _ = solve_free(free(second_order_fluid.problem(16, 16, alpha2=0.0, alpha3=k / 2)))
    bulge = np.ptp(h2)
    assert np.max(np.abs(h3 - h2)) < 0.05 * bulge


def test_cross_section_mass_is_conserved_to_round_off():
    """The mass constraint is exact at every iterate: area and rho-weighted mass of a strongly
    bulged surface equal the reference rectangle's."""
    prob = free(second_order_fluid.problem(16, 16, alpha2=1.0, alpha3=0.0))
    g = prob.grid
    _, h, _ = solve_free(prob, mass_preserving_bump(prob, 0.3))
    area = np.sum(h - g.z_min) * g.hy
    reference = g.y_max * (g.z_max - g.z_min)
    assert np.ptp(h) > 0.2  # the surface did move
    assert abs(area - reference) < 1e-13 * reference
    m0 = surface.mass(prob, np.full(g.ny, g.z_max))
    assert abs(surface.mass(prob, h) - m0) < 1e-13 * m0


def test_a_given_mass_is_kept_instead_of_the_rectangles():
    """Problem.mass 10 % above the reference rectangle's (uniform rho): the surface keeps it to
    round-off, so the cross-section's area is 1.1 times the rectangle's."""
    prob = free(second_order_fluid.problem(16, 16, alpha2=1.0, alpha3=0.0))
    g = prob.grid
    assert np.ptp(prob.rho.c) == 0.0
    m0 = surface.mass(prob, np.full(g.ny, g.z_max))
    heavier = replace(prob, mass=1.1 * m0)
    _, h, _ = solve_free(heavier)
    assert abs(surface.mass(heavier, h) - 1.1 * m0) < 1e-13 * m0
    area = np.sum(h - g.z_min) * g.hy
    assert abs(area - 1.1 * g.y_max * (g.z_max - g.z_min)) < 1e-12 * area
    assert heavier.describe()["mass"] == 1.1 * m0


def test_folded_surface_and_imposed_traction_are_refused():
    prob = free(open_channel.problem(8, 8))
    g = prob.grid
    below = np.full(g.ny, g.z_max)
    below[3] = g.z_min - 0.1
    with pytest.raises(ValueError, match="h: the initial surface"):
        surface.initial_state(prob, initial_state(prob), below)
    with pytest.raises(ValueError, match="traction"):
        surface.initial_state(replace(prob, traction=np.ones((3, g.ny))), initial_state(prob))
    with pytest.raises(ValueError, match="free_surface"):
        solve_projection(prob, surface.initial_state(prob, initial_state(prob)))
    x = np.zeros((5,) + g.shape)
    x[4, :, -1] = below
    r = surface.residual(x, prob)  # NaN only in the folded column's surface row
    assert np.isnan(r[4, 3, -1])
    assert np.isfinite(np.delete(r.ravel(), np.ravel_multi_index((4, 3, g.nz - 1), r.shape))).all()


def test_the_flow_rows_are_evaluated_wherever_no_column_or_face_folds():
    """At a no-slip wall h's ghost is extrapolated and may fall under z_min while every column
    and face stays above it: the surface has not folded, so the flow equations are evaluated
    there (not silently set to zero, which a Newton step would take for a converged state)."""
    prob = free(open_channel.problem(8, 8))
    g = prob.grid
    assert prob.side == "wall"
    h = np.full(g.ny, g.z_max)
    h[-3:] = g.z_min + np.array([2.5, 2.0, 1.0])  # ghost depth 3 - 6 + 2.5 = -0.5, face 0.25
    assert not surface.folded(g, h, prob.side).any()
    assert surface.Mapping.of(g, h, prob.side) is not None
    x = surface.initial_state(prob, initial_state(prob), h)
    r = surface.residual(x, prob)
    assert np.isfinite(r).all() and np.abs(r[:4]).max() > 0


def test_a_surface_that_cannot_be_steady_stops_with_a_diagnostic():
    """So strong a second normal-stress difference that the surface would have to dip under the
    base: the solve raises SolverDivergence naming the residual and the place, no field."""
    prob = free(second_order_fluid.problem(8, 8, alpha2=-60.0, alpha3=0.0))
    with pytest.raises(SolverDivergence) as err:
        solve_free(prob, max_iter=15)
    assert {"residual", "y", "z", "gdot_reg"} <= set(err.value.info)


def mapped_truncation_error(n, amplitude=3.0):
    """Max over interior cells of the mapped residual of the manufactured fields (exact in
    physical coordinates) under a strongly curved fixed surface, per field, over the field's
    largest source."""
    grid = Grid(n, 2 * n, *manufactured.PAPER_DOMAIN)
    base = manufactured.problem(n, 2 * n, grid=grid)
    h = grid.z_max + amplitude * np.cos(np.pi * grid.y / grid.y_max)
    mapping = surface.Mapping.of(grid, h, base.side)

    def physical(where):
        Y, zeta = grid.points(where)
        s = mapping.s_fy if where == "fy" else mapping.s_c
        return Y, grid.z_min + (zeta - grid.z_min) * s[:, None]

    field = lambda k, where: manufactured.fields(grid, *physical(where))[k]
    prob = replace(base, source=None, rho=Staggered(*(field(3, w) for w in ("c", "fy", "fz"))),
                   theta=Staggered(*(field(4, w) for w in ("c", "fy", "fz"))))
    v, P, *_ = manufactured.fields(grid, *physical("c"))
    src = manufactured.sources(grid, prob.law, prob.gdot_reg, prob.gravity, *physical("c"))
    r = residual(np.concatenate([v, P[None]]), prob, mapping) + src
    inner = (slice(None), slice(2, -2), slice(2, -2))
    return np.abs(r[inner]).reshape(4, -1).max(axis=1) / np.abs(src).reshape(4, -1).max(axis=1)


def test_mapped_operator_is_second_order_under_a_curved_surface():
    """The metric terms: the full second-order granular operator in the boundary-fitted
    coordinates, applied to fields that solve the continuous problem in physical coordinates,
    leaves a residual that falls as hy^2 (cells whose stencil stays off the boundaries)."""
    errors = np.array([mapped_truncation_error(n) for n in (8, 16, 32)])
    observed = np.log2(errors[:-1] / errors[1:])
    # mass balance: 1.7 and 1.8 observed; the flat top's own mass row gives 1.35 and 1.85 here
    assert np.all(errors[-1] < 3e-3), errors
    assert np.all(observed[:, :3] > 1.8) and np.all(observed[:, 3] > 1.6), observed


def granular_problem(variant, n=(8, 16)):
    """Uniform rho, Theta varying in y and z, on the paper's domain: the first-order law has a
    rectilinear solution under a flat traction-free top, the second-order one has not."""
    grid = Grid(*n, *manufactured.PAPER_DOMAIN)
    return Problem(grid=grid, rho=Staggered.sample(grid, lambda Y, Z: 0.58),
                   theta=Staggered.sample(grid, lambda Y, Z: 1e-4 * np.exp((Z - 5.49) / 4.0)
                                          * (1.0 + 0.5 * np.cos(np.pi * Y / 10.0))),
                   traction=np.zeros((3, n[0])), gravity=gravity(0.6), law=make_law(variant),
                   gdot_reg=1e-2, free_surface=True)


def test_granular_first_order_surface_is_flat_second_order_bulges_up():
    """mu2 = mu3 = 0: flat surface and no transverse flow; the second-order law (N2 < 0 in the
    paper's parameters) drives a secondary flow and lifts the centre."""
    first = granular_problem("first_order")
    u, h, _ = solve_free(first, tol=1e-10)
    assert np.max(u[0]) > 0.1
    assert np.max(np.abs(h - first.grid.z_max)) < 1e-9
    assert np.max(np.abs(u[1:3])) < 1e-9 * np.max(u[0])
    second = granular_problem("second_order")
    x, _ = solve_steady(second, surface.initial_state(second, u, h))
    u2, h2 = surface.split(x)
    assert h2[0] - h2[-1] > 0.05 and np.max(np.abs(u2[1:3])) > 1e-3 * np.max(u2[0])


def test_thin_layer_bulge_is_linear_in_n2_with_the_asymptotic_amplitude():
    """A shallow wide layer (H = b / 5) of the constant-coefficient second-order fluid: the bulge
    scales as |N2|^1 with the sign of -N2, and its part odd in k = -N2 / gdot^2 matches the
    leading-order amplitude ``-0.7756 N2(gdot_base) / (rho G cos theta)``
    (:func:`second_order_fluid.thin_layer_bulge`), approached as the grid is refined (6.1 % off
    at 40 x 8 cells, 2.4 % at 80 x 16, 0.7 % at 160 x 32)."""

    def bulge(k, n=(80, 16)):
        prob = free(second_order_fluid.problem(*n, alpha2=k, alpha3=0.0, b=5.0, H=1.0))
        _, h, _ = solve_free(prob)
        centre = (9.0 * h[0] - h[1]) / 8.0  # even about the mirror plane
        wall = (15.0 * h[-1] - 10.0 * h[-2] + 3.0 * h[-3]) / 8.0  # quadratic to the wall
        return centre - wall, second_order_fluid.thin_layer_bulge(prob)

    ks = np.array([0.5, 1.0, 2.0, 4.0])
    up, down = (np.array([bulge(sign * k)[0] for k in ks]) for sign in (1.0, -1.0))
    assert np.all(up > 0) and np.all(down < 0)  # k > 0 is N2 < 0: up at the centre
    for b in (up, -down):
        exponent = np.polyfit(np.log(ks), np.log(b), 1)[0]
        assert abs(exponent - 1.0) < 0.01, exponent
    theory = np.array([bulge(k, (8, 8))[1] for k in ks])  # the formula needs no fine grid
    odd = 0.5 * (up - down)
    np.testing.assert_allclose(odd / theory, 1.0, atol=0.03)
    coarse = 0.5 * (bulge(1.0, (40, 8))[0] - bulge(-1.0, (40, 8))[0]) / theory[1]
    assert abs(1.0 - coarse) > 2.0 * abs(1.0 - odd[1] / theory[1])  # converging
