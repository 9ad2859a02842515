"""The paper-scale chute (120 d x 40 d, 131,566 spheres, k_n/(P d) >= 1e5) on two MPI ranks for a
bounded budget of steps: built, run, killed after a checkpoint, resumed, and written as a valid
trajectory equal bit for bit to the same budget run without interruption; then coarse-grained on
the paper's 97 x 97 grid, whose solid fraction integrates to the spheres' volume."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from granflow.coarse import coarse_grain, open_trajectory
from granflow.scenes import make_scene

pytestmark = [pytest.mark.slow, pytest.mark.lammps]

#: A budget of about 1,400 steps: one settling segment (the spheres still fall: no test of rest),
#: one flow segment, three frames 107 steps apart.
BUDGET = ["t_settle=0.05", "settle_ke=1e6", "t_steady_max=0.05", "steady_window=0.05",
          "require_steady=false", "monitor_dt=0.05", "n_frames=3", "frame_dt=0.01"]


def command(out, *extra):
    sets = [a for s in BUDGET for a in ("--set", s)]
    return [sys.executable, "-m", "granflow", "run", "inclined_chute", "--scale", "paper",
            "--np", "2", *sets, "--out", str(out), *extra]


def kill_after_flow_checkpoint(out, timeout=900.0):
    """Start the run and SIGKILL its whole process group once a checkpoint of the flow phase is
    on disk."""
    state = out.with_name(out.name + ".work") / "state.json"
    proc = subprocess.Popen(command(out, "--checkpoint-every", "0"), start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if state.exists() and json.loads(state.read_text()).get("phase") in ("flow", "sample"):
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            return json.loads(state.read_text())
        if proc.poll() is not None:
            pytest.fail(f"the run ended (exit {proc.returncode}) before a flow checkpoint")
        time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGKILL)
    pytest.fail("no flow checkpoint within the timeout")


@pytest.fixture(scope="module")
def paper_trajectory(tmp_path_factory):
    """The budget run straight through, with no checkpoint but the phase starts."""
    ref = tmp_path_factory.mktemp("paper") / "ref.traj.nc"
    done = subprocess.run(command(ref, "--checkpoint-every", "inf"), capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return ref


def test_paper_chute_runs_resumes_and_writes_a_valid_trajectory(paper_trajectory, tmp_path):
    ref = paper_trajectory

    killed = tmp_path / "killed.traj.nc"
    state = kill_after_flow_checkpoint(killed)
    assert not killed.exists() and state["step"] > 0
    resumed = subprocess.run(command(killed, "--resume"), capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr

    a, b = xr.load_dataset(ref), xr.load_dataset(killed)
    for name in ("x", "y", "z", "vx", "vy", "vz", "stress_xz", "step"):
        assert np.array_equal(a[name].values, b[name].values), name

    scene = make_scene("inclined_chute", "paper")
    assert a.sizes == {"particle": 131566, "frame": 3}
    assert (a.attrs["Lx"], a.attrs["Ly"], a.attrs["mpi_ranks"]) == (120.0, 40.0, 2)
    assert a.attrs["stiffness_number_target"] >= 1e5
    assert a.attrs["k_n"] == pytest.approx(scene.resolved_material.k_n, rel=1e-12)
    # the frozen base is what lay below 3 d when settling ended, and it has not moved
    base = a["kind"].values == 1
    assert base.any() and np.all(a["z"].values[0, base] < scene.base_height + 1e-6)
    assert np.array_equal(a["z"].values[0, base], a["z"].values[-1, base])


def trapezoid_weights(x):
    w = np.full(x.size, x[1] - x[0])
    w[[0, -1]] *= 0.5
    return w


def fraction_between(u, lo, hi, r):
    """Fraction of the volume of spheres (centres ``u``, radii ``r``) between the planes ``lo``
    and ``hi``: from ``pi (r^2 (s + r) - (s^3 + r^3) / 3)``, the volume below ``s`` from the
    centre."""
    def below(s):
        s = np.clip(s, -r, r)
        return np.pi * (r**2 * (s + r) - (s**3 + r**3) / 3.0)
    return (below(hi - u) - below(lo - u)) / (4.0 / 3.0 * np.pi * r**3)


def test_paper_chute_coarse_grains_to_the_spheres_volume(paper_trajectory):
    """Integral of phi over the 97 x 97 lines (trapezoidal) times L_x, frame by frame, against
    the spheres' volume inside the grid's rectangle (plain numpy: each sphere cut by the planes
    of y and of z, their fractions multiplied, exact but for the few spheres in a corner), within
    1 % for the quadrature of chords sampled every 0.25 d."""
    with open_trajectory(paper_trajectory, fields="phi") as traj:
        phi = coarse_grain(traj, fields="phi")["phi"].load()
        y, z = traj["y"].values.astype(float), traj["z"].values.astype(float)
        r, lx = traj["radius"].values.astype(float), float(traj.attrs["Lx"])
    yg, zg = phi["y"].values, phi["z"].values
    wy, wz = trapezoid_weights(yg), trapezoid_weights(zg)
    volume = 4.0 / 3.0 * np.pi * r**3
    for k in range(phi.sizes["frame"]):
        integral = lx * float(np.einsum("jk,j,k->", phi.isel(frame=k).values, wy, wz))
        inside = volume * (fraction_between(y[k], yg[0], yg[-1], r)
                           * fraction_between(z[k], zg[0], zg[-1], r))
        assert integral == pytest.approx(inside.sum(), rel=0.01)
