"""Conservation: grid integrals of phi and of the contact stress against particle sums."""

from itertools import pairwise

import numpy as np
import pytest
from datasets import synthetic_chute, synthetic_trajectory

from granflow.coarse import ALL_GROUPS, LineGrid, PlaneGrid, coarse_grain

SPACINGS = (0.5, 0.25, 0.1, 0.05)


def _planar_integrals(traj, dz):
    grid = PlaneGrid.spanning(-1.0, 11.0, dz)
    f = coarse_grain(traj, grid, fields="sigma").isel(frame=0)
    area = 6.0 * 5.0
    stress = np.array([f[f"sigma_c_{c}"].sum().item() * dz * area for c in ("xx", "xy")])
    return f.phi.sum().item() * dz * area, stress


def _relative_errors(values, exact):
    return [np.max(np.abs(np.asarray(v) - exact) / np.abs(exact)) for v in values]


def test_plane_integral_of_phi_and_contact_stress_converge():
    traj = synthetic_trajectory(n_particles=400, n_frames=1, seed=3)
    r = traj.radius.values.astype(float)
    vol = 4.0 / 3.0 * np.pi * r**3
    exact_stress = np.array([vol @ traj[f"stress_{c}"].values[0].astype(float)
                             for c in ("xx", "xy")])
    results = [_planar_integrals(traj, dz) for dz in SPACINGS]
    phi_err = _relative_errors([res[0] for res in results], vol.sum())
    stress_err = _relative_errors([res[1] for res in results], exact_stress)
    for err in (phi_err, stress_err):
        assert all(a > b for a, b in pairwise(err)), err
        assert err[-1] < 1e-3
        assert err[-1] < err[0] / 30


def test_line_integral_of_one_sphere_converges(rng):
    # one sphere at 40 random positions (one per frame): the worst quadrature error shrinks
    traj = synthetic_chute(n_particles=1, n_frames=40, stress=False)
    traj["y"][:] = rng.uniform(-10, 10, (40, 1))
    traj["z"][:] = rng.uniform(6, 24, (40, 1))
    r = float(traj.radius[0])
    exact = 4.0 / 3.0 * np.pi * r**3
    errs = []
    for h in (0.25, 0.125, 0.0625):
        n = round(24 / h) + 1
        phi = coarse_grain(traj, LineGrid(-12.0, h, n, 3.0, h, n), fields="phi").phi
        errs.append(np.abs(phi.sum(("y", "z")).values * h * h * 4.0 - exact).max() / exact)
    assert errs[0] > errs[1] > errs[2]
    assert errs[-1] < 1e-2 and errs[-1] < errs[0] / 4


def test_kinds_parameter_leaves_out_wall_particles():
    traj = synthetic_trajectory(n_particles=400, n_frames=1, seed=4)
    grid = PlaneGrid.spanning(-1.0, 11.0, 0.05)
    mobile = traj.kind.values == 0
    r = traj.radius.values.astype(float)
    phi = coarse_grain(traj, grid, fields="phi", kinds=[0]).phi.isel(frame=0)
    exact = (4.0 / 3.0 * np.pi * r[mobile] ** 3).sum()
    assert phi.sum().item() * 0.05 * 30.0 == pytest.approx(exact, rel=1e-3)


@pytest.mark.parametrize("fields", ["sigma_a", ",".join(ALL_GROUPS)])
def test_plane_integral_of_the_antisymmetric_stress(fields):
    """sigma_a (columns stress_antisym_*, last in the kernel) integrates to sum_i V_i A_i, alone
    or after every other column; alone it reads no symmetric stress column."""
    traj = synthetic_trajectory(n_particles=400, n_frames=1, seed=5, stress=(fields != "sigma_a"))
    rng = np.random.default_rng(5)
    for c in ("xy", "xz", "yz"):
        traj[f"stress_antisym_{c}"] = (("frame", "particle"),
                                       rng.normal(0.0, 0.3, (1, 400)).astype(np.float32))
    dz = 0.05
    f = coarse_grain(traj, PlaneGrid.spanning(-1.0, 11.0, dz), fields=fields).isel(frame=0)
    assert set(f.data_vars) >= {"phi", "sigma_a_xy", "sigma_a_xz", "sigma_a_yz"}
    if fields == "sigma_a":
        assert "sigma_c_xy" not in f and "v_x" not in f
    else:  # the columns before sigma_a are unchanged by it
        base = coarse_grain(traj, PlaneGrid.spanning(-1.0, 11.0, dz)).isel(frame=0)
        for name in base.data_vars:
            np.testing.assert_array_equal(f[name].values, base[name].values)
    vol = 4.0 / 3.0 * np.pi * traj.radius.values.astype(float) ** 3
    for c in ("xy", "xz", "yz"):
        exact = vol @ traj[f"stress_antisym_{c}"].values[0].astype(float)
        assert f[f"sigma_a_{c}"].sum().item() * dz * 30.0 == pytest.approx(exact, rel=1e-3)
