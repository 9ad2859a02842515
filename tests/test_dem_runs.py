"""Every scene at tiny scale in LAMMPS, checked for physics (not only for shape)."""

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from granflow.dem import run_scene
from granflow.scenes import SCENE_NAMES, make_scene

pytestmark = pytest.mark.lammps


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """Run a scene at tiny scale once per module and open its trajectory."""
    cache = {}

    def get(name, **overrides):
        key = (name, tuple(sorted(overrides.items())))
        if key not in cache:
            out = tmp_path_factory.mktemp("runs") / f"{name}.nc"
            run_scene(make_scene(name, "tiny", **overrides), out, progress=False)
            cache[key] = xr.load_dataset(out)
        return cache[key]

    return get


def binned(ds, var, axis="z", n_bins=4, kind=0):
    """Mean of ``var`` over mobile particles in equal bins of ``axis`` (plain numpy)."""
    sel = ds["kind"].values == kind
    coord = ds[axis].values[:, sel].ravel()
    values = ds[var].values[:, sel].ravel()
    edges = np.linspace(coord.min(), coord.max() + 1e-6, n_bins + 1)
    idx = np.digitize(coord, edges) - 1
    return np.array([values[idx == k].mean() for k in range(n_bins)])


@pytest.mark.parametrize("name", SCENE_NAMES)
def test_frozen_particles_do_not_move(tiny_run, name):
    ds = tiny_run(name)
    frozen = ds["kind"].values == 1
    assert frozen.sum() > 0
    for axis in "xyz":
        pos = ds[axis].values[:, frozen]
        assert np.all(pos == pos[0])
    for v in ("vx", "vy", "vz"):
        assert np.all(ds[v].values[:, frozen] == 0.0)


@pytest.mark.parametrize("name", [n for n in SCENE_NAMES if n != "inclined_chute"])
def test_top_wall_is_rigid_and_holds_its_pressure(tiny_run, name):
    ds = tiny_run(name)
    scene = make_scene(name, "tiny")
    top = ds["kind"].values == 2
    vx = ds["vx"].values[:, top]
    assert np.allclose(vx, scene.V_wall, atol=1e-6)
    dz = ds["z"].values[:, top] - ds["z"].values[:1, top]
    assert np.allclose(dz, dz[:, :1], atol=1e-4)  # rigid in z
    # the contact force on the wall balances P_wall A on average (5 %: ten short frames)
    assert float(ds["wall_pressure"].mean()) == pytest.approx(scene.P_wall, rel=0.05)


@pytest.mark.parametrize("name", ["simple_shear", "shear_gravity", "concave"])
def test_wall_driven_flows_have_velocity_increasing_upwards(tiny_run, name):
    profile = binned(tiny_run(name), "vx")
    v_wall = make_scene(name, "tiny").V_wall
    # increasing through the bulk; the bin next to the top wall may lag (wall slip, noise)
    assert np.all(np.diff(profile[:-1]) > 0), profile
    assert profile[-1] > max(3 * profile[0], profile[0] + 0.25 * v_wall), profile


def test_vertical_chute_is_a_plug_sheared_at_the_walls(tiny_run):
    profile = binned(tiny_run("vertical_chute"), "vx")
    assert np.all(profile > 0)
    assert min(profile[1:3]) > max(profile[0], profile[-1])


def test_tilted_chute_flows_down_the_slope(tiny_run):
    ds = tiny_run("tilted_chute")
    assert np.all(binned(ds, "vx") > 0)
    # and the jam check, which stops a run whose layer came to rest, let this one pass
    assert json.loads(ds.attrs["steady_state"])["jammed"] is False


def test_a_jammed_chute_stops_with_its_own_exit_status_and_a_checkpoint(tmp_path):
    """At P_wall = 10 the walls' friction carries the tiny tilted chute's weight: the layer
    stays at rest, passes the plateau test, and must stop instead of being sampled."""
    from click.testing import CliRunner

    from granflow.cli import main

    out = tmp_path / "jam.nc"
    result = CliRunner().invoke(main, ["run", "tilted_chute", "--scale", "tiny", "--set",
                                       "P_wall=10", "--set", "require_steady=True",
                                       "--out", str(out)])
    assert result.exit_code == 4, result.output
    assert "jammed" in result.output and "--resume" in result.output
    assert not out.exists()
    work = out.parent / (out.name + ".work")
    history = json.loads((work / "jammed.json").read_text())
    scene = make_scene("tilted_chute", "tiny", P_wall=10.0)
    m = scene.material.rho_s * math.pi * scene.material.d_mean**3 / 6.0
    # kinetic energy per particle over the steady window, against 1e-2 m G d computed here
    ke = np.asarray(history["values"]["ke"])
    assert ke[-5:].mean() < 1e-2 * m * scene.G * scene.material.d_mean
    assert json.loads((work / "state.json").read_text())["steady"]["jammed"] is True


def test_chute_middle_zone_moves_forward_and_outer_zones_back(tiny_run):
    ds = tiny_run("inclined_chute")
    mobile = ds["kind"].values == 0
    y, vx = ds["y"].values[:, mobile], ds["vx"].values[:, mobile]
    middle = np.abs(y) < 10
    assert vx[middle].mean() > 0
    assert vx[~middle].mean() < 0
    # mirror symmetry of the driving: both outer zones move back
    assert vx[y < -10].mean() < 0 and vx[y > 10].mean() < 0


@pytest.mark.parametrize("name", ["simple_shear", "inclined_chute"])
def test_particle_stresses_sum_to_lammps_global_virial(tiny_run, name):
    """sum_i V_i sigma_i over all atoms equals -(compute pressure NULL pair) x volume."""
    ds = tiny_run(name)
    volume = 4.0 / 3.0 * math.pi * ds["radius"].values.astype(float) ** 3
    for c in ("xx", "yy", "zz", "xy", "xz", "yz"):
        ours = (ds[f"stress_{c}"].values.astype(float) * volume).sum(axis=1)
        lammps = ds[f"virial_{c}"].values
        scale = np.abs(ds["virial_zz"].values).max()
        assert np.allclose(ours, lammps, rtol=0, atol=1e-5 * scale), c
    # compressive stresses are negative
    assert np.all(ds["virial_zz"].values < 0)


def test_trajectory_provenance_and_layout(tiny_run):
    ds = tiny_run("simple_shear")
    assert ds["x"].dims == ("frame", "particle") and ds["x"].dtype == np.float32
    for key in ("lammps_version", "lammps_input", "scene_params", "seed", "git_commit",
                "wall_time_s", "wall_time_total_s", "atom_steps_per_s", "stiffness_number",
                "steady_state"):
        assert key in ds.attrs, key
    assert "pair_style gran/hooke/history" in ds.attrs["lammps_input"]
    # the commit recorded is the one the run started with (and any it was resumed under)
    assert json.loads(ds.attrs["git_commits"])[0] == ds.attrs["git_commit"]
    assert ds.attrs["granflow_git_commit"] == ds.attrs["git_commit"]
    # The recorded stiffness number takes the larger of the wall and bottom-slab pressures.  In
    # the tiny box the bottom slab's estimate scatters between realisations (0.92 and 1.35 P_wall
    # in two 10-frame runs of the same parameters), so the target is checked on the wall pressure.
    scene = make_scene("simple_shear", "tiny")
    by_wall = scene.resolved_material.k_n / (float(ds["wall_pressure"].mean())
                                            * scene.material.d_mean)
    assert by_wall == pytest.approx(scene.stiffness_number, rel=0.05)
    assert ds.attrs["stiffness_number"] <= by_wall
    steps = ds["step"].values
    assert np.all(np.diff(steps) == make_scene("simple_shear", "tiny").frame_steps)
    assert ds.sizes["frame"] == make_scene("simple_shear", "tiny").n_frames


def test_only_requested_fields_are_extracted(tiny_run):
    ds = tiny_run("simple_shear", fields=())
    assert not any(v.startswith(("stress_", "virial_", "v")) for v in ds.data_vars)
    assert {"x", "y", "z", "radius", "kind"} <= set(ds.variables)


def test_two_mpi_ranks_give_a_complete_consistent_trajectory(tmp_path):
    """``--np 2`` runs under mpiexec (processors * * 1); frames are gathered in id order."""
    out = tmp_path / "np2.nc"
    proc = subprocess.run([sys.executable, "-m", "granflow", "run", "simple_shear", "--scale",
                           "tiny", "--np", "2", "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    ds = xr.load_dataset(out)
    scene = make_scene("simple_shear", "tiny")
    assert ds.attrs["mpi_ranks"] == 2
    assert ds.sizes["frame"] == scene.n_frames
    assert np.array_equal(ds["particle"].values, np.arange(1, scene.n_particles() + 1))
    volume = 4.0 / 3.0 * math.pi * ds["radius"].values.astype(float) ** 3
    ours = (ds["stress_zz"].values.astype(float) * volume).sum(axis=1)
    assert np.allclose(ours, ds["virial_zz"].values, rtol=1e-5)
    assert float(ds["wall_pressure"].mean()) == pytest.approx(scene.P_wall, rel=0.05)


def test_a_resumed_mpi_chute_keeps_its_z_column_on_every_rank(tmp_path):
    """The chute's particles fill the bottom of a tall box: resumed on 2 ranks it is split in
    x or y, never along z (LAMMPS's own processor grid, read from its log), as a fresh run is."""
    out = tmp_path / "chute.nc"
    run = ["granflow", "run", "inclined_chute", "--scale", "tiny", "--np", "2", "--out",
           str(out), "--checkpoint-every", "0"]
    first = subprocess.run([sys.executable, "-m", *run, "--halt-after-checkpoint", "1"],
                           capture_output=True, text=True)
    assert first.returncode != 0 and "--resume" in first.stderr, first.stderr
    again = subprocess.run([sys.executable, "-m", *run, "--resume", "--halt-after-checkpoint",
                            "2"], capture_output=True, text=True)
    assert again.returncode != 0, again.stderr
    log = (out.with_name(out.name + ".work") / "lammps.log").read_text()
    assert "read_restart" in log
    grids = re.findall(r"(\d+) by (\d+) by (\d+) MPI processor grid", log)
    assert len(grids) >= 2 and all(g[2] == "1" and int(g[0]) * int(g[1]) == 2 for g in grids)
